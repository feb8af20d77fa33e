//! GP regression and classification timings at the sizes of the navigation
//! recovery (Del Duchetto et al., RA-L 2018): n ∈ {500, 1000, 2000} training
//! samples of 600-D inputs (10 stacked scans × 30 rays, doubled as in a 60-ray
//! variant), two outputs (v, ω).
//!
//! Reference: scikit-learn's `GaussianProcessRegressor` with its L-BFGS-B optimiser
//! takes about 1.1–1.6 s, 4–5 s and 21–27 s for these fits.
//!
//! On a shared machine run it with `RAYON_NUM_THREADS=1` as well (see the `gp`
//! module docs on threads).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use spair::gp::{GpClassifierParams, GpRegressionParams};
use std::hint::black_box;
use std::time::Duration;

const DIM: usize = 600;
const SIZES: [usize; 3] = [500, 1000, 2000];

/// Laser-like inputs (distances in [0, 2] m) and a smooth two-output target.
fn data(n: usize, seed: u64) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let mut rng = StdRng::seed_from_u64(seed);
    let x: Vec<Vec<f64>> = (0..n)
        .map(|_| {
            let base: f64 = rng.random_range(0.3..2.0);
            (0..DIM)
                .map(|_| (base + 0.2 * rng.random::<f64>()).min(2.0))
                .collect()
        })
        .collect();
    let y = x
        .iter()
        .map(|r| {
            let m = r.iter().sum::<f64>() / DIM as f64;
            let front = r[..30].iter().sum::<f64>() / 30.0;
            vec![
                0.5 * m + 0.05 * rng.random::<f64>(),
                (front - m).sin() + 0.05 * rng.random::<f64>(),
            ]
        })
        .collect();
    (x, y)
}

fn bench_regression(c: &mut Criterion) {
    let mut g = c.benchmark_group("gp_regression");
    g.sample_size(10);
    for n in SIZES {
        let (x, y) = data(n, 1);
        let params = GpRegressionParams::squared_exponential()
            .length_scale(1.0)
            .noise_std(0.1);
        g.bench_with_input(BenchmarkId::new("fit_fixed", n), &n, |b, _| {
            b.iter(|| {
                black_box(
                    params
                        .clone()
                        .optimize(false)
                        .fit(&x, &y)
                        .map(|m| m.n_train()),
                )
            })
        });
        g.measurement_time(Duration::from_secs(if n >= 2000 { 60 } else { 20 }));
        g.bench_with_input(BenchmarkId::new("fit_optimised", n), &n, |b, _| {
            b.iter(|| black_box(params.fit(&x, &y).map(|m| m.kernel().length_scale)))
        });
        // Back to the default for the cheap benchmarks below.
        g.measurement_time(Duration::from_secs(5));
        let model = match params.fit(&x, &y) {
            Ok(m) => m,
            Err(e) => panic!("fit failed at n = {n}: {e}"),
        };
        if let Some(r) = model.optimizer_report() {
            eprintln!(
                "n = {n}: {} iterations, {} evaluations, LML {:.2} -> {:.2}, length-scale {:.3}, noise {:.4}, {}",
                r.iterations,
                r.evaluations,
                r.initial_lml,
                r.final_lml,
                model.kernel().length_scale,
                model.noise_std(),
                r.termination
            );
        }
        let (xt, _) = data(100, 2);
        g.bench_with_input(BenchmarkId::new("predict_one", n), &n, |b, _| {
            b.iter(|| black_box(model.predict_one(&xt[0]).map(|p| p.1)))
        });
        g.bench_with_input(BenchmarkId::new("predict_100", n), &n, |b, _| {
            b.iter(|| black_box(model.predict(&xt).map(|p| p.variance.len())))
        });
    }
    g.finish();
}

fn bench_classification(c: &mut Criterion) {
    let mut g = c.benchmark_group("gp_classification");
    g.sample_size(10);
    for n in SIZES {
        let (x, y) = data(n, 3);
        let labels: Vec<bool> = y.iter().map(|r| r[1] > 0.0).collect();
        let params = GpClassifierParams::default();
        g.bench_with_input(BenchmarkId::new("fit", n), &n, |b, _| {
            b.iter(|| black_box(params.fit(&x, &labels).map(|m| m.newton().0)))
        });
        let model = match params.fit(&x, &labels) {
            Ok(m) => m,
            Err(e) => panic!("classifier fit failed at n = {n}: {e}"),
        };
        let (xt, _) = data(100, 4);
        g.bench_with_input(BenchmarkId::new("predict_100", n), &n, |b, _| {
            b.iter(|| black_box(model.predict_proba(&xt).map(|p| p.len())))
        });
    }
    g.finish();
}

criterion_group!(benches, bench_regression, bench_classification);
criterion_main!(benches);
