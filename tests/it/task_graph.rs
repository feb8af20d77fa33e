//! Task graph: transition counts, exploring nodes, exports, label files and the
//! IMP library learned from labelled demonstrations.

use spair::primitive::RolloutSpec;
use spair::signal::TimeSeries;
use spair::task::{
    dot::to_dot, label_path, read_labels, segments, svg, ImpLibrary, LabelledDemo, LearnParams,
    Milestone, NodeKind, TaskError, TaskGraph,
};
use std::path::Path;

#[test]
fn transition_counts_of_known_sequences_are_exact() {
    let seqs = vec![
        vec![0, 0, 0, 1, 1, 2, 2],
        vec![0, 1, 1, 1, 2],
        vec![0, 0, 2],
        vec![0, 1, 0, 1, 2],
    ];
    let g = TaskGraph::from_label_sequences(&seqs);
    let b = |k| g.behaviour(k).expect("behaviour node");
    let (s, goal) = (g.start(), g.goal());
    assert_eq!(g.demonstrations(), 4);
    assert_eq!(g.count(s, b(0)), 4);
    assert_eq!(g.count(b(0), b(1)), 4);
    assert_eq!(g.count(b(1), b(0)), 1);
    assert_eq!(g.count(b(0), b(2)), 1);
    assert_eq!(g.count(b(1), b(2)), 3);
    assert_eq!(g.count(b(2), goal), 4);
    assert_eq!(g.count(b(2), b(0)), 0);
    assert_eq!(g.edges().len(), 6);
    assert_eq!(g.edges().iter().map(|e| e.count).sum::<u64>(), 17);
    assert!((g.frequency(b(0), b(1)) - 0.8).abs() < 1e-15);
    assert!((g.frequency(b(0), b(2)) - 0.2).abs() < 1e-15);
    assert!((g.frequency(b(1), b(2)) - 0.75).abs() < 1e-15);
    assert_eq!(g.frequency(goal, b(0)), 0.0);
    assert_eq!(g.nodes()[s].kind, NodeKind::Milestone(Milestone::Start));
    assert_eq!(g.nodes()[goal].kind, NodeKind::Milestone(Milestone::Goal));
    g.validate().expect("valid");
}

#[test]
fn exploring_nodes_branch_the_graph() {
    let mut g = TaskGraph::from_label_sequences(&[vec![0, 1, 2], vec![0, 1, 2]]);
    let (b1, b2) = (g.behaviour(1).expect("b1"), g.behaviour(2).expect("b2"));
    let e = g.add_exploring_node(b1, 7, b2).expect("exploring node");
    assert_eq!(
        g.nodes()[e].kind,
        NodeKind::Exploring {
            via_primitive: 7,
            from: b1,
            to: b2
        }
    );
    assert_eq!(g.count(b1, e), 0);
    assert_eq!(g.count(e, b2), 0);
    assert!(g.edges().iter().any(|x| x.from == b1 && x.to == e));
    assert_eq!(g.exploring_nodes().collect::<Vec<_>>(), vec![e]);
    // Running the branch once changes the frequencies out of b1.
    g.record_transition(b1, e).expect("edge");
    g.record_transition(e, b2).expect("edge");
    assert!((g.frequency(b1, e) - 1.0 / 3.0).abs() < 1e-15);
    assert!((g.frequency(b1, b2) - 2.0 / 3.0).abs() < 1e-15);
    // Refused: unknown nodes, out of the goal, into the start.
    assert!(matches!(
        g.add_exploring_node(99, 1, b2),
        Err(TaskError::UnknownNode(99))
    ));
    assert!(matches!(
        g.add_exploring_node(b1, 1, 99),
        Err(TaskError::UnknownNode(99))
    ));
    assert!(g.add_exploring_node(g.goal(), 1, b2).is_err());
    assert!(g.add_exploring_node(b1, 1, g.start()).is_err());
    // A branch may rejoin an earlier node (a retry loop).
    let back = g.add_exploring_node(b2, 0, b1).expect("loop");
    g.validate().expect("valid");
    let dot = to_dot(&g);
    assert!(dot.contains(&format!("n{b1} -> n{e}")));
    assert!(dot.contains(&format!("n{back} -> n{b1}")));
    let s = svg::to_svg(&g).expect("svg");
    assert!(s.contains(&format!("E{e}: via B7")));
}

#[test]
fn dot_and_svg_exports_show_nodes_and_frequencies() {
    let g = TaskGraph::from_label_sequences(&[vec![0, 1, 2], vec![0, 2], vec![0, 1, 2]]);
    let dot = to_dot(&g);
    assert!(dot.starts_with("digraph task {"));
    assert!(dot.contains("shape=doublecircle"));
    assert!(dot.contains("label=\"2 (67%)\""), "{dot}");
    assert!(dot.contains("label=\"1 (33%)\""));
    assert!(dot.contains("label=\"3 (100%)\""));
    let lay = svg::layout(&g);
    let b = |k| g.behaviour(k).expect("node");
    assert_eq!(lay.layer[g.start()], 0);
    assert_eq!(lay.layer[b(0)], 1);
    assert_eq!(lay.layer[b(1)], 2);
    // Longest-path layering: B0 -> B1 -> B2 is a chain even though B0 -> B2 exists.
    assert_eq!(lay.layer[b(2)], 3);
    assert_eq!(lay.layer[g.goal()], 4);
    assert!(lay.position[b(1)].0 < lay.position[b(2)].0);
    let s = svg::to_svg(&g).expect("svg");
    assert!(s.starts_with("<svg"));
    for text in [
        "start", "goal", "B0", "B1", "B2", "2 (67%)", "1 (33%)", "3 (100%)",
    ] {
        assert!(
            s.contains(&format!(">{text}<")) || s.contains(&format!(">\n{text}")),
            "missing {text}"
        );
    }
    assert!(s.contains("<circle"));
    assert!(s.contains("<polygon") || s.contains("<polyline"));
}

#[test]
fn segments_are_contiguous_runs() {
    let s = segments(&[3, 3, 1, 1, 1, 3, 0]);
    let runs: Vec<(u32, usize, usize)> = s.iter().map(|g| (g.state, g.first, g.last)).collect();
    assert_eq!(runs, vec![(3, 0, 1), (1, 2, 4), (3, 5, 5), (0, 6, 6)]);
    assert!(segments(&[]).is_empty());
}

fn write(path: &Path, text: &str) {
    std::fs::write(path, text).expect("write test file");
}

/// A demo CSV with columns time,a,b and its labels: states 0, 1, 2 for 60, 40, 50
/// rows at 100 Hz, `scale` scaling the motion.
fn demo_text(scale: f64) -> (String, String) {
    let mut demo = String::from("time,a,b\n");
    let mut labels = String::from("time,state\n");
    let mj = |s: f64| s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
    let bounds = [(0usize, 60usize, 0u32), (60, 100, 1), (100, 150, 2)];
    for (lo, hi, st) in bounds {
        for k in lo..hi {
            let t = k as f64 * 0.01;
            let s = (k - lo) as f64 / (hi - lo) as f64;
            let (a, b) = match st {
                0 => (scale * mj(s), 0.0),
                1 => (scale, 0.5 * scale * mj(s)),
                _ => (scale * (1.0 - mj(s)), 0.5 * scale),
            };
            demo.push_str(&format!("{t},{a},{b}\n"));
            labels.push_str(&format!("{t},{st}\n"));
        }
    }
    (demo, labels)
}

fn labelled(dir: &Path, name: &str, scale: f64) -> LabelledDemo {
    let (d, l) = demo_text(scale);
    let dp = dir.join(format!("{name}.csv"));
    write(&dp, &d);
    let lp = label_path(dir, &dp);
    write(&lp, &l);
    let time: Vec<f64> = (0..150).map(|k| k as f64 * 0.01).collect();
    let rec = spair::signal::read_csv(&dp, &spair::signal::CsvSpec::default()).expect("demo");
    assert_eq!(rec.series.time, time);
    LabelledDemo {
        path: dp,
        series: rec.series,
        labels: read_labels(&lp).expect("labels"),
    }
}

#[test]
fn library_learns_one_primitive_per_state_and_round_trips() {
    let dir = tempfile::tempdir().expect("tempdir");
    let demos = vec![
        labelled(dir.path(), "d1", 1.0),
        labelled(dir.path(), "d2", 1.2),
    ];
    let params = LearnParams {
        columns: vec!["a".into(), "b".into()],
        ..LearnParams::default()
    };
    let mut lib = ImpLibrary::learn(&demos, &params).expect("learn");
    assert_eq!(
        lib.imps.iter().map(|i| i.id).collect::<Vec<_>>(),
        vec![0, 1, 2]
    );
    let g = &lib.graph;
    assert_eq!(g.count(g.start(), g.behaviour(0).expect("b0")), 2);
    assert_eq!(g.count(g.behaviour(2).expect("b2"), g.goal()), 2);
    let imp1 = lib.imp(1).expect("imp 1");
    assert!(imp1.monitor.is_none());
    assert_eq!(imp1.node, g.behaviour(1).expect("b1"));
    // Segments share their boundary row: state 1 covers rows 60..=100.
    assert_eq!(
        (imp1.segments[0].first_row, imp1.segments[0].last_row),
        (60, 100)
    );
    let st = &imp1.primitive.stats;
    assert_eq!(st.count, 2);
    assert!((st.duration_mean - 0.4).abs() < 1e-9);
    assert!((st.goal_mean[1] - 0.55).abs() < 1e-9, "{:?}", st.goal_mean);
    // Rollout reaches its mean goal.
    let r = imp1
        .primitive
        .rollout(&RolloutSpec::default())
        .expect("rollout");
    let last = r.row(r.time.len() - 1);
    assert!((last[1] - 0.55).abs() < 1e-3 * 0.6);
    // Exploring branches through the library check the primitive exists.
    let (b1, b2) = (g.behaviour(1).expect("b1"), g.behaviour(2).expect("b2"));
    assert!(matches!(
        lib.add_exploring_node(b1, 9, b2),
        Err(TaskError::UnknownPrimitive(9))
    ));
    lib.add_exploring_node(b1, 0, b2).expect("exploring");
    // Round trip through the versioned file.
    let path = dir.path().join("imp.json");
    lib.save(&path).expect("save");
    let back = ImpLibrary::load(&path).expect("load");
    assert_eq!(back, lib);
    let text = std::fs::read_to_string(&path).expect("read");
    assert!(text.contains("\"format\": \"spair.imp_library\""));
    assert!(text.contains("\"spair_version\""));
    // A tampered file is refused.
    let broken = text.replacen("\"node\": 3", "\"node\": 0", 1);
    assert_ne!(broken, text);
    write(&path, &broken);
    assert!(matches!(
        ImpLibrary::load(&path),
        Err(TaskError::Inconsistent(_))
    ));
    write(
        &path,
        "{\"format\": \"spair.segmentation\", \"version\": 1}",
    );
    assert!(ImpLibrary::load(&path).is_err());
}

#[test]
fn bad_label_files_give_errors_naming_file_and_line() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = dir.path().join("x.labels.csv");
    let msg = |text: &str| {
        write(&p, text);
        read_labels(&p).expect_err("should fail").to_string()
    };
    let m = msg("time,label\n0,1\n");
    assert!(
        m.contains("x.labels.csv") && m.contains("line 1") && m.contains("`state`"),
        "{m}"
    );
    let m = msg("time,state\n0,0\n0.1,zero\n");
    assert!(m.contains("line 3") && m.contains("zero"), "{m}");
    let m = msg("time,state\n0,0\n0.1,-1\n");
    assert!(m.contains("line 3"), "{m}");
    let m = msg("time,state\n0,0\n0.1\n");
    assert!(m.contains("line 3"), "{m}");
    let m = msg("time,state\n");
    assert!(m.contains("no label row"), "{m}");
    let m = read_labels(&dir.path().join("missing.labels.csv"))
        .expect_err("missing")
        .to_string();
    assert!(m.contains("missing.labels.csv"), "{m}");

    // Mismatches against the demonstration.
    let series = TimeSeries::new(vec![0.0, 0.1, 0.2], vec!["a".into()], vec![0.0, 1.0, 2.0])
        .expect("series");
    let demo = Path::new("demo.csv");
    write(&p, "time,state\n0,0\n0.1,0\n");
    let m = read_labels(&p)
        .expect("ok")
        .check_against(&series, demo)
        .expect_err("count")
        .to_string();
    assert!(
        m.contains("x.labels.csv") && m.contains("2 label rows") && m.contains("3 data rows"),
        "{m}"
    );
    write(&p, "time,state\n0,0\n0.1,0\n0.25,1\n");
    let m = read_labels(&p)
        .expect("ok")
        .check_against(&series, demo)
        .expect_err("time")
        .to_string();
    assert!(m.contains("line 4") && m.contains("0.25"), "{m}");
    write(&p, "time,state\n0,0\n0.1000000001,0\n0.2,1\n");
    read_labels(&p)
        .expect("ok")
        .check_against(&series, demo)
        .expect("within tolerance");
}

#[test]
fn learning_reports_mismatched_labels() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut d = labelled(dir.path(), "d1", 1.0);
    d.labels.state.pop();
    d.labels.time.pop();
    let params = LearnParams {
        columns: vec!["a".into()],
        ..LearnParams::default()
    };
    let m = ImpLibrary::learn(&[d], &params)
        .expect_err("mismatch")
        .to_string();
    assert!(
        m.contains("d1.labels.csv") && m.contains("149 label rows"),
        "{m}"
    );
}

#[test]
fn layout_breaks_cycles_and_keeps_nodes_apart() {
    // B1 <-> B2 retry loop and an exploring branch.
    let mut g = TaskGraph::from_label_sequences(&[vec![0, 1, 2, 1, 2, 3], vec![0, 1, 2, 3]]);
    let (b1, b2) = (g.behaviour(1).expect("b1"), g.behaviour(2).expect("b2"));
    let e = g.add_exploring_node(b1, 0, b2).expect("exploring");
    let lay = svg::layout(&g);
    assert_eq!(lay.layer[g.start()], 0);
    assert!(lay.layer[b1] < lay.layer[e] && lay.layer[e] < lay.layer[b2]);
    assert!(lay
        .layer
        .iter()
        .enumerate()
        .all(|(i, &l)| i == g.goal() || l < lay.layer[g.goal()]));
    for i in 0..lay.position.len() {
        for j in 0..i {
            assert_ne!(
                lay.position[i], lay.position[j],
                "nodes {i} and {j} overlap"
            );
        }
    }
    let s = svg::to_svg(&g).expect("svg");
    assert!(s.contains("1 (33%)") && s.contains("0 (0%)"));
}

#[test]
fn graphs_read_from_files_are_validated() {
    let g = TaskGraph::from_label_sequences(&[vec![0, 1]]);
    let json = serde_json::to_string(&g).expect("json");
    let back: TaskGraph = serde_json::from_str(&json).expect("parse");
    assert_eq!(back, g);
    back.validate().expect("valid");
    let into_start = json.replacen("\"to\":2", "\"to\":0", 1);
    assert_ne!(into_start, json);
    let bad: TaskGraph = serde_json::from_str(&into_start).expect("parse");
    assert!(bad.validate().is_err());
    let dup = json.replacen(
        "{\"behaviour\":{\"primitive\":1}}",
        "{\"behaviour\":{\"primitive\":0}}",
        1,
    );
    assert_ne!(dup, json);
    let bad: TaskGraph = serde_json::from_str(&dup).expect("parse");
    assert!(matches!(bad.validate(), Err(TaskError::Inconsistent(_))));
}
