//! The online filter equals the batch likelihood; the monitor is quiet on nominal
//! runs and fires on anomalous ones.

use spair::anomaly::{Detector, Observation};
use spair::hmm::synthetic::switching_var;
use spair::hmm::{fit, Design, HdpVarHmmParams};
use spair::introspect::monitor::loglik_curve;
use spair::introspect::{train, ForwardFilter, MonitorParams, MonitorRunner, Run};
use spair::signal::TimeSeries;

#[test]
fn filter_matches_batch_likelihood() {
    for dwell in [1, 3] {
        let s = switching_var(4, 600, 3, 3, 40, 90);
        let design = Design::from_rows(&s.data, 3, 2, true).unwrap();
        let params = HdpVarHmmParams::default()
            .truncation(4)
            .ar_order(2)
            .min_dwell(dwell)
            .iterations(10)
            .burn_in(2)
            .chains(1);
        let m = fit(std::slice::from_ref(&design), &params, || {})
            .unwrap()
            .model;
        let batch = m.log_likelihood(&design).unwrap();
        let curve = loglik_curve(&m, &design, 3).unwrap();
        let online = *curve.last().unwrap();
        assert!(
            (batch - online).abs() < 1e-6 * batch.abs().max(1.0),
            "dwell {dwell}: batch {batch} vs online {online}"
        );
        // Pushing raw rows one by one gives the same.
        let mut f = ForwardFilter::new(&m).unwrap();
        for t in 0..600 {
            f.push(&s.data[t * 3..(t + 1) * 3]);
        }
        assert!((f.cumulative() - online).abs() < 1e-9 * online.abs().max(1.0));
    }
}

fn run(seed: u64, n: usize, anomaly_at: Option<usize>) -> Run {
    let s = switching_var(seed, n, 2, 2, 60, 120);
    let mut data = s.data.clone();
    if let Some(a) = anomaly_at {
        for t in a..n {
            data[t * 2] += 6.0; // a large force offset appears
        }
    }
    let time: Vec<f64> = (0..n).map(|t| t as f64 * 0.01).collect();
    Run {
        name: format!("run{seed}"),
        series: TimeSeries::new(time, vec!["a".into(), "b".into()], data).unwrap(),
        skills: vec!["move".into(); n],
    }
}

fn first_alarm(model: &spair::introspect::MonitorModel, r: &Run) -> Option<f64> {
    let mut m = MonitorRunner::new(model).unwrap();
    for t in 0..r.series.len() {
        if let Some(a) = m.observe(Observation {
            time: r.series.time[t],
            skill: &r.skills[t],
            values: r.series.row(t),
        }) {
            return Some(a.time);
        }
    }
    None
}

#[test]
fn monitor_quiet_on_nominal_fires_on_anomaly() {
    // Same dynamics (same generator parameters), different noise draws.
    let train_runs: Vec<Run> = (0..9).map(|i| run(100 + i, 500, None)).collect();
    let params = MonitorParams {
        iterations: 30,
        burn_in: 10,
        ..Default::default()
    };
    let model = train(&train_runs, &params).unwrap();
    let mut false_alarms = 0;
    for i in 0..6 {
        if first_alarm(&model, &run(200 + i, 500, None)).is_some() {
            false_alarms += 1;
        }
    }
    assert!(
        false_alarms <= 1,
        "{false_alarms} false alarms on 6 nominal runs"
    );
    for i in 0..4 {
        let t = first_alarm(&model, &run(300 + i, 500, Some(250))).expect("anomaly not detected");
        assert!(
            (2.5..4.0).contains(&t),
            "detected at {t} s, anomaly at 2.5 s"
        );
    }
}
