//! GP regression and classification timings at the sizes of the navigation
//! recovery (Del Duchetto et al., RA-L 2018): n ∈ {500, 1000, 2000} training
//! samples of 600-D inputs (10 stacked scans × 30 rays, doubled as in a 60-ray
//! variant), two outputs (v, ω).
//!
//! Reference: scikit-learn's `GaussianProcessRegressor` with its L-BFGS-B optimiser
//! takes about 1.1–1.6 s, 4–5 s and 21–27 s for these fits.
//!
//! `gp_sparse`: the sparse GP (`spair::gp::sparse`, Titsias 2009, m = 100
//! inducing inputs by k-means++) at n = 1500 beside the exact GP on the same
//! data in the same run (the exact fit is timed once, not by criterion: it
//! takes seconds); accuracy against the exact GP (RMSE of the means, mean
//! |Δ variance| on the normalised scale) is printed. With
//! `SPAIR_GP_BENCH_DUMP=file.csv` the data are written for
//! `benches/gp_sklearn.py` (scikit-learn on the same data).
//!
//! On a shared machine run it with `RAYON_NUM_THREADS=1` as well (see the `gp`
//! module docs on threads).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use spair::gp::{GpClassifierParams, GpRegressionParams, SparseGpParams};
use std::hint::black_box;
use std::time::{Duration, Instant};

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

/// Median pairwise distance of the first 200 rows (the starting length-scale,
/// as the navigation recovery uses).
fn median_distance(x: &[Vec<f64>]) -> f64 {
    let rows = &x[..x.len().min(200)];
    let mut d = Vec::new();
    for i in 0..rows.len() {
        for j in i + 1..rows.len() {
            let s: f64 = rows[i]
                .iter()
                .zip(&rows[j])
                .map(|(a, b)| (a - b).powi(2))
                .sum();
            d.push(s.sqrt());
        }
    }
    d.sort_by(f64::total_cmp);
    d.get(d.len() / 2).copied().unwrap_or(1.0)
}

fn dump_csv(x: &[Vec<f64>], y: &[Vec<f64>]) {
    let Ok(path) = std::env::var("SPAIR_GP_BENCH_DUMP") else {
        return;
    };
    let text: String = x
        .iter()
        .zip(y)
        .map(|(a, b)| {
            let v: Vec<String> = b.iter().chain(a).map(|v| format!("{v:.17e}")).collect();
            v.join(",") + "\n"
        })
        .collect();
    if let Err(e) = std::fs::write(&path, text) {
        eprintln!("cannot write {path}: {e}");
    }
}

fn bench_sparse(c: &mut Criterion) {
    const N: usize = 1500;
    let (x, y) = data(N, 1);
    dump_csv(&x, &y);
    let (xt, _) = data(200, 2);
    let l0 = median_distance(&x);
    let sparse = SparseGpParams::squared_exponential()
        .length_scale(l0)
        .noise_std(0.1);
    let mut g = c.benchmark_group("gp_sparse");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(20));
    g.bench_function(BenchmarkId::new("fit_optimised", N), |b| {
        b.iter(|| black_box(sparse.fit(&x, &y).map(|m| m.kernel().length_scale)))
    });
    let t0 = Instant::now();
    let sm = match sparse.fit(&x, &y) {
        Ok(m) => m,
        Err(e) => panic!("sparse fit failed: {e}"),
    };
    let t_sparse = t0.elapsed().as_secs_f64();
    let t0 = Instant::now();
    let exact = GpRegressionParams::squared_exponential()
        .length_scale(l0)
        .noise_std(0.1)
        .fit(&x, &y);
    let t_exact = t0.elapsed().as_secs_f64();
    let exact = match exact {
        Ok(m) => m,
        Err(e) => panic!("exact fit failed: {e}"),
    };
    let (pe, ps) = match (exact.predict(&xt), sm.predict(&xt)) {
        (Ok(a), Ok(b)) => (a, b),
        _ => panic!("prediction failed"),
    };
    let k = xt.len() as f64;
    let rmse = |c: usize| {
        (pe.mean
            .iter()
            .zip(&ps.mean)
            .map(|(a, b)| (a[c] - b[c]).powi(2))
            .sum::<f64>()
            / k)
            .sqrt()
    };
    let dvar = pe
        .variance
        .iter()
        .zip(&ps.variance)
        .map(|(a, b)| (a - b).abs())
        .sum::<f64>()
        / k;
    let mvar = pe.variance.iter().sum::<f64>() / k;
    eprintln!(
        "n = {N}, m = {}: one fit sparse {t_sparse:.3} s, exact {t_exact:.3} s (ratio {:.1}); \
         sparse ℓ {:.3} σ_n {:.4} bound {:.2}; exact ℓ {:.3} σ_n {:.4} LML {:.2}; \
         RMSE v {:.2e}, ω {:.2e}; mean |Δvar| {dvar:.2e} (exact mean var {mvar:.2e})",
        sm.n_inducing(),
        t_exact / t_sparse,
        sm.kernel().length_scale,
        sm.noise_std(),
        sm.bound(),
        exact.kernel().length_scale,
        exact.noise_std(),
        exact.log_marginal_likelihood(),
        rmse(0),
        rmse(1),
    );
    // The approximation alone: the sparse posterior at the exact GP's
    // hyper-parameters.
    let at_exact = SparseGpParams::new(*exact.kernel())
        .noise_std(exact.noise_std())
        .optimize(false)
        .fit(&x, &y);
    if let (Ok(m), Ok(pe)) = (at_exact, exact.predict(&xt)) {
        if let Ok(pa) = m.predict(&xt) {
            let r = (pe
                .mean
                .iter()
                .zip(&pa.mean)
                .map(|(a, b)| (a[0] - b[0]).powi(2))
                .sum::<f64>()
                / k)
                .sqrt();
            let dv = pe
                .variance
                .iter()
                .zip(&pa.variance)
                .map(|(a, b)| (a - b).abs())
                .sum::<f64>()
                / k;
            eprintln!("sparse at the exact hyper-parameters: RMSE v {r:.2e}, mean |Δvar| {dv:.2e}");
        }
    }
    g.measurement_time(Duration::from_secs(5));
    g.bench_function(BenchmarkId::new("predict_one", N), |b| {
        b.iter(|| black_box(sm.predict_one(&xt[0]).map(|p| p.1)))
    });
    g.bench_function(BenchmarkId::new("exact_predict_one", N), |b| {
        b.iter(|| black_box(exact.predict_one(&xt[0]).map(|p| p.1)))
    });
    g.finish();
}

criterion_group!(
    benches,
    bench_regression,
    bench_classification,
    bench_sparse
);
criterion_main!(benches);
