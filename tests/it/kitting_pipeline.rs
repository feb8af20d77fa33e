//! The whole kitting pipeline on a one-object task: the same parameters give
//! the same `report.json` bytes, and the report's denominators are the ones a
//! user counts.

use spair::experiments::kitting::report::KittingReport;
use spair::experiments::kitting::{run_pipeline, KittingRunParams, PrimitivesFrom};
use std::path::PathBuf;

fn tiny(seed: u64) -> KittingRunParams {
    let mut p = KittingRunParams::new(PathBuf::from("robots/baxter.urdf"), seed);
    p.sim.objects = 1;
    p.demos = 1;
    p.nominal_runs = 3;
    p.anomaly_runs = 1;
    p.trials = 1;
    p.nominal_trials = 1;
    p
}

fn report_bytes(p: &KittingRunParams) -> String {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = run_pipeline(p, dir.path(), &|_| {}).expect("pipeline");
    serde_json::to_string_pretty(&KittingReport::new(p, &out)).expect("report")
}

#[test]
fn one_object_pipeline_gives_byte_identical_reports() {
    let mut p = tiny(3);
    for from in [PrimitivesFrom::Segmentation, PrimitivesFrom::Labels] {
        p.primitives_from = from;
        let first = report_bytes(&p);
        // Not assert_eq: the diff of two reports is pages long.
        assert!(
            first == report_bytes(&p),
            "{from:?}: same seed, different report.json"
        );
        check_denominators(&first);
    }
}

/// Two trials of one object each: the denominators are the objects given and
/// every cycle of both trials.
fn check_denominators(first: &str) {
    let v: serde_json::Value = serde_json::from_str(first).expect("json");
    let s = &v["summary"];
    assert_eq!(v["trials"].as_array().map(Vec::len), Some(2));
    let placed = s["objects_placed"].as_f64().expect("objects_placed");
    assert!([0.0, 0.5, 1.0].contains(&placed), "objects placed {placed}");
    assert!(s["false_alarms_per_cycle"]
        .as_f64()
        .is_some_and(|x| x >= 0.0));
    assert!(
        v.get("timings_s").is_none(),
        "wall-clock timings make reports differ"
    );
}

#[test]
fn one_object_pipeline_learns_its_task_from_the_segmentation() {
    let mut p = tiny(4);
    assert_eq!(
        p.primitives_from,
        PrimitivesFrom::Segmentation,
        "the default"
    );
    // Each node's monitor needs 3 successful nominal executions of it; at this
    // seed one of the first three one-object runs does not place its object.
    p.nominal_runs = 4;
    let text = report_bytes(&p);
    let v: serde_json::Value = serde_json::from_str(&text).expect("json");
    assert_eq!(v["parameters"]["primitives_from"], "segmentation");
    let task = &v["learned_task"];
    let nodes = task["nodes"].as_array().expect("nodes");
    // The robot closes the gripper at one node and opens it at a later one,
    // learned from the gripper signal of the demonstration.
    let event = |open: bool| {
        nodes
            .iter()
            .position(|n| n["gripper"]["open"].as_bool() == Some(open))
    };
    let (close, open) = (event(false), event(true));
    assert!(
        close.is_some() && open.is_some() && close < open,
        "{close:?} {open:?}"
    );
    // Every state of the segmentation is matched to a skill.
    let prims = task["primitives"].as_array().expect("primitives");
    assert!(prims.iter().all(|s| s["skill"].is_string()));
    // The monitor is keyed by the nodes of the learned task (`s<state>@n<node>`),
    // not by skill names.
    let skills = v["monitor"]["skills"].as_array().expect("monitor");
    let keys: Vec<&str> = skills.iter().filter_map(|s| s["skill"].as_str()).collect();
    assert_eq!(keys.len(), skills.len());
    assert!(
        keys.iter().all(|k| k.starts_with('s') && k.contains("@n")),
        "{keys:?}"
    );
}
