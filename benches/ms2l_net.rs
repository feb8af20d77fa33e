//! MS2L's π_p training cost (issue 19 item 6): one Adam step on a batch of 64
//! (`NavPolicy::train` on 64 samples for one epoch: initialisation, one step,
//! the final full-data loss) and one epoch on 2 500 random samples (40 steps of
//! 64 and the full-data loss). A full DAgger iteration trains 60 such epochs
//! (π_r's epochs on 32 features are negligible beside them); the example
//! `ms2l_train_time` times one such training with `Instant`.

use criterion::{criterion_group, criterion_main, Criterion};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use spair::ms2l::net::{NavPolicy, NetParams};
use std::time::Duration;

/// `n` random inputs of π_p's length (uniform in [−0.5, 0.5]) and labels.
fn data(p: &NetParams, n: usize, seed: u64) -> (Vec<Vec<f32>>, Vec<[f32; 2]>) {
    let mut rng = StdRng::seed_from_u64(seed);
    let dim = p.input_len();
    let xs = (0..n)
        .map(|_| (0..dim).map(|_| rng.random_range(-0.5..0.5)).collect())
        .collect();
    let ys = (0..n)
        .map(|_| [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)])
        .collect();
    (xs, ys)
}

fn nav_training(c: &mut Criterion) {
    let p = NetParams {
        epochs: 1,
        ..NetParams::default()
    };
    let mut group = c.benchmark_group("ms2l_pi_p");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(5));
    let (xs, ys) = data(&p, p.batch, 1);
    group.bench_function("adam_step_batch64", |b| {
        b.iter(|| {
            let mut rng = StdRng::seed_from_u64(0);
            NavPolicy::train(&p, (&xs, &ys), None, &mut rng).map(|r| r.1)
        })
    });
    let (xs, ys) = data(&p, 2500, 2);
    group.measurement_time(Duration::from_secs(20));
    group.bench_function("epoch_2500", |b| {
        b.iter(|| {
            let mut rng = StdRng::seed_from_u64(0);
            NavPolicy::train(&p, (&xs, &ys), None, &mut rng).map(|r| r.1)
        })
    });
    group.finish();
}

criterion_group!(benches, nav_training);
criterion_main!(benches);
