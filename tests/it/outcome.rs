//! The skill-outcome check (`introspect::outcome`): nominal end states pass, an
//! absent grasp is flagged, in linear and in log magnitudes.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use spair::anomaly::{Detector, Observation};
use spair::introspect::{train_outcome, OutcomeChecker, OutcomeModel, OutcomeParams, Run};
use spair::signal::TimeSeries;

const COLUMNS: [&str; 2] = ["f_norm", "tactile"];

/// Four objects a grasp ends on: (wrist force N, tactile spread), from a light
/// thin one to a heavy one.
const HELD: [(f64, f64); 4] = [(1.0, 0.36), (2.5, 1.0), (6.0, 1.5), (10.0, 2.4)];

/// What the sensors read with the fingers closed on air.
const EMPTY: (f64, f64) = (0.04, 0.001);

/// One execution of `pick` (20 samples ending on `end`, 5 % noise) and of
/// `lift` (5 samples at the same values), as (skill, values) rows.
fn execution(end: (f64, f64), rng: &mut StdRng) -> Vec<(&'static str, [f64; 2])> {
    let noisy = |v: f64, rng: &mut StdRng| v * (1.0 + 0.05 * (2.0 * rng.random::<f64>() - 1.0));
    let mut rows = Vec::new();
    for k in 0..20 {
        let on = if k < 10 { EMPTY } else { end };
        rows.push(("pick", [noisy(on.0, rng), noisy(on.1, rng)]));
    }
    for _ in 0..5 {
        rows.push(("lift", [noisy(end.0, rng), noisy(end.1, rng)]));
    }
    rows
}

fn run(name: &str, rows: &[(&str, [f64; 2])]) -> Run {
    let time = (0..rows.len()).map(|k| k as f64 * 0.04).collect();
    let data = rows.iter().flat_map(|(_, v)| *v).collect();
    let columns = COLUMNS.iter().map(|c| c.to_string()).collect();
    Run {
        name: name.into(),
        series: TimeSeries::new(time, columns, data).expect("series"),
        skills: rows.iter().map(|(s, _)| s.to_string()).collect(),
    }
}

/// 12 nominal runs, each grasping the four objects once.
fn model(log: bool) -> OutcomeModel {
    let mut rng = StdRng::seed_from_u64(3);
    let runs: Vec<Run> = (0..12)
        .map(|i| {
            let rows: Vec<_> = HELD.iter().flat_map(|&e| execution(e, &mut rng)).collect();
            run(&format!("nominal_{i}"), &rows)
        })
        .collect();
    let params = OutcomeParams::default()
        .log_magnitudes(log)
        .check()
        .expect("params");
    train_outcome(&runs, &params).expect("outcome model")
}

/// Whether the check flags the `pick` of one execution ending on `end`.
fn flags(model: &OutcomeModel, end: (f64, f64), seed: u64) -> bool {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut check = OutcomeChecker::new(model);
    let rows = execution(end, &mut rng);
    rows.iter().enumerate().any(|(k, (skill, v))| {
        let obs = Observation {
            time: k as f64 * 0.04,
            skill,
            values: v,
        };
        check.observe(obs).is_some_and(|a| a.skill == "pick")
    })
}

#[test]
fn nominal_grasps_pass_in_both_spaces() {
    for log in [false, true] {
        let m = model(log);
        for (i, &end) in HELD.iter().enumerate() {
            assert!(
                !flags(&m, end, 100 + i as u64),
                "log {log}: object {i} flagged"
            );
        }
    }
}

#[test]
fn a_grasp_on_air_is_flagged_in_log_magnitudes() {
    // Next to the light object's end state the empty one is a small step in
    // newtons and tactile units but a factor of 25 to 360 in each magnitude.
    let m = model(true);
    for seed in 0..5 {
        assert!(flags(&m, EMPTY, seed), "seed {seed}: empty grasp passed");
    }
}
