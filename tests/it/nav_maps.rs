//! Maps (map_server format), costmaps, ray casting, topological maps and the
//! shipped laboratory map.

use approx::assert_relative_eq;
use spair::nav::costmap::{INSCRIBED, LETHAL, NO_INFORMATION};
use spair::nav::lab_map;
use spair::nav::map::Pgm;
use spair::nav::{
    cast_ray, Cell, CostThreshold, Costmap, InflationParams, MapMeta, MapMode, NavError,
    OccupancyGrid, ScanWindow, TopoMap, VirtualLaser,
};
use std::path::{Path, PathBuf};

const YAML: &str = "image: m.pgm\nresolution: 0.5\norigin: [1.0, 2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// Load `yaml` + `pgm` from a temp dir.
fn load(yaml: &str, pgm: &[u8]) -> Result<OccupancyGrid, NavError> {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "m.pgm", pgm);
    let y = write(dir.path(), "m.yaml", yaml.as_bytes());
    OccupancyGrid::load(&y)
}

fn err_text(yaml: &str, pgm: &[u8]) -> String {
    match load(yaml, pgm) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

const P2_GOOD: &[u8] =
    b"P2\n# a 4x3 test map\n4 3\n255\n0 254 205 254\n254 254 254 254\n254 254 254 0\n";

#[test]
fn parses_ascii_pgm_with_map_server_rules() {
    let g = load(YAML, P2_GOOD).unwrap();
    assert_eq!((g.geometry.width, g.geometry.height), (4, 3));
    assert_eq!(g.geometry.resolution, 0.5);
    assert_eq!(g.geometry.origin, [1.0, 2.0, 0.0]);
    // Image row 0 is the top of the map: image (0, 0) black -> grid (0, 2).
    assert_eq!(g.cell(0, 2), Cell::Occupied);
    assert_eq!(g.cell(2, 2), Cell::Unknown); // 205: p = 0.196..., not < 0.196
    assert_eq!(g.cell(1, 2), Cell::Free);
    assert_eq!(g.cell(3, 0), Cell::Occupied); // image bottom-right
    assert_eq!(g.cell(0, 0), Cell::Free);
    // World <-> cell.
    assert_eq!(g.geometry.world_to_cell(1.1, 2.1), Some((0, 0)));
    assert_eq!(g.geometry.world_to_cell(2.9, 3.4), Some((3, 2)));
    assert_eq!(g.geometry.world_to_cell(0.9, 2.1), None);
    let (cx, cy) = g.geometry.cell_to_world(3, 2);
    assert_relative_eq!(cx, 2.75, epsilon = 1e-12);
    assert_relative_eq!(cy, 3.25, epsilon = 1e-12);
}

#[test]
fn parses_binary_8_and_16_bit_pgm_negate_and_scale() {
    let mut p5 = b"P5\n2 2\n255\n".to_vec();
    p5.extend_from_slice(&[0, 255, 128, 60]);
    let g = load(YAML, &p5).unwrap();
    assert_eq!(g.cell(0, 1), Cell::Occupied);
    assert_eq!(g.cell(1, 1), Cell::Free);
    assert_eq!(g.cell(0, 0), Cell::Unknown); // p = 0.498
    assert_eq!(g.cell(1, 0), Cell::Occupied); // p = 0.765
                                              // negate: p = v / 255.
    let neg = YAML.replace("negate: 0", "negate: 1");
    let g = load(&neg, &p5).unwrap();
    assert_eq!(g.cell(0, 1), Cell::Free);
    assert_eq!(g.cell(1, 1), Cell::Occupied);
    // 16-bit, big endian.
    let mut p16 = b"P5 2 1 65535\n".to_vec();
    p16.extend_from_slice(&[0, 0, 0xff, 0xff]);
    let g = load(YAML, &p16).unwrap();
    assert_eq!(g.cell(0, 0), Cell::Occupied);
    assert_eq!(g.cell(1, 0), Cell::Free);
    // scale mode: 128 -> p = 0.498 -> 99 (0.498 - 0.196) / (0.65 - 0.196) = 65.9 -> 65.
    let sc = format!("{YAML}mode: scale\n");
    let g = load(&sc, &p5).unwrap();
    assert_eq!(g.get(0, 0), Some(65));
    // raw mode: the value itself (60 at grid (1, 0)).
    let g = load(&format!("{YAML}mode: raw\n"), &p5).unwrap();
    assert_eq!(g.get(1, 0), Some(60));
    let meta = MapMeta::parse(Path::new("x.yaml"), &sc).unwrap();
    assert_eq!(meta.mode, MapMode::Scale);
    // Boolean negate is accepted too.
    assert!(
        MapMeta::parse(
            Path::new("x.yaml"),
            &YAML.replace("negate: 0", "negate: true")
        )
        .unwrap()
        .negate
    );
}

#[test]
fn rejects_malformed_files_with_clear_errors() {
    let cases: Vec<(&str, String, Vec<u8>, &str)> = vec![
        (
            "bad magic",
            YAML.into(),
            b"P6\n1 1\n255\n\0\0\0".to_vec(),
            "m.pgm: line 1: bad magic `P6`",
        ),
        (
            "truncated P5",
            YAML.into(),
            b"P5\n3 2\n255\n\0\0\0\0".to_vec(),
            "truncated pixel data: 3×2 at 1 byte(s) per pixel needs 6 bytes, found 4",
        ),
        (
            "truncated 16-bit",
            YAML.into(),
            b"P5\n2 1\n1000\n\0\0\0".to_vec(),
            "needs 4 bytes, found 3",
        ),
        (
            "P5 size mismatch",
            YAML.into(),
            b"P5\n1 1\n255\n\0\0".to_vec(),
            "width/height mismatch",
        ),
        (
            "P2 too many values",
            YAML.into(),
            b"P2\n2 1\n255\n0 0 0\n".to_vec(),
            "line 4: width/height mismatch: header says 2×1 = 2 pixels",
        ),
        (
            "P2 too few values",
            YAML.into(),
            b"P2\n2 2\n255\n0 0 0\n".to_vec(),
            "truncated pixel data: header says 2×2 = 4 pixels, found 3",
        ),
        (
            "bad header",
            YAML.into(),
            b"P2\n# c\nabc 2\n255\n".to_vec(),
            "line 3: header width `abc` is not a non-negative integer",
        ),
        (
            "maxval",
            YAML.into(),
            b"P2\n1 1\n70000\n0\n".to_vec(),
            "maxval 70000 must be in 1..=65535",
        ),
        (
            "pixel above maxval",
            YAML.into(),
            b"P2\n1 1\n15\n16\n".to_vec(),
            "line 4: pixel value 16 exceeds maxval 15",
        ),
        (
            "zero size",
            YAML.into(),
            b"P5\n0 3\n255\n".to_vec(),
            "width and height must be > 0",
        ),
        (
            "missing key",
            YAML.replace("resolution: 0.5\n", ""),
            P2_GOOD.to_vec(),
            "m.yaml: missing required key `resolution`",
        ),
        (
            "negative resolution",
            YAML.replace("0.5", "-0.5"),
            P2_GOOD.to_vec(),
            "m.yaml: line 2: field `resolution`: must be a positive number",
        ),
        (
            "threshold range",
            YAML.replace("0.65", "1.5"),
            P2_GOOD.to_vec(),
            "line 5: field `occupied_thresh`: must be in [0, 1], got 1.5",
        ),
        (
            "thresholds order",
            YAML.replace("0.196", "0.7"),
            P2_GOOD.to_vec(),
            "free_thresh 0.7 is above occupied_thresh 0.65",
        ),
        (
            "image missing",
            YAML.replace("m.pgm", "nowhere.pgm"),
            P2_GOOD.to_vec(),
            "line 1: field `image`: image file",
        ),
        (
            "origin",
            YAML.replace("[1.0, 2.0, 0.0]", "[1.0, 2.0]"),
            P2_GOOD.to_vec(),
            "field `origin`: must be [x, y, yaw]",
        ),
        (
            "mode",
            format!("{YAML}mode: fancy\n"),
            P2_GOOD.to_vec(),
            "field `mode`: must be trinary, scale or raw, got `fancy`",
        ),
        (
            "negate",
            YAML.replace("negate: 0", "negate: 2"),
            P2_GOOD.to_vec(),
            "field `negate`",
        ),
        (
            "yaml syntax",
            "image: [m.pgm\nresolution: 0.5\n".into(),
            P2_GOOD.to_vec(),
            "m.yaml: ",
        ),
        (
            "yaml type",
            YAML.replace("0.5", "fine"),
            P2_GOOD.to_vec(),
            "resolution: invalid type",
        ),
    ];
    for (what, yaml, pgm, want) in cases {
        let msg = err_text(&yaml, &pgm);
        assert!(msg.contains(want), "{what}: `{msg}` lacks `{want}`");
    }
    // YAML syntax errors carry a line.
    let msg = err_text("image: [m.pgm\nresolution: 0.5\n", P2_GOOD);
    assert!(msg.contains("line"), "{msg}");
}

#[test]
fn write_read_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let mut g = OccupancyGrid::new(7, 5, 0.1, [-1.5, 2.25, 0.0], 0);
    g.set(0, 0, 100);
    g.set(6, 4, 100);
    g.set(3, 2, -1);
    let y = dir.path().join("out.yaml");
    g.save(&y).unwrap();
    assert!(dir.path().join("out.pgm").is_file());
    let back = OccupancyGrid::load(&y).unwrap();
    assert_eq!(back, g);
    let pgm = Pgm::parse(
        Path::new("out.pgm"),
        &std::fs::read(dir.path().join("out.pgm")).unwrap(),
    )
    .unwrap();
    // Top image row holds grid row 4: (6, 4) occupied -> pixel 6 black.
    assert_eq!(pgm.pixels[6], 0);
    assert_eq!(pgm.pixels[2 * 7 + 3], 205);
}

/// 10 m × 10 m free grid at 0.05 m with a wall whose face is at x = 7.5 m.
fn wall_grid() -> OccupancyGrid {
    let mut g = OccupancyGrid::new(200, 200, 0.05, [0.0, 0.0, 0.0], 0);
    for iy in 0..200 {
        for ix in 150..153 {
            g.set(ix, iy, 100);
        }
    }
    g
}

#[test]
fn ray_casting_against_a_wall_is_exact() {
    let g = wall_grid();
    let hit = cast_ray(&g, 2.0, 5.0, 0.0, 10.0);
    assert_relative_eq!(hit.distance, 5.5, epsilon = 1e-9);
    assert_eq!(hit.cell, Some((150, 100)));
    for deg in [10.0f64, 30.0, -30.0, 40.0] {
        let a = deg.to_radians();
        let d = cast_ray(&g, 2.0, 5.0, a, 20.0).distance;
        assert_relative_eq!(d, 5.5 / a.cos(), epsilon = 1e-9);
    }
    // Out of range, and away from the wall (leaves the grid).
    assert_eq!(cast_ray(&g, 2.0, 5.0, 0.0, 3.0).distance, 3.0);
    assert_eq!(
        cast_ray(&g, 2.0, 5.0, std::f64::consts::PI, 50.0).distance,
        50.0
    );
    // Starting inside an obstacle.
    assert_eq!(cast_ray(&g, 7.51, 5.0, 1.0, 3.0).distance, 0.0);
    // A rotated map: the same wall seen through a rotated origin.
    let mut r = wall_grid();
    r.geometry.origin = [1.0, 1.0, std::f64::consts::FRAC_PI_2];
    // Grid x axis points along world +y; the wall face is at world y = 1 + 7.5.
    let d = cast_ray(&r, 0.0, 3.0, std::f64::consts::FRAC_PI_2, 20.0).distance;
    assert_relative_eq!(d, 5.5, epsilon = 1e-9);
}

#[test]
fn virtual_laser_orientation_and_circle() {
    let g = wall_grid();
    let laser = VirtualLaser::new(4, 6.0).unwrap();
    let s = laser.scan(&g, 2.0, 5.0, 0.0);
    assert_relative_eq!(s[0], 5.5, epsilon = 1e-9); // +x
    assert_eq!(&s[1..], &[6.0, 6.0, 6.0]);
    let s = laser.scan(&g, 2.0, 5.0, std::f64::consts::FRAC_PI_2);
    assert_relative_eq!(s[3], 5.5, epsilon = 1e-9); // θ + 3π/2 = +x
                                                    // A circular wall of inner radius 2 m around the robot.
    let mut c = OccupancyGrid::new(200, 200, 0.05, [0.0, 0.0, 0.0], 0);
    for iy in 0..200 {
        for ix in 0..200 {
            let (x, y) = c.geometry.cell_to_world(ix, iy);
            let r = (x - 5.0).hypot(y - 5.0);
            if (2.0..2.3).contains(&r) {
                c.set(ix, iy, 100);
            }
        }
    }
    let laser = VirtualLaser::default();
    assert_eq!(laser.n_rays, 30);
    let s = laser.scan(&c, 5.0, 5.0, 0.3);
    assert_eq!(s.len(), 30);
    for d in &s {
        assert!((d - 2.0).abs() < 0.05, "{s:?}");
    }
    let short = VirtualLaser::new(30, 1.5).unwrap().scan(&c, 5.0, 5.0, 0.0);
    assert!(short.iter().all(|d| *d == 1.5));
    assert!(VirtualLaser::new(0, 1.0).is_err());
    assert!(VirtualLaser::new(30, -1.0).is_err());
}

#[test]
fn scan_window_stacks_oldest_first() {
    let mut w = ScanWindow::new(3, 10).unwrap();
    assert!(w.features().is_none() && w.features_padded().is_none());
    for k in 0..10 {
        w.push(vec![k as f64; 3]).unwrap();
    }
    let f = w.features().unwrap();
    assert_eq!(f.len(), 30);
    assert_eq!(f[0], 0.0);
    assert_eq!(f[29], 9.0);
    w.push(vec![10.0; 3]).unwrap();
    let f = w.features().unwrap();
    assert_eq!((f[0], f[29]), (1.0, 10.0));
    assert!(w.push(vec![0.0; 2]).is_err());
    let mut p = ScanWindow::new(2, 3).unwrap();
    p.push(vec![1.0, 2.0]).unwrap();
    p.push(vec![3.0, 4.0]).unwrap();
    assert_eq!(
        p.features_padded().unwrap(),
        vec![1.0, 2.0, 1.0, 2.0, 3.0, 4.0]
    );
}

#[test]
fn inflation_costs_follow_costmap_2d() {
    let mut g = OccupancyGrid::new(41, 41, 0.05, [0.0, 0.0, 0.0], 0);
    g.set(20, 20, 100);
    g.set(0, 40, -1);
    let params = InflationParams::default();
    let cm = Costmap::from_grid(&g, params).unwrap();
    assert_eq!(cm.cost(20, 20), Some(LETHAL));
    assert_eq!(cm.cost(25, 20), Some(INSCRIBED)); // 0.25 m
    assert_eq!(cm.cost(26, 20), Some(INSCRIBED)); // 0.30 m = inscribed radius
                                                  // 0.40 m: floor(252 exp(-10 (0.40 - 0.30))) = floor(92.7) = 92.
    assert_eq!(cm.cost(28, 20), Some(92));
    assert_eq!(cm.cost(20, 28), Some(92));
    // Diagonal (6, 6) cells: d = 0.4243 m -> floor(252 exp(-1.2426)) = 72.
    let d = (72.0f64).sqrt() * 0.05;
    let want = (252.0 * (-10.0 * (d - 0.3)).exp()) as u8;
    assert_eq!(cm.cost(26, 26), Some(want));
    assert_eq!(want, 72);
    assert_eq!(cm.cost(32, 20), Some(0)); // 0.60 m > inflation radius
    assert_eq!(cm.cost(0, 40), Some(NO_INFORMATION));
    assert_eq!(params.cost_at(0.55), (252.0 * (-2.5f64).exp()) as u8);
    // Costs fall monotonically with distance.
    let row: Vec<u8> = (20..32).map(|ix| cm.cost(ix, 20).unwrap()).collect();
    assert!(row.windows(2).all(|w| w[0] >= w[1]), "{row:?}");
    // World <-> cell.
    assert_eq!(cm.world_to_cell(1.025, 1.025), Some((20, 20)));
    let (cx, cy) = cm.cell_to_world(20, 20);
    assert_relative_eq!(cx, 1.025, epsilon = 1e-12);
    assert_relative_eq!(cy, 1.025, epsilon = 1e-12);
    assert_eq!(cm.cost_at_world(1.425, 1.025), Some(92));
    // Rays stop at lethal cells, or at a cost threshold.
    let lethal = cast_ray(&cm, 0.025, 1.025, 0.0, 5.0);
    assert_relative_eq!(lethal.distance, 0.975, epsilon = 1e-9);
    let inscribed = CostThreshold {
        costmap: &cm,
        threshold: INSCRIBED,
    };
    assert_relative_eq!(
        cast_ray(&inscribed, 0.025, 1.025, 0.0, 5.0).distance,
        0.675,
        epsilon = 1e-9
    );
    // Local window: same costs at the same world points, unknown outside.
    let local = cm.local_window(0.3, 1.0, 1.0);
    assert_eq!(local.geometry.width, 20);
    for (x, y) in [(0.31, 1.02), (0.72, 1.33), (0.05, 0.55)] {
        assert_eq!(
            local.cost_at_world(x, y),
            cm.cost_at_world(x, y),
            "({x}, {y})"
        );
    }
    assert_eq!(local.cost(0, 0), Some(NO_INFORMATION)); // x < 0
                                                        // Bad parameters.
    let bad = InflationParams {
        inflation_radius: 0.1,
        ..params
    };
    assert!(Costmap::from_grid(&g, bad)
        .unwrap_err()
        .to_string()
        .contains("inflation_radius"));
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn lab_map_is_reproducible_and_has_the_paper_situations() {
    let shipped = repo().join("demos/maps");
    if std::env::var_os("SPAIR_REGENERATE_DEMOS").is_some() {
        lab_map::write_lab_demo(&shipped).unwrap();
    }
    let dir = tempfile::tempdir().unwrap();
    lab_map::write_lab_demo(dir.path()).unwrap();
    for f in ["lab.yaml", "lab.pgm", "lab_topo.yaml"] {
        let a = std::fs::read(dir.path().join(f)).unwrap();
        let b = std::fs::read(shipped.join(f)).unwrap_or_default();
        assert!(
            a == b,
            "demos/maps/{f} differs from the generator; regenerate it"
        );
    }
    let g = OccupancyGrid::load(&shipped.join("lab.yaml")).unwrap();
    assert_eq!(g, lab_map::lab_grid());
    assert_eq!((g.geometry.width, g.geometry.height), (400, 300));
    let topo = TopoMap::load(&shipped.join("lab_topo.yaml")).unwrap();
    // Door widths measured by rays cast along the wall from the door's middle.
    let w1 = topo.node("w1").unwrap();
    let up = cast_ray(&g, 8.05, w1.y, std::f64::consts::FRAC_PI_2, 5.0).distance;
    let down = cast_ray(&g, 8.05, w1.y, -std::f64::consts::FRAC_PI_2, 5.0).distance;
    assert_relative_eq!(up + down, 0.85, epsilon = 1e-9);
    let w3 = topo.node("w3").unwrap();
    let right = cast_ray(&g, w3.x, 9.05, 0.0, 5.0).distance;
    let left = cast_ray(&g, w3.x, 9.05, std::f64::consts::PI, 5.0).distance;
    assert_relative_eq!(right + left, 0.80, epsilon = 1e-9);
    // w6 is 0.4 m from two walls: inside the default inflation radius.
    let w6 = topo.node("w6").unwrap();
    assert_relative_eq!(
        cast_ray(&g, w6.x, w6.y, std::f64::consts::PI, 5.0).distance,
        0.4,
        epsilon = 1e-9
    );
    assert_relative_eq!(
        cast_ray(&g, w6.x, w6.y, std::f64::consts::FRAC_PI_2, 5.0).distance,
        0.4,
        epsilon = 1e-9
    );
    let cm = Costmap::from_grid(&g, InflationParams::default()).unwrap();
    let c6 = cm.cost_at_world(w6.x, w6.y).unwrap();
    assert!(c6 > 0 && c6 < INSCRIBED, "cost at w6 = {c6}");
    // Every waypoint lies in free space.
    for n in &topo.nodes {
        assert_eq!(
            cm.cost_at_world(n.x, n.y).map(|c| c < INSCRIBED),
            Some(true),
            "{}",
            n.name
        );
    }
}

#[test]
fn topological_routes_and_errors() {
    let topo = TopoMap::load(&repo().join("demos/maps/lab_topo.yaml")).unwrap();
    let r = topo.route("w6", "w4").unwrap();
    assert_eq!(r, ["w6", "w5", "w1", "w2", "w3", "w4"]);
    assert_eq!(topo.route("w2", "w1").unwrap(), ["w2", "w1"]);
    assert_eq!(topo.route("w3", "w3").unwrap(), ["w3"]);
    let len = topo.route_length(&topo.route("w1", "w2").unwrap()).unwrap();
    assert_relative_eq!(len, 2.2, epsilon = 1e-9);
    assert!(matches!(
        topo.route("w1", "nope"),
        Err(NavError::UnknownNode(_))
    ));
    let p = Path::new("t.yaml");
    let one_way = "name: t\nnodes:\n  - {name: a, x: 0, y: 0, yaw: 0}\n  - {name: b, x: 1, y: 0, yaw: 0}\nedges:\n  - {from: a, to: b}\n";
    let t = TopoMap::parse(p, one_way).unwrap();
    assert_eq!(t.edges[0].action, "move_base");
    assert_eq!(t.route("a", "b").unwrap(), ["a", "b"]);
    assert!(matches!(t.route("b", "a"), Err(NavError::NoRoute { .. })));
    // Shorter multi-hop route beats a long direct edge.
    let tri = "name: t\nnodes:\n  - {name: a, x: 0, y: 0, yaw: 0}\n  - {name: b, x: 10, y: 0, yaw: 0}\n  - {name: c, x: 5, y: 0.1, yaw: 0}\n  - {name: d, x: 5, y: 30, yaw: 0}\nedges:\n  - {from: a, to: d}\n  - {from: d, to: b}\n  - {from: a, to: c}\n  - {from: c, to: b}\n";
    assert_eq!(
        TopoMap::parse(p, tri).unwrap().route("a", "b").unwrap(),
        ["a", "c", "b"]
    );
    for (yaml, want) in [
        (
            one_way.replace("to: b", "to: z"),
            "edge a -> z names unknown node `z`",
        ),
        (
            one_way.replace("name: b", "name: a"),
            "duplicate node name `a` (lines 3, 4)",
        ),
        (one_way.replace("x: 1, ", ""), "missing field `x`"),
        (
            one_way.replace("yaw: 0}\nedges", "yaw: 0, z: 1}\nedges"),
            "unknown field `z`",
        ),
        ("name: t\nnodes: []\n".into(), "no nodes"),
        (one_way.replace("x: 1,", "x: .nan,"), "non-finite pose"),
    ] {
        let msg = TopoMap::parse(p, &yaml).unwrap_err().to_string();
        assert!(
            msg.contains(want) && msg.starts_with("t.yaml: "),
            "`{msg}` lacks `{want}`"
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rt.yaml");
    t.save(&out).unwrap();
    assert_eq!(TopoMap::load(&out).unwrap(), t);
}
