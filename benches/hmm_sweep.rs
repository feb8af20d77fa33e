//! One Gibbs sweep of the sticky HDP-VAR-HMM for T ∈ {1e3, 1e4, 1e5},
//! L ∈ {10, 20, 40}, d = 6, r = 1 (cost O(T·L² + T·L·d²r)).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use spair::hmm::sampler::{data_prior, Chain};
use spair::hmm::synthetic::switching_var;
use spair::hmm::{Design, HdpVarHmmParams};
use std::time::Duration;

fn sweep(c: &mut Criterion) {
    let mut group = c.benchmark_group("gibbs_sweep_d6_r1");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_secs(1));
    for &t in &[1_000usize, 10_000, 100_000] {
        let seq = switching_var(1, t + 1, 6, 5, 50, 400);
        let designs = vec![Design::from_rows(&seq.data, 6, 1, true).expect("design")];
        for &l in &[10usize, 20, 40] {
            let params = HdpVarHmmParams::default()
                .truncation(l)
                .seed(3)
                .check()
                .expect("params");
            let prior = data_prior(&designs, &params).expect("prior");
            let mut chain = Chain::new(&designs, &params, &prior, 0).expect("chain");
            group.bench_with_input(BenchmarkId::new(format!("L{l}"), t), &t, |b, _| {
                b.iter(|| chain.sweep().expect("sweep"))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, sweep);
criterion_main!(benches);
