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

/// The first convolution's product `Y = W · cols` (4 × 50 by 50 × 256, the
/// largest of π_p) per sample: the axpy loops of `spair::ms2l::net` (copied
/// here, the layer is private) against faer's sequential matmul.
fn conv1_matmul(c: &mut Criterion) {
    let (co, k, pos) = (4, 50, 256);
    let mut rng = StdRng::seed_from_u64(3);
    let mut r = |n: usize| -> Vec<f32> { (0..n).map(|_| rng.random_range(-1.0..1.0)).collect() };
    let (w, cols) = (r(co * k), r(k * pos));
    let mut y = vec![0.0f32; co * pos];
    let mut group = c.benchmark_group("ms2l_conv1_matmul");
    group.bench_function("axpy_loops", |b| {
        b.iter(|| {
            for (yc, wr) in y.chunks_exact_mut(pos).zip(w.chunks_exact(k)) {
                yc.fill(0.0);
                for (&wk, col) in wr.iter().zip(cols.chunks_exact(pos)) {
                    for (y, &x) in yc.iter_mut().zip(col) {
                        *y += wk * x;
                    }
                }
            }
            y[0]
        })
    });
    let wm = faer::MatRef::from_row_major_slice(&w, co, k);
    let cm = faer::MatRef::from_row_major_slice(&cols, k, pos);
    let mut ym = faer::Mat::<f32>::zeros(co, pos);
    group.bench_function("faer_seq", |b| {
        b.iter(|| {
            faer::linalg::matmul::matmul(
                ym.as_mut(),
                faer::Accum::Replace,
                wm,
                cm,
                1.0,
                faer::Par::Seq,
            );
            ym[(0, 0)]
        })
    });
    group.finish();
}

criterion_group!(benches, nav_training, conv1_matmul);
criterion_main!(benches);
