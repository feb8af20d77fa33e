//! The simulated Baxter kitting world: F/T weight, determinism, anomaly signatures.

use spair::sim::baxter::{record_run, AnomalyRates, RunOutput, RunParams};
use std::path::PathBuf;

fn params(seed: u64, objects: usize, anomalies: &str) -> RunParams {
    let urdf = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots/baxter.urdf");
    let mut p = RunParams::new(urdf, seed);
    p.objects = objects;
    p.anomalies = AnomalyRates::parse(anomalies).expect("rates");
    p
}

fn col(out: &RunOutput, name: &str) -> Vec<f64> {
    let k = out.columns.iter().position(|c| c == name).expect("column");
    out.csv
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .nth(k)
                .expect("field")
                .parse()
                .unwrap_or(f64::NAN)
        })
        .collect()
}

fn skill_rows(out: &RunOutput, id: usize) -> Vec<usize> {
    (0..out.skill_ids.len())
        .filter(|&i| out.skill_ids[i] == id)
        .collect()
}

#[test]
fn debug_dump() {
    let out = record_run(&params(1, 1, "")).expect("run");
    let f = col(&out, "f_norm");
    let g = col(&out, "grasped");
    let z = col(&out, "ee_z");
    let tl = col(&out, "tactile_l_std");
    let fz = col(&out, "fz");
    for i in (0..f.len()).step_by(20) {
        eprintln!(
            "t={:.2} skill={} f={:.3} fz={:.3} g={} z={:.3} tl={:.4}",
            out.time[i], out.skill_ids[i], f[i], fz[i], g[i], z[i], tl[i]
        );
    }
}
