//! Gaussian processes: closed-form posteriors, evidence gradients, optimisation,
//! Laplace classification, jitter, model files.

use approx::assert_relative_eq;
use faer::Mat;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use spair::gp::{
    Cholesky, CholeskyError, GpClassifier, GpClassifierParams, GpClassifierValidParams, GpError,
    GpRegression, GpRegressionParams, GpRegressionValidParams, JitterPolicy, Kernel, Linear,
    SquaredExponential,
};
use spair::model_file::{self, ModelFileError};

/// 2×2 inverse by hand.
fn inv2(a: [[f64; 2]; 2]) -> ([[f64; 2]; 2], f64) {
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    (
        [
            [a[1][1] / det, -a[0][1] / det],
            [-a[1][0] / det, a[0][0] / det],
        ],
        det,
    )
}

#[test]
fn regression_matches_hand_computed_two_point_posterior() {
    // x = 0, 1; y = 1, −1; SE(ℓ = 1, σ_f = 1), σ_n = 0.1, no normalisation.
    let x = [[0.0], [1.0]];
    let y = [[1.0], [-1.0]];
    let model = GpRegressionParams::squared_exponential()
        .noise_std(0.1)
        .optimize(false)
        .normalize_y(false)
        .fit(&x, &y)
        .unwrap();
    let k01 = (-0.5f64).exp();
    let kmat = [[1.01, k01], [k01, 1.01]];
    let (ki, det) = inv2(kmat);
    let alpha = [ki[0][0] - ki[0][1], ki[1][0] - ki[1][1]];
    // Test at x* = 0.5: k* = (e^{−1/8}, e^{−1/8}).
    let ks = (-0.125f64).exp();
    let mean = ks * alpha[0] + ks * alpha[1];
    let kik = [ki[0][0] * ks + ki[0][1] * ks, ki[1][0] * ks + ki[1][1] * ks];
    let var = 1.0 - (ks * kik[0] + ks * kik[1]);
    let p = model.predict(&[[0.5]]).unwrap();
    assert_relative_eq!(p.mean[0][0], mean, epsilon = 1e-12);
    assert_relative_eq!(p.variance[0], var, epsilon = 1e-12);
    assert_relative_eq!(p.noise_variance, 0.01, epsilon = 1e-15);
    // Symmetric data: the mean at the midpoint is 0.
    assert!(mean.abs() < 1e-12);
    // Test at a training input x* = 0.
    let ks0 = [1.0, k01];
    let mean0 = ks0[0] * alpha[0] + ks0[1] * alpha[1];
    let p0 = model.predict_one(&[0.0]).unwrap();
    assert_relative_eq!(p0.0[0], mean0, epsilon = 1e-12);
    // Log marginal likelihood, GPML Eq. 2.30.
    let yky = 1.0 * alpha[0] - 1.0 * alpha[1];
    let lml = -0.5 * yky - 0.5 * det.ln() - (2.0 * std::f64::consts::PI).ln();
    assert_relative_eq!(model.log_marginal_likelihood(), lml, epsilon = 1e-12);
}

#[test]
fn regression_three_points_linear_kernel_and_two_outputs() {
    // Linear kernel k = 1 + 2² x x' on three points; two outputs share the kernel.
    let x = [[-1.0], [0.0], [2.0]];
    let y = [[0.5, 3.0], [1.0, -1.0], [2.0, 0.0]];
    let kern = Linear::new(1.0, 2.0);
    let model = GpRegressionParams::new(kern)
        .noise_std(0.5)
        .optimize(false)
        .normalize_y(false)
        .fit(&x, &y)
        .unwrap();
    // Closed form with faer's dense solve for a 3×3 system as the reference.
    let k = Mat::from_fn(3, 3, |i, j| {
        kern.value(&x[i], &x[j]) + if i == j { 0.25 } else { 0.0 }
    });
    let ks = [1.0 - 4.0 * 1.5, 1.0, 1.0 + 4.0 * 1.5 * 2.0];
    // Solve K a = k* by Cramer's rule.
    let det3 = |m: &Mat<f64>| {
        m[(0, 0)] * (m[(1, 1)] * m[(2, 2)] - m[(1, 2)] * m[(2, 1)])
            - m[(0, 1)] * (m[(1, 0)] * m[(2, 2)] - m[(1, 2)] * m[(2, 0)])
            + m[(0, 2)] * (m[(1, 0)] * m[(2, 1)] - m[(1, 1)] * m[(2, 0)])
    };
    let d = det3(&k);
    let a: Vec<f64> = (0..3)
        .map(|c| {
            let mut m = k.clone();
            for r in 0..3 {
                m[(r, c)] = ks[r];
            }
            det3(&m) / d
        })
        .collect();
    let p = model.predict(&[[1.5]]).unwrap();
    for (out, got) in p.mean[0].iter().enumerate() {
        let mean: f64 = (0..3).map(|i| a[i] * y[i][out]).sum();
        assert_relative_eq!(*got, mean, epsilon = 1e-10);
    }
    let kss = 1.0 + 4.0 * 1.5 * 1.5;
    let var = kss - (0..3).map(|i| a[i] * ks[i]).sum::<f64>();
    assert_relative_eq!(p.variance[0], var, epsilon = 1e-10);
}

fn random_data(n: usize, d: usize, p: usize, seed: u64) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let mut rng = StdRng::seed_from_u64(seed);
    let x: Vec<Vec<f64>> = (0..n)
        .map(|_| (0..d).map(|_| rng.random_range(-2.0..2.0)).collect())
        .collect();
    let y = x
        .iter()
        .map(|r| {
            (0..p)
                .map(|k| {
                    (r[0] * (k as f64 + 1.0)).sin() + 0.3 * r[d - 1] + 0.1 * rng.random::<f64>()
                })
                .collect()
        })
        .collect();
    (x, y)
}

fn check_gradient<K: Kernel>(kernel: K, noise: f64) {
    let (x, y) = random_data(12, 3, 2, 7);
    let model = GpRegressionParams::new(kernel.clone())
        .noise_std(noise)
        .optimize(false)
        .fit(&x, &y)
        .unwrap();
    let (lml, grad) = model.log_marginal_likelihood_at(&kernel, noise).unwrap();
    assert_relative_eq!(lml, model.log_marginal_likelihood(), epsilon = 1e-10);
    let mut theta = kernel.log_params();
    theta.push(noise.ln());
    assert_eq!(grad.len(), theta.len());
    let h = 1e-5;
    for j in 0..theta.len() {
        let at = |t: &[f64]| {
            let mut k = kernel.clone();
            k.set_log_params(&t[..t.len() - 1]).unwrap();
            model
                .log_marginal_likelihood_at(&k, t[t.len() - 1].exp())
                .unwrap()
                .0
        };
        let mut tp = theta.clone();
        tp[j] += h;
        let mut tm = theta.clone();
        tm[j] -= h;
        let fd = (at(&tp) - at(&tm)) / (2.0 * h);
        assert_relative_eq!(grad[j], fd, epsilon = 1e-5, max_relative = 1e-5);
    }
}

#[test]
fn lml_gradient_matches_finite_differences() {
    check_gradient(SquaredExponential::new(0.8, 1.3), 0.2);
    check_gradient(Linear::new(0.7, 0.4), 0.3);
}

#[test]
fn kernel_gradient_matrices_match_finite_differences() {
    let x = Mat::from_fn(4, 2, |i, j| (i as f64) * 0.3 - (j as f64) * 0.7);
    let k = SquaredExponential::new(0.9, 1.1);
    let g = k.gram_gradient(x.as_ref());
    let h = 1e-6;
    for p in 0..2 {
        let mut kp = k;
        let mut t = k.log_params();
        t[p] += h;
        kp.set_log_params(&t).unwrap();
        let mut km = k;
        let mut t = k.log_params();
        t[p] -= h;
        km.set_log_params(&t).unwrap();
        let (a, b) = (kp.gram(x.as_ref()), km.gram(x.as_ref()));
        for i in 0..4 {
            for j in 0..4 {
                let fd = (a[(i, j)] - b[(i, j)]) / (2.0 * h);
                assert_relative_eq!(g[p][(i, j)], fd, epsilon = 1e-7);
            }
        }
    }
}

#[test]
fn optimisation_improves_lml_and_recovers_length_scale() {
    // y = sin(x) + noise on [0, 10]; the fitted length-scale should be O(1).
    let mut rng = StdRng::seed_from_u64(3);
    let x: Vec<[f64; 1]> = (0..40).map(|i| [i as f64 * 0.25]).collect();
    let y: Vec<[f64; 1]> = x
        .iter()
        .map(|r| [r[0].sin() + 0.05 * (rng.random::<f64>() - 0.5)])
        .collect();
    for l0 in [0.1, 5.0] {
        let params = GpRegressionParams::squared_exponential()
            .length_scale(l0)
            .noise_std(0.3);
        let fixed = params.clone().optimize(false).fit(&x, &y).unwrap();
        let model = params.fit(&x, &y).unwrap();
        let rep = model.optimizer_report().unwrap();
        assert!(
            model.log_marginal_likelihood() > fixed.log_marginal_likelihood() + 1.0,
            "{rep:?}"
        );
        assert_relative_eq!(
            rep.final_lml,
            model.log_marginal_likelihood(),
            epsilon = 1e-8
        );
        let l = model.kernel().length_scale;
        assert!(
            (0.7..3.0).contains(&l),
            "length-scale {l} from {l0}: {rep:?}"
        );
        // Noise on the normalised scale: true std 0.05/sqrt(12)/std(sin) ≈ 0.02.
        assert!(model.noise_std() < 0.1, "noise {}", model.noise_std());
        let (m, v) = model
            .predict_one(&[std::f64::consts::FRAC_PI_2 * 3.0])
            .unwrap();
        assert!((m[0] + 1.0).abs() < 0.05, "mean {m:?}");
        assert!(model.is_confident(v), "variance {v}");
        // Far from the data the variance reverts to the prior and is not trusted.
        let (_, vfar) = model.predict_one(&[40.0]).unwrap();
        assert!(!model.is_confident(vfar));
    }
}

#[test]
fn output_normalisation_is_stored_and_undone() {
    let x: Vec<[f64; 1]> = (0..10).map(|i| [i as f64]).collect();
    let y: Vec<[f64; 2]> = x
        .iter()
        .map(|r| [100.0 + 10.0 * r[0], -0.01 * r[0]])
        .collect();
    let model = GpRegressionParams::squared_exponential()
        .length_scale(3.0)
        .noise_std(1e-3)
        .optimize(false)
        .fit(&x, &y)
        .unwrap();
    let (mean, std) = model.normalisation();
    assert_relative_eq!(mean[0], 145.0, epsilon = 1e-9);
    assert_relative_eq!(std[0] / std[1], 1000.0, epsilon = 1e-9);
    let p = model.predict(&[[4.0]]).unwrap();
    assert_relative_eq!(p.mean[0][0], 140.0, epsilon = 1e-2);
    assert_relative_eq!(p.mean[0][1], -0.04, epsilon = 1e-5);
    assert_relative_eq!(
        p.variance_original[0][0] / p.variance_original[0][1],
        1e6,
        max_relative = 1e-9
    );
}

#[test]
fn validated_params_round_trip_and_bad_values_are_refused_when_read() {
    let p = GpRegressionParams::squared_exponential()
        .noise_std(0.25)
        .check()
        .unwrap();
    let json = serde_json::to_string(&p).unwrap();
    let back: GpRegressionValidParams<SquaredExponential> = serde_json::from_str(&json).unwrap();
    assert_eq!(back, p);
    let bad = json.replace("0.25", "-0.25");
    let e = serde_json::from_str::<GpRegressionValidParams<SquaredExponential>>(&bad).unwrap_err();
    assert!(e.to_string().contains("noise_std"), "{e}");
    let c = GpClassifierParams::default()
        .threshold(0.6)
        .check()
        .unwrap();
    assert_eq!(c.threshold(), 0.6);
    let json = serde_json::to_string(&c).unwrap().replace("0.6", "1.6");
    let e = serde_json::from_str::<GpClassifierValidParams<Linear>>(&json).unwrap_err();
    assert!(e.to_string().contains("threshold"), "{e}");
    // Back to a builder, changed, checked again.
    let again = GpClassifierParams::from(c).threshold(0.0).check();
    assert!(again.is_err());
}

#[test]
fn builder_rejects_bad_hyper_parameters() {
    let x = [[0.0], [1.0]];
    let y = [[0.0], [1.0]];
    let e = GpRegressionParams::squared_exponential()
        .length_scale(-1.0)
        .fit(&x, &y)
        .unwrap_err();
    assert!(e.to_string().contains("length_scale"), "{e}");
    let e = GpRegressionParams::squared_exponential()
        .noise_std(0.0)
        .fit(&x, &y)
        .unwrap_err();
    assert!(e.to_string().contains("noise_std"), "{e}");
    let e = GpRegressionParams::squared_exponential()
        .fit(&x, &[[0.0]])
        .unwrap_err();
    assert!(matches!(e, GpError::InvalidData(_)), "{e}");
    let e = GpRegressionParams::squared_exponential()
        .fit(&[[0.0], [f64::NAN]], &y)
        .unwrap_err();
    assert!(e.to_string().contains("not finite"), "{e}");
    let e = GpClassifierParams::default()
        .threshold(1.5)
        .check()
        .unwrap_err();
    assert!(e.to_string().contains("threshold"), "{e}");
    let model = GpRegressionParams::squared_exponential()
        .optimize(false)
        .fit(&x, &y)
        .unwrap();
    let e = model.predict(&[[0.0, 1.0]]).unwrap_err();
    assert!(e.to_string().contains("expects 1"), "{e}");
}

fn toy_classes() -> (Vec<[f64; 2]>, Vec<bool>) {
    let mut x = Vec::new();
    let mut y = Vec::new();
    for i in 0..10 {
        let t = i as f64 * 0.25;
        x.push([1.0 + t, (i as f64 * 0.7).sin()]);
        y.push(true);
        x.push([-1.0 - t, (i as f64 * 1.3).cos()]);
        y.push(false);
    }
    (x, y)
}

#[test]
fn laplace_classifier_separates_toy_set() {
    let (x, y) = toy_classes();
    let model = GpClassifierParams::default().fit(&x, &y).unwrap();
    let (iters, converged) = model.newton();
    assert!(converged, "Newton did not converge in {iters} iterations");
    let p = model
        .predict_proba(&[[2.0, 0.0], [-2.0, 0.0], [0.0, 0.0], [3.0, 0.5]])
        .unwrap();
    assert!(p[0] > 0.9, "{p:?}");
    assert!(p[1] < 0.1, "{p:?}");
    assert!((p[2] - 0.5).abs() < 0.1, "{p:?}");
    assert!(p[3] > 0.9, "{p:?}");
    assert_eq!(
        model.classify(&[[2.0, 0.0], [0.0, 0.0]]).unwrap(),
        vec![true, false]
    );
    // Latent mode has the labels' signs; Eq. 3.32 is finite and negative.
    for (f, yi) in model.latent_mode().iter().zip(&y) {
        assert_eq!(*f > 0.0, *yi);
    }
    assert!(model.log_marginal_likelihood() < 0.0);
    // Mode condition (GPML Eq. 3.17): f̂ = K ∇log p(y|f̂).
    let k = Linear::default();
    for i in 0..x.len() {
        let s: f64 = (0..x.len())
            .map(|j| {
                let t = if y[j] { 1.0 } else { 0.0 };
                let pi = 1.0 / (1.0 + (-model.latent_mode()[j]).exp());
                k.value(&x[i], &x[j]) * (t - pi)
            })
            .sum();
        assert_relative_eq!(s, model.latent_mode()[i], epsilon = 1e-5);
    }
}

#[test]
fn laplace_classifier_with_se_kernel() {
    let (x, y) = toy_classes();
    let model = GpClassifierParams::new(SquaredExponential::new(1.5, 3.0))
        .fit(&x, &y)
        .unwrap();
    let p = model.predict_proba(&[[1.5, 0.0], [-1.5, 0.0]]).unwrap();
    assert!(p[0] > 0.8 && p[1] < 0.2, "{p:?}");
}

#[test]
fn jitter_policy_on_singular_gram() {
    // Rank-one matrix of ones: exact factorisation fails, jitter succeeds.
    let a = Mat::from_fn(3, 3, |_, _| 1.0);
    let c = Cholesky::new(a.as_ref(), &JitterPolicy::default()).unwrap();
    assert!(c.jitter() >= 1e-10 && c.jitter() <= 1e-4, "{}", c.jitter());
    assert_relative_eq!(c.jitter_added(), c.jitter() * 1.0);
    // L Lᵀ reproduces A + δI.
    let l = c.l();
    for i in 0..3 {
        for j in 0..3 {
            let s: f64 = (0..3).map(|k| l[(i, k)] * l[(j, k)]).sum();
            let want = 1.0 + if i == j { c.jitter_added() } else { 0.0 };
            assert_relative_eq!(s, want, epsilon = 1e-12);
        }
    }
    // Without jitter it is an error.
    let e = Cholesky::new(a.as_ref(), &JitterPolicy::none()).unwrap_err();
    assert!(
        matches!(e, CholeskyError::NotPositiveDefinite { .. }),
        "{e}"
    );
    // An indefinite matrix is rejected after the largest jitter, with a clear message.
    let b = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else { 2.0 });
    let e = Cholesky::new(b.as_ref(), &JitterPolicy::default()).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("not positive definite") && msg.contains("1e-4"),
        "{msg}"
    );
    // A positive-definite matrix needs none.
    let i2 = Mat::<f64>::identity(2, 2);
    assert_eq!(
        Cholesky::new(i2.as_ref(), &JitterPolicy::default())
            .unwrap()
            .jitter(),
        0.0
    );
    // A GP on duplicated inputs with (almost) no noise fits thanks to jitter.
    let x = [[1.0], [1.0], [1.0], [2.0]];
    let y = [[0.0], [0.0], [0.0], [1.0]];
    let model = GpRegressionParams::squared_exponential()
        .noise_std(1e-12)
        .optimize(false)
        .fit(&x, &y)
        .unwrap();
    assert!(model.jitter() > 0.0);
}

#[test]
fn model_files_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let (x, y) = random_data(15, 4, 2, 11);
    let model = GpRegressionParams::squared_exponential()
        .length_scale(2.0)
        .max_iters(20)
        .fit(&x, &y)
        .unwrap();
    let path = dir.path().join("gpr.json");
    model_file::save(&path, &model).unwrap();
    let back: GpRegression<SquaredExponential> = model_file::load(&path).unwrap();
    let tests: Vec<Vec<f64>> = random_data(5, 4, 1, 12).0;
    let (p1, p2) = (
        model.predict(&tests).unwrap(),
        back.predict(&tests).unwrap(),
    );
    assert_eq!(p1, p2);
    assert_eq!(model.params(), back.params());
    assert_eq!(model.optimizer_report(), back.optimizer_report());
    // Wrong kernel type and wrong model kind are refused.
    let e = model_file::load::<GpRegression<Linear>>(&path).unwrap_err();
    assert!(e.to_string().contains("squared_exponential"), "{e}");
    let e = model_file::load::<GpClassifier<Linear>>(&path).unwrap_err();
    assert!(matches!(e, ModelFileError::WrongFormat { .. }), "{e}");

    let (xc, yc) = toy_classes();
    let clf = GpClassifierParams::default()
        .threshold(0.6)
        .fit(&xc, &yc)
        .unwrap();
    let cpath = dir.path().join("gpc.json");
    model_file::save(&cpath, &clf).unwrap();
    let cback: GpClassifier<Linear> = model_file::load(&cpath).unwrap();
    let q = [[0.3, 0.1], [-1.2, 2.0]];
    assert_eq!(
        clf.predict_proba(&q).unwrap(),
        cback.predict_proba(&q).unwrap()
    );
    assert_eq!(cback.params().threshold(), 0.6);
}
