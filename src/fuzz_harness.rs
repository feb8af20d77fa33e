//! Entry points shared by the cargo-fuzz targets (`fuzz/fuzz_targets/`) and the
//! corpus/proptest replay test (`tests/fuzz_corpus.rs`): each takes arbitrary bytes
//! and runs one reader (and what uses its output) — it must return, never panic.
//! Not part of the public API.

use crate::anomaly::{Detector, Sample};
use crate::hmm::SegmentationModel;
use crate::introspect::diagnoser::HmmDiagnoser;
use crate::introspect::{MonitorModel, MonitorRunner};
use crate::model_file;
use crate::nav::map::Pgm;
use crate::nav::TopoMap;
use crate::nav::{MapMeta, MapMode, OccupancyGrid};
use crate::robot::RobotModel;
use crate::signal::bag::export::{export, Interp, TopicSelection};
use crate::signal::bag::Bag;
use crate::signal::ros2::McapRecording;
use crate::signal::StreamParser;
use crate::signal::{CsvSpec, Recording};
use std::path::{Path, PathBuf};

/// Fuzz the strict CSV reader: any bytes give a recording or an error, never a panic.
pub fn csv(data: &[u8]) {
    let Some((&sel, body)) = data.split_first() else {
        return;
    };
    // The first byte picks a spec: every column, or label/text columns as well.
    let mut spec = CsvSpec::default();
    if sel & 1 == 1 {
        spec.label_columns = vec!["state".into()];
    }
    if sel & 2 == 2 {
        spec.text_columns = vec!["skill".into()];
    }
    if sel & 4 == 4 {
        spec.columns = Some(vec!["fx".into(), "fy".into()]);
    }
    let r: Result<Recording, _> = crate::signal::read_csv_from(Path::new("fuzz.csv"), body, &spec);
    if let Ok(r) = r {
        let s = &r.series;
        assert_eq!(s.data.len(), s.time.len() * s.columns.len());
        assert!(s.time.windows(2).all(|w| w[0] < w[1]));
    }
}

/// Fuzz the stream line parser: the first line is the header (its first field is
/// the time column, a `skill` field the skill column, the rest signal columns),
/// every further line a data row.
pub fn stream(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let mut lines = text.split('\n');
    let Some(header) = lines.next() else {
        return;
    };
    let names: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
    let time = names[0].clone();
    let skill = names.iter().find(|n| *n == "skill").cloned();
    let columns: Vec<String> = names
        .iter()
        .skip(1)
        .filter(|n| Some(*n) != skill.as_ref())
        .cloned()
        .collect();
    let Ok(mut p) = StreamParser::from_header(header, &columns, &time, skill.as_deref()) else {
        return;
    };
    let mut last = f64::NEG_INFINITY;
    for line in lines {
        if let Ok(row) = p.parse(line) {
            assert!(row.time > last && row.time.is_finite());
            assert_eq!(row.values.len(), columns.len());
            last = row.time;
        }
    }
}

/// Fuzz the URDF loader (pre-scan, urdf-rs, validation, chain building).
pub fn urdf(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(m) = RobotModel::from_urdf_str(text, "fuzz.urdf") {
        // Walk every link to the root, as the kinematics code does.
        for i in 0..m.links().len() {
            let _ = m.joints_to_root(i);
        }
    }
}

/// Fuzz the occupancy-map loader: the map YAML parser and the PGM decoder (the
/// first byte chooses), and the grid built from a decoded image.
pub fn map(data: &[u8]) {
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
}

/// Fuzz the topological-map loader and route planning on what it accepts.
pub fn topo(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(map) = TopoMap::parse(Path::new("fuzz.yaml"), text) {
        let names: Vec<String> = map.nodes.iter().map(|n| n.name.clone()).collect();
        if let (Some(a), Some(b)) = (names.first(), names.last()) {
            if let Ok(route) = map.route(a, b) {
                let _ = map.route_length(&route);
            }
        }
        let _ = TopoMap::parse(Path::new("fuzz.yaml"), &map.to_yaml());
    }
}

/// Fuzz model-file loading (envelope, format tag, version, payload) for the
/// monitor, segmentation and diagnoser models, and use what loads: a loaded
/// monitor is run on a few rows, as `spair monitor run` does.
pub fn model(data: &[u8]) {
    let path = Path::new("fuzz.json");
    let _ = model_file::from_slice::<SegmentationModel>(path, data);
    let _ = model_file::from_slice::<HmmDiagnoser>(path, data);
    if let Ok(m) = model_file::from_slice::<MonitorModel>(path, data) {
        if let Ok(mut r) = MonitorRunner::new(&m) {
            let skill = m
                .skills
                .first()
                .map(|s| s.skill.clone())
                .unwrap_or_default();
            for t in 0..8 {
                let s = Sample {
                    time: t as f64 * 0.1,
                    skill: skill.clone(),
                    values: vec![0.5; m.columns.len()],
                };
                let _ = r.observe(s.as_observation());
            }
        }
    }
}

/// Fuzz the bag reader, the message-definition parser and decoder, and the
/// export of every topic onto one clock.
pub fn bag(data: &[u8]) {
    let Ok(bag) = Bag::from_bytes(Path::new("fuzz.bag"), data.to_vec()) else {
        return;
    };
    let info = bag.info();
    for t in &info {
        let _ = bag.decode_topic(&t.topic);
    }
    let sel: Vec<TopicSelection> = info
        .iter()
        .map(|t| TopicSelection {
            topic: t.topic.clone(),
            fields: vec![],
        })
        .collect();
    if let Ok(table) = export(&bag, &sel, None, Interp::Linear) {
        let _ = table.to_csv();
    }
    // A fixed rate only over short spans (a long span is a valid, large export).
    if info.iter().all(|t| t.last - t.first < 100.0) {
        let _ = export(&bag, &sel, Some(7.0), Interp::Nearest);
    }
}

/// Fuzz the MCAP reader, the `ros2msg` schema parser, the CDR decoder and the
/// export of every topic onto one clock.
pub fn mcap(data: &[u8]) {
    let Ok(rec) = McapRecording::from_bytes(Path::new("fuzz.mcap"), data) else {
        return;
    };
    let info = rec.info();
    for t in &info {
        let _ = rec.decode_topic(&t.topic);
    }
    let sel: Vec<TopicSelection> = info
        .iter()
        .map(|t| TopicSelection {
            topic: t.topic.clone(),
            fields: vec![],
        })
        .collect();
    if let Ok(table) = export(&rec, &sel, None, Interp::Linear) {
        let _ = table.to_csv();
    }
    if info.iter().all(|t| t.last - t.first < 100.0) {
        let _ = export(&rec, &sel, Some(7.0), Interp::Nearest);
    }
}
