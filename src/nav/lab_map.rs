//! The laboratory map shipped in `demos/maps/` (`lab.yaml`, `lab.pgm`,
//! `lab_topo.yaml`), generated here so that it is reproducible.
//!
//! A 20 m × 15 m floor at 0.05 m/cell (400 × 300 cells), origin at `(0, 0)`:
//! * a left room (`x < 8 m`), a lower-right room and an upper-right room
//!   (`y > 9.1 m`);
//! * door `w1 ↔ w2`: 0.85 m wide in the vertical wall at `x = 8 m`;
//! * door `w3 ↔ w4`: 0.80 m wide in the horizontal wall at `y = 9 m`;
//! * corner goal `w6`: 0.4 m from both walls of the left room's upper-left
//!   corner, inside the default inflation radius, reached from `w5`;
//! * a table, a cabinet and shelves as obstacles.
//!
//! These are the three situations of Del Duchetto et al. (RA-L 2018) in which the
//! Scitos G5's planner fails and a recovery is demonstrated: narrow doors (both
//! directions) and a goal very close to a wall.
//!
//! Regenerate the committed files with
//! `SPAIR_REGENERATE_DEMOS=1 cargo test --test nav_maps lab_map`.

use super::map::OccupancyGrid;
use super::topo::{TopoEdge, TopoMap, TopoNode};
use super::NavError;
use std::f64::consts::FRAC_PI_2;
use std::path::Path;

/// Metres per cell.
pub const RESOLUTION: f64 = 0.05;
/// Floor width (m).
pub const WIDTH_M: f64 = 20.0;
/// Floor height (m).
pub const HEIGHT_M: f64 = 15.0;
/// Wall thickness (m).
pub const WALL: f64 = 0.1;
/// Door `w1 ↔ w2`: y range in the wall at x = 8 m.
pub const DOOR_12: (f64, f64) = (4.0, 4.85);
/// Door `w3 ↔ w4`: x range in the wall at y = 9 m.
pub const DOOR_34: (f64, f64) = (14.0, 14.8);

/// Mark cells whose centres lie in `[x0, x1) × [y0, y1)` (m) with `v`.
fn fill(grid: &mut OccupancyGrid, x0: f64, y0: f64, x1: f64, y1: f64, v: i8) {
    let g = grid.geometry;
    for iy in 0..g.height {
        let cy = (iy as f64 + 0.5) * g.resolution;
        if cy < y0 || cy >= y1 {
            continue;
        }
        for ix in 0..g.width {
            let cx = (ix as f64 + 0.5) * g.resolution;
            if cx >= x0 && cx < x1 {
                grid.set(ix, iy, v);
            }
        }
    }
}

/// The occupancy grid of the laboratory.
pub fn lab_grid() -> OccupancyGrid {
    let w = (WIDTH_M / RESOLUTION).round() as usize;
    let h = (HEIGHT_M / RESOLUTION).round() as usize;
    let mut g = OccupancyGrid::new(w, h, RESOLUTION, [0.0, 0.0, 0.0], 0);
    // Outer walls.
    fill(&mut g, 0.0, 0.0, WIDTH_M, WALL, 100);
    fill(&mut g, 0.0, HEIGHT_M - WALL, WIDTH_M, HEIGHT_M, 100);
    fill(&mut g, 0.0, 0.0, WALL, HEIGHT_M, 100);
    fill(&mut g, WIDTH_M - WALL, 0.0, WIDTH_M, HEIGHT_M, 100);
    // Vertical wall at x = 8 m with door w1 ↔ w2.
    fill(&mut g, 8.0, 0.0, 8.0 + WALL, DOOR_12.0, 100);
    fill(&mut g, 8.0, DOOR_12.1, 8.0 + WALL, HEIGHT_M, 100);
    // Horizontal wall at y = 9 m (right part) with door w3 ↔ w4.
    fill(&mut g, 8.0 + WALL, 9.0, DOOR_34.0, 9.0 + WALL, 100);
    fill(&mut g, DOOR_34.1, 9.0, WIDTH_M, 9.0 + WALL, 100);
    // Furniture.
    fill(&mut g, 2.0, 6.0, 4.0, 7.0, 100); // table, left room
    fill(&mut g, 17.0, WALL, 19.5, 1.0, 100); // cabinet, lower-right room
    fill(&mut g, 10.0, 13.0, 12.0, HEIGHT_M - WALL, 100); // shelves, upper-right room
    g
}

/// The waypoints and edges of the laboratory (both directions of every edge).
pub fn lab_topo() -> TopoMap {
    let door12 = 0.5 * (DOOR_12.0 + DOOR_12.1);
    let door34 = 0.5 * (DOOR_34.0 + DOOR_34.1);
    let node = |name: &str, x: f64, y: f64, yaw: f64| TopoNode {
        name: name.into(),
        x,
        y,
        yaw,
    };
    let nodes = vec![
        node("w1", 7.0, door12, 0.0),
        node("w2", 9.2, door12, 0.0),
        node("w3", door34, 8.0, FRAC_PI_2),
        node("w4", door34, 10.2, FRAC_PI_2),
        node("w5", 3.0, 12.0, FRAC_PI_2),
        // 0.4 m from the inner faces of the left and top walls.
        node("w6", WALL + 0.4, HEIGHT_M - WALL - 0.4, FRAC_PI_2),
    ];
    let mut edges = Vec::new();
    for (a, b) in [
        ("w1", "w2"),
        ("w3", "w4"),
        ("w5", "w6"),
        ("w2", "w3"),
        ("w1", "w5"),
    ] {
        for (f, t) in [(a, b), (b, a)] {
            edges.push(TopoEdge {
                from: f.into(),
                to: t.into(),
                action: "move_base".into(),
            });
        }
    }
    TopoMap {
        name: "lab".into(),
        nodes,
        edges,
    }
}

/// Write `lab.yaml`, `lab.pgm` and `lab_topo.yaml` into `dir`.
pub fn write_lab_demo(dir: &Path) -> Result<(), NavError> {
    std::fs::create_dir_all(dir).map_err(|source| NavError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    lab_grid().save(&dir.join("lab.yaml"))?;
    lab_topo().save(&dir.join("lab_topo.yaml"))
}
