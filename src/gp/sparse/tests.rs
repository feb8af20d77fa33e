use super::*;
use crate::gp::{GpRegressionParams, SquaredExponential};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// Smooth targets on `d`-D inputs in [0, 5]^d, two outputs with noise.
fn data(n: usize, d: usize, seed: u64) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let mut rng = StdRng::seed_from_u64(seed);
    let x: Vec<Vec<f64>> = (0..n)
        .map(|_| (0..d).map(|_| 5.0 * rng.random::<f64>()).collect())
        .collect();
    let y = x
        .iter()
        .map(|r| {
            let s: f64 = r.iter().sum::<f64>() / d as f64;
            vec![
                s.sin() + 0.05 * (rng.random::<f64>() - 0.5),
                (0.5 * r[0]).cos() * 2.0 + 1.0 + 0.05 * (rng.random::<f64>() - 0.5),
            ]
        })
        .collect();
    (x, y)
}

fn fixed(l: f64, sf: f64, noise: f64) -> SparseGpValidParams<SquaredExponential> {
    match SparseGpParams::new(SquaredExponential::new(l, sf))
        .noise_std(noise)
        .kmm_jitter(0.0)
        .optimize(false)
        .normalize_y(false)
        .check()
    {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    }
}

fn exact_lml(x: &[Vec<f64>], y: &[Vec<f64>], l: f64, sf: f64, noise: f64) -> f64 {
    GpRegressionParams::new(SquaredExponential::new(l, sf))
        .noise_std(noise)
        .optimize(false)
        .normalize_y(false)
        .fit(x, y)
        .map(|m| m.log_marginal_likelihood())
        .unwrap_or(f64::NAN)
}

#[test]
fn bound_equals_the_evidence_when_z_is_x() -> Result<(), GpError> {
    let (x, y) = data(25, 1, 1);
    let (l, sf, noise) = (0.4, 1.3, 0.2);
    let (f, _) = collapsed_bound(&fixed(l, sf, noise), &x, &y, &x)?;
    let exact = exact_lml(&x, &y, l, sf, noise);
    assert!(
        (f - exact).abs() < 1e-6 * exact.abs().max(1.0),
        "{f} vs {exact}"
    );
    Ok(())
}

#[test]
fn bound_is_below_the_evidence_and_rises_with_m() -> Result<(), GpError> {
    let (x, y) = data(60, 3, 2);
    let (l, sf, noise) = (1.5, 1.0, 0.1);
    let exact = exact_lml(&x, &y, l, sf, noise);
    let mut last = f64::NEG_INFINITY;
    for m in [3, 10, 30, 60] {
        let (f, _) = collapsed_bound(&fixed(l, sf, noise), &x, &y, &x[..m])?;
        assert!(f <= exact + 1e-8, "m = {m}: {f} > {exact}");
        assert!(f >= last - 1e-8, "m = {m}: {f} < {last}");
        last = f;
    }
    assert!((last - exact).abs() < 1e-6 * exact.abs());
    Ok(())
}

#[test]
fn gradient_matches_finite_differences() -> Result<(), GpError> {
    let (x, y) = data(50, 5, 3);
    let z = &x[..12];
    let (l, sf, noise) = (2.0, 0.8, 0.3);
    let p = fixed(l, sf, noise);
    let (_, g) = collapsed_bound(&p, &x, &y, z)?;
    let theta = [l.ln(), sf.ln(), noise.ln()];
    let h = 1e-5;
    for k in 0..3 {
        let at = |delta: f64| -> Result<f64, GpError> {
            let mut t = theta;
            t[k] += delta;
            let q = fixed(t[0].exp(), t[1].exp(), t[2].exp());
            Ok(collapsed_bound(&q, &x, &y, z)?.0)
        };
        let fd = (at(h)? - at(-h)?) / (2.0 * h);
        assert!(
            (fd - g[k]).abs() < 1e-5 * fd.abs().max(1.0),
            "θ_{k}: analytic {} vs fd {fd}",
            g[k]
        );
    }
    Ok(())
}

fn close_to_exact(n: usize, d: usize, m: usize) -> Result<(f64, f64), GpError> {
    let (x, y) = data(n, d, 4);
    let (xt, _) = data(100, d, 5);
    let exact = GpRegressionParams::squared_exponential().fit(&x, &y)?;
    let sparse = SparseGpParams::squared_exponential()
        .n_inducing(m)
        .fit(&x, &y)?;
    let (pe, ps) = (exact.predict(&xt)?, sparse.predict(&xt)?);
    let (mut se, mut dv) = (0.0, 0.0);
    for i in 0..xt.len() {
        se += (pe.mean[i][0] - ps.mean[i][0]).powi(2);
        dv += (pe.variance[i] - ps.variance[i]).abs();
    }
    Ok(((se / xt.len() as f64).sqrt(), dv / xt.len() as f64))
}

#[test]
fn predictions_match_the_exact_gp_in_1d() -> Result<(), GpError> {
    let (rmse, dvar) = close_to_exact(200, 1, 30)?;
    assert!(
        rmse < 0.01 && dvar < 0.01,
        "rmse {rmse}, mean |Δvar| {dvar}"
    );
    Ok(())
}

#[test]
fn predictions_match_the_exact_gp_in_5d() -> Result<(), GpError> {
    let (rmse, dvar) = close_to_exact(300, 5, 100)?;
    assert!(
        rmse < 0.05 && dvar < 0.05,
        "rmse {rmse}, mean |Δvar| {dvar}"
    );
    Ok(())
}

#[test]
fn model_round_trips_through_json() -> Result<(), Box<dyn std::error::Error>> {
    let (x, y) = data(80, 2, 6);
    let model = SparseGpParams::squared_exponential()
        .n_inducing(20)
        .fit(&x, &y)?;
    let text = serde_json::to_string(&model)?;
    let back: SparseGp<SquaredExponential> = serde_json::from_str(&text)?;
    let (a, b) = (model.predict(&x[..5])?, back.predict(&x[..5])?);
    for i in 0..5 {
        assert!((a.mean[i][1] - b.mean[i][1]).abs() < 1e-9);
        assert!((a.variance[i] - b.variance[i]).abs() < 1e-9);
    }
    assert_eq!(model.loo_variances(), back.loo_variances());
    let (mean, var) = model.predict_one(&x[3])?;
    assert!((mean[0] - a.mean[3][0]).abs() < 1e-9 && (var - a.variance[3]).abs() < 1e-9);
    assert!(model.predict_one(&[1.0]).is_err());
    let bad = text.replace("squared_exponential\"", "linear\"");
    assert!(serde_json::from_str::<SparseGp<SquaredExponential>>(&bad).is_err());
    Ok(())
}

#[test]
fn check_refuses_bad_values() {
    let p = SparseGpParams::squared_exponential;
    assert!(p().noise_std(0.0).check().is_err());
    assert!(p().n_inducing(0).check().is_err());
    assert!(p().length_scale(-1.0).check().is_err());
    assert!(p().kmm_jitter(f64::NAN).check().is_err());
    assert!(p().log_bounds(1.0, 0.0).check().is_err());
    assert!(p().check().is_ok());
}

#[test]
fn kmeans_pp_is_seeded_and_skips_duplicates() {
    let rows: Vec<Vec<f64>> = (0..40).map(|i| vec![(i % 10) as f64, 0.0]).collect();
    let x = Mat::from_fn(40, 2, |i, j| rows[i][j]);
    let a = kmeans_pp_indices(x.as_ref(), 15, 7);
    assert_eq!(a, kmeans_pp_indices(x.as_ref(), 15, 7));
    let mut vals: Vec<i64> = a.iter().map(|&i| rows[i][0] as i64).collect();
    vals.sort_unstable();
    vals.dedup();
    assert_eq!(vals.len(), 10, "{a:?}");
    assert_eq!(a.len(), 10);
}

#[test]
fn fit_reports_a_better_bound_than_the_start() -> Result<(), GpError> {
    let (x, y) = data(150, 5, 8);
    let model = SparseGpParams::squared_exponential()
        .n_inducing(40)
        .fit(&x, &y)?;
    let r = model
        .optimizer_report()
        .ok_or(GpError::Optimizer("no report".into()))?;
    assert!(r.final_lml > r.initial_lml, "{r:?}");
    assert_eq!(model.n_train(), 150);
    assert_eq!(model.loo_variances().len(), 150);
    Ok(())
}
