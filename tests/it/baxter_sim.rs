//! The simulated Baxter kitting world: F/T weight, determinism, anomaly signatures.
//! Each test simulates one object (about 9 s of simulated time).

use spair::sim::baxter::{record_run, AnomalyKind, AnomalyRates, RunOutput, RunParams};
use std::path::PathBuf;

fn params(seed: u64, anomalies: &str) -> RunParams {
    let urdf = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots/baxter.urdf");
    let mut p = RunParams::new(urdf, seed);
    p.objects = 1;
    p.anomalies = AnomalyRates::parse(anomalies).expect("rates");
    p
}

fn run(seed: u64, anomalies: &str) -> RunOutput {
    record_run(&params(seed, anomalies)).expect("run")
}

fn col(out: &RunOutput, name: &str) -> Vec<f64> {
    let k = out.columns.iter().position(|c| c == name).expect("column");
    out.csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(k).expect("field").parse().expect("number"))
        .collect()
}

fn rows_of(out: &RunOutput, skill: usize) -> Vec<usize> {
    (0..out.skill_ids.len())
        .filter(|&i| out.skill_ids[i] == skill)
        .collect()
}

fn rows_between(out: &RunOutput, t0: f64, t1: f64) -> Vec<usize> {
    (0..out.time.len())
        .filter(|&i| out.time[i] >= t0 && out.time[i] < t1)
        .collect()
}

fn max_at(v: &[f64], rows: &[usize]) -> f64 {
    rows.iter().map(|&i| v[i]).fold(f64::NEG_INFINITY, f64::max)
}

fn mean_at(v: &[f64], rows: &[usize]) -> f64 {
    rows.iter().map(|&i| v[i]).sum::<f64>() / rows.len() as f64
}

#[test]
fn held_object_weight_on_ft_sensor() {
    let out = run(1, "");
    let (fx, fy, fz) = (col(&out, "fx"), col(&out, "fy"), col(&out, "fz"));
    // Tare: the gripper empty at home; held: the hold at the end of pre-place.
    let home = rows_of(&out, 0);
    let pre_place = rows_of(&out, 4);
    let held = &pre_place[pre_place.len() - 15..];
    let d = [
        mean_at(&fx, held) - mean_at(&fx, &home),
        mean_at(&fy, held) - mean_at(&fy, &home),
        mean_at(&fz, held) - mean_at(&fz, &home),
    ];
    let measured = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let expected = 0.25 * 9.81; // tea_box
    eprintln!("weight measured {measured:.4} N, expected {expected:.4} N");
    assert!(
        (measured - expected).abs() < 0.05 * expected,
        "measured {measured} N vs m g = {expected} N"
    );
}

#[test]
fn same_seed_same_bytes() {
    let a = run(7, "human_collision:0.5");
    let b = run(7, "human_collision:0.5");
    assert_eq!(a.csv.as_bytes(), b.csv.as_bytes());
    assert_ne!(a.csv, run(8, "human_collision:0.5").csv);
}

#[test]
fn nominal_run_has_no_anomaly_signature() {
    let out = run(2, "");
    assert!(out.anomalies.is_empty());
    assert!(col(&out, "anomaly").iter().all(|&a| a == 0.0));
    let f = col(&out, "f_norm");
    let all: Vec<usize> = (0..f.len()).collect();
    assert!(
        max_at(&f, &all) < 6.0,
        "nominal max |f| {}",
        max_at(&f, &all)
    );
    let tl = col(&out, "tactile_l_std");
    let tr = col(&out, "tactile_r_std");
    let lift = rows_of(&out, 3);
    assert!(mean_at(&tl, &lift) > 0.2 && mean_at(&tr, &lift) > 0.2);
    let g = col(&out, "grasped");
    assert!(
        rows_of(&out, 4).iter().all(|&i| g[i] == 1.0),
        "object held during transport"
    );
}

fn event(out: &RunOutput, kind: AnomalyKind) -> f64 {
    let e = out
        .anomalies
        .iter()
        .find(|e| e.kind == kind)
        .expect("injected");
    e.start_time
}

#[test]
fn collisions_show_in_ft() {
    for kind in ["human_collision", "tool_collision", "wall_collision"] {
        let out = run(3, &format!("{kind}:1"));
        let k = AnomalyKind::parse(kind).expect("kind");
        let t0 = event(&out, k);
        let f = col(&out, "f_norm");
        let peak = max_at(&f, &rows_between(&out, t0, t0 + 1.6));
        let before = max_at(&f, &rows_between(&out, 0.0, t0));
        eprintln!("{kind}: peak |f| {peak:.2} N after, {before:.2} N before");
        assert!(
            peak > before + 4.0,
            "{kind}: peak {peak} vs before {before}"
        );
    }
}

#[test]
fn slip_shows_in_tactile_and_ft() {
    let out = run(4, "slip:1");
    let t0 = event(&out, AnomalyKind::Slip);
    let (f, tl, tr) = (
        col(&out, "f_norm"),
        col(&out, "tactile_l_std"),
        col(&out, "tactile_r_std"),
    );
    let before = rows_between(&out, t0 - 0.5, t0);
    let after = rows_between(&out, t0 + 0.5, t0 + 0.9);
    eprintln!(
        "slip: |f| {:.2} -> {:.2}, tactile l {:.3} -> {:.3}",
        mean_at(&f, &before),
        mean_at(&f, &after),
        mean_at(&tl, &before),
        mean_at(&tl, &after)
    );
    assert!(mean_at(&f, &after) < mean_at(&f, &before) - 1.0);
    assert!(mean_at(&tl, &after) < 0.3 * mean_at(&tl, &before));
    assert!(mean_at(&tr, &after) < 0.3 * mean_at(&tr, &before));
}

#[test]
fn missed_grasp_shows_in_tactile() {
    let out = run(5, "missed_grasp:1");
    assert_eq!(out.anomalies.len(), 1);
    let (tl, tr) = (col(&out, "tactile_l_std"), col(&out, "tactile_r_std"));
    let lift = rows_of(&out, 3);
    eprintln!(
        "missed grasp: lift tactile {:.4} {:.4}",
        mean_at(&tl, &lift),
        mean_at(&tr, &lift)
    );
    assert!(max_at(&tl, &lift) < 0.05 && max_at(&tr, &lift) < 0.05);
    assert!(col(&out, "grasped").iter().all(|&g| g == 0.0));
}

#[test]
fn bad_anomaly_spec_is_rejected() {
    assert!(AnomalyRates::parse("earthquake:0.1").is_err());
    assert!(AnomalyRates::parse("slip:2").is_err());
    assert!(AnomalyRates::parse("slip").is_err());
    assert!(AnomalyRates::parse("").expect("empty").0.is_empty());
}

#[test]
fn objects_queue_beside_the_pick_region_without_touching_the_robot() {
    let mut queued = 0;
    for seed in 0..3 {
        let mut p = params(seed, "");
        (p.objects, p.rate, p.substeps) = (3, 25.0, 8);
        let out = record_run(&p).expect("run");
        assert_eq!(out.arrivals.len(), 3, "seed {seed}: {:?}", out.arrivals);
        let mut last = -1.0;
        for (k, a) in out.arrivals.iter().enumerate() {
            assert_eq!(a.object, k, "objects arrive in task order");
            let handed = a.handed_over.expect("every object handed over");
            assert!(handed >= a.arrived && handed >= last, "{a:?}");
            last = handed;
            assert!(
                a.drift_while_waiting < 1e-3,
                "seed {seed}: object {k} moved {} m while waiting",
                a.drift_while_waiting
            );
            queued += a.spot.is_some() as usize;
        }
        // Every object was picked and carried: none failed on its own.
        assert!(out.anomalies.is_empty(), "seed {seed}: {:?}", out.anomalies);
    }
    assert!(queued > 0, "no object ever waited in line");
}

#[test]
fn a_grasp_nobody_spoiled_that_fails_is_logged_as_natural() {
    // At seed 11 the scripted fingers strike the second object on the descent
    // and knock it over: nobody injected anything, the grasp fails.
    let mut p = params(11, "");
    p.objects = 2;
    let out = record_run(&p).expect("run");
    let natural: Vec<_> = out
        .anomalies
        .iter()
        .filter(|e| e.nature == "natural")
        .collect();
    assert_eq!(natural.len(), 1, "{:?}", out.anomalies);
    assert_eq!(
        (natural[0].kind, natural[0].object),
        (AnomalyKind::MissedGrasp, 1)
    );
    let g = col(&out, "grasped");
    let obj = col(&out, "object");
    assert!((0..g.len()).all(|i| obj[i] != 1.0 || g[i] == 0.0));
}
