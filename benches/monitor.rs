//! Per-sample monitor update (forward filter + threshold) for L ∈ {5, 10, 20}, d = 6.
//! The published Python monitor took 0.5–1.9 ms per log-likelihood point.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use spair::anomaly::{Detector, Observation};
use spair::hmm::synthetic::switching_var;
use spair::introspect::{train, MonitorParams, MonitorRunner, Run};
use spair::signal::TimeSeries;
use std::time::Duration;

fn per_sample(c: &mut Criterion) {
    let mut group = c.benchmark_group("monitor_update_d6_r1");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    let runs: Vec<Run> = (0..4)
        .map(|i| {
            let s = switching_var(10 + i, 400, 6, 3, 40, 120);
            let time = (0..400).map(|t| t as f64 * 0.01).collect();
            let cols = (0..6).map(|k| format!("y{k}")).collect();
            Run {
                name: format!("r{i}"),
                series: TimeSeries::new(time, cols, s.data).expect("series"),
                skills: vec!["s".into(); 400],
            }
        })
        .collect();
    let stream = switching_var(99, 10_000, 6, 3, 40, 120);
    for &l in &[5usize, 10, 20] {
        let params = MonitorParams::default().hmm(
            spair::hmm::HdpVarHmmParams::monitoring()
                .truncation(l)
                .iterations(10)
                .burn_in(2)
                .check()
                .expect("valid parameters"),
        );
        let model = train(&runs, &params).expect("train");
        let mut runner = MonitorRunner::new(&model).expect("runner");
        let mut t = 0usize;
        group.bench_with_input(BenchmarkId::new("L", l), &l, |b, _| {
            b.iter(|| {
                let i = t % 10_000;
                t += 1;
                runner.observe(Observation {
                    time: t as f64 * 0.01,
                    skill: "s",
                    values: &stream.data[i * 6..(i + 1) * 6],
                })
            })
        });
    }
    group.finish();
}

criterion_group!(benches, per_sample);
criterion_main!(benches);
