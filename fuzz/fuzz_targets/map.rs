//! Fuzz the occupancy-map loader: the map YAML parser and the PGM decoder (the
//! first byte chooses), and the grid built from a decoded image.
#![no_main]
use libfuzzer_sys::fuzz_target;
use spair::nav::map::Pgm;
use spair::nav::{MapMeta, MapMode, OccupancyGrid};
use std::path::{Path, PathBuf};

fuzz_target!(|data: &[u8]| {
    let Some((&sel, body)) = data.split_first() else {
        return;
    };
    if sel & 1 == 0 {
        if let Ok(text) = std::str::from_utf8(body) {
            let _ = MapMeta::parse(Path::new("fuzz.yaml"), text);
        }
        return;
    }
    // Bound the image size so a valid huge header does not exhaust memory.
    if let Ok(pgm) = Pgm::parse(Path::new("fuzz.pgm"), body) {
        if pgm.width.saturating_mul(pgm.height) > 1 << 20 {
            return;
        }
        let mode = match sel >> 1 & 3 {
            0 => MapMode::Trinary,
            1 => MapMode::Scale,
            _ => MapMode::Raw,
        };
        let meta = MapMeta {
            image: PathBuf::from("fuzz.pgm"),
            resolution: 0.05,
            origin: [0.0, 0.0, 0.0],
            occupied_thresh: 0.65,
            free_thresh: 0.196,
            negate: sel & 8 == 8,
            mode,
        };
        let grid = OccupancyGrid::from_pgm(&pgm, &meta);
        let _ = grid.to_pgm_bytes();
    }
});
