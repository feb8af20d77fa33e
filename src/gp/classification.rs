//! Binary Gaussian-process classification with the Laplace approximation
//! (GPML ch. 3).
//!
//! * Likelihood: **logistic**, `p(y_i | f_i) = σ(y_i f_i)`, labels `y ∈ {−1, +1}`.
//! * Mode finding: GPML Algorithm 3.1 (Newton on `Ψ(f) = log p(y|f) − ½ fᵀK⁻¹f`,
//!   with `B = I + W^½ K W^½` so that only well-conditioned matrices are
//!   factorised). Logistic log-likelihood is concave, so Newton converges; a step
//!   is nevertheless halved (in `a`, `f = K a`) while `Ψ` does not increase, as the
//!   GPML reference code does.
//! * Prediction: GPML Algorithm 3.2 for the latent mean `f̄* = k*ᵀ ∇log p(y|f̂)`
//!   and variance `V[f*] = k** − vᵀv`, `v = L \ (W^½ k*)`; the averaged predictive
//!   probability `∫ σ(f*) N(f* | f̄*, V) df*` uses the **probit approximation of the
//!   logistic** (MacKay 1992; GPML § 3.4.2 and Eq. 3.25 discussion):
//!   `π̄* ≈ σ(κ f̄*)`, `κ = (1 + π V / 8)^{−½}`.
//! * Approximate log marginal likelihood, GPML Eq. 3.32 (Alg. 3.1 line 10).
//!
//! The default kernel is [`Linear`](super::Linear) and the default decision threshold on the
//! predicted probability is 0.78, as in Del Duchetto et al. (RA-L 2018).
//! Hyper-parameters are not optimised here (GPML Alg. 5.1 is not implemented): the
//! kernel is used as given.

use super::cholesky::Cholesky;
use super::kernel::{check_kernel_name, row_sq_norms, InnerProducts, Kernel};
use super::{mat_to_rows, rows_to_mat, sigmoid, GpError};
use crate::model_file::ModelFormat;
use faer::{Mat, MatRef};
use serde::{Deserialize, Serialize};

mod params;
pub use params::{GpClassifierParams, GpClassifierValidParams};

impl<K: Kernel> GpClassifierParams<K> {
    /// Validate, then fit on rows `x` with labels `y` (`true` = positive class).
    pub fn fit<R: AsRef<[f64]>>(&self, x: &[R], y: &[bool]) -> Result<GpClassifier<K>, GpError> {
        self.clone().check()?.fit(x, y)
    }
}

impl<K: Kernel> GpClassifierValidParams<K> {
    /// Fit on rows `x` with labels `y` (`true` = positive class).
    pub fn fit<R: AsRef<[f64]>>(&self, x: &[R], y: &[bool]) -> Result<GpClassifier<K>, GpError> {
        let xm = rows_to_mat(x, None, "training inputs")?;
        if y.len() != xm.nrows() {
            return Err(GpError::InvalidData(format!(
                "{} input rows but {} labels",
                xm.nrows(),
                y.len()
            )));
        }
        GpClassifier::fit_mat(self.clone(), xm, y.to_vec())
    }
}

/// A fitted Laplace GP classifier.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(
    try_from = "GpClassifierFile<K>",
    into = "GpClassifierFile<K>",
    bound = "K: Kernel"
)]
pub struct GpClassifier<K: Kernel> {
    params: GpClassifierValidParams<K>,
    x: Mat<f64>,
    /// Squared norms of the training rows (cached for predictions).
    x_sq: Vec<f64>,
    y: Vec<bool>,
    /// Posterior mode f̂.
    f_hat: Vec<f64>,
    /// ∇ log p(y | f̂) = t − π.
    grad_loglik: Vec<f64>,
    /// W^½ at the mode.
    sqrt_w: Vec<f64>,
    /// Cholesky of B = I + W^½ K W^½.
    chol_b: Cholesky,
    log_marginal: f64,
    newton_iters: usize,
    converged: bool,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(bound = "K: Kernel")]
struct GpClassifierFile<K: Kernel> {
    kernel_name: String,
    params: GpClassifierValidParams<K>,
    x: Vec<Vec<f64>>,
    y: Vec<bool>,
    f_hat: Vec<f64>,
    jitter_added: f64,
    jitter: f64,
    log_marginal_likelihood: f64,
    newton_iters: usize,
    converged: bool,
}

impl<K: Kernel> From<GpClassifier<K>> for GpClassifierFile<K> {
    fn from(m: GpClassifier<K>) -> Self {
        Self {
            kernel_name: K::NAME.into(),
            x: mat_to_rows(&m.x),
            y: m.y,
            f_hat: m.f_hat,
            jitter_added: m.chol_b.jitter_added(),
            jitter: m.chol_b.jitter(),
            log_marginal_likelihood: m.log_marginal,
            newton_iters: m.newton_iters,
            converged: m.converged,
            params: m.params,
        }
    }
}

impl<K: Kernel> TryFrom<GpClassifierFile<K>> for GpClassifier<K> {
    type Error = GpError;
    fn try_from(f: GpClassifierFile<K>) -> Result<Self, GpError> {
        check_kernel_name::<K>(&f.kernel_name)?;
        let params = f.params;
        let x = rows_to_mat(&f.x, None, "stored inputs")?;
        if f.y.len() != x.nrows() || f.f_hat.len() != x.nrows() {
            return Err(GpError::InconsistentModel(format!(
                "{} inputs, {} labels, {} latent values",
                x.nrows(),
                f.y.len(),
                f.f_hat.len()
            )));
        }
        if f.f_hat.iter().any(|v| !v.is_finite()) || f.jitter_added.is_nan() || f.jitter_added < 0.0
        {
            return Err(GpError::InconsistentModel(
                "non-finite latent mode or jitter".into(),
            ));
        }
        let k = params.kernel_ref().gram(x.as_ref());
        let (grad, sqrt_w) = likelihood_terms(&f.f_hat, &f.y);
        let b = b_matrix(&k, &sqrt_w);
        let chol_b = Cholesky::with_added(b.as_ref(), f.jitter_added, f.jitter)?;
        Ok(Self {
            params,
            x_sq: row_sq_norms(x.as_ref()),
            x,
            y: f.y,
            f_hat: f.f_hat,
            grad_loglik: grad,
            sqrt_w,
            chol_b,
            log_marginal: f.log_marginal_likelihood,
            newton_iters: f.newton_iters,
            converged: f.converged,
        })
    }
}

impl<K: Kernel> ModelFormat for GpClassifier<K> {
    const FORMAT: &'static str = "spair.gp.classifier";
    const VERSION: u32 = 1;
}

fn target(y: bool) -> f64 {
    if y {
        1.0
    } else {
        0.0
    }
}

/// `log p(y|f) = Σ −log(1 + exp(−y_i f_i))`, stable.
fn log_lik(f: &[f64], y: &[bool]) -> f64 {
    f.iter()
        .zip(y)
        .map(|(fi, yi)| {
            let z = if *yi { *fi } else { -*fi };
            // −log(1 + e^{−z})
            if z > 0.0 {
                -(-z).exp().ln_1p()
            } else {
                z - z.exp().ln_1p()
            }
        })
        .sum()
}

/// `∇ log p(y|f) = t − π` and `W^½ = sqrt(π (1 − π))` (GPML Eq. 3.15).
fn likelihood_terms(f: &[f64], y: &[bool]) -> (Vec<f64>, Vec<f64>) {
    let mut g = Vec::with_capacity(f.len());
    let mut sw = Vec::with_capacity(f.len());
    for (fi, yi) in f.iter().zip(y) {
        let pi = sigmoid(*fi);
        g.push(target(*yi) - pi);
        sw.push((pi * (1.0 - pi)).sqrt());
    }
    (g, sw)
}

/// `B = I + W^½ K W^½`.
fn b_matrix(k: &Mat<f64>, sqrt_w: &[f64]) -> Mat<f64> {
    let n = k.nrows();
    Mat::from_fn(n, n, |i, j| {
        let v = sqrt_w[i] * k[(i, j)] * sqrt_w[j];
        if i == j {
            1.0 + v
        } else {
            v
        }
    })
}

fn mat_vec(k: &Mat<f64>, v: &[f64]) -> Vec<f64> {
    let n = k.nrows();
    let mut out = vec![0.0; n];
    for (j, vj) in v.iter().enumerate() {
        for (o, kij) in out.iter_mut().zip(k.col_as_slice(j)) {
            *o += kij * vj;
        }
    }
    out
}

fn col(v: &[f64]) -> Mat<f64> {
    Mat::from_fn(v.len(), 1, |i, _| v[i])
}

impl<K: Kernel> GpClassifier<K> {
    fn fit_mat(
        params: GpClassifierValidParams<K>,
        x: Mat<f64>,
        y: Vec<bool>,
    ) -> Result<Self, GpError> {
        let n = x.nrows();
        let k = params
            .kernel_ref()
            .matrix_from(&InnerProducts::new(x.as_ref()));
        let mut f = vec![0.0; n];
        let mut a = vec![0.0; n];
        let psi = |a: &[f64], f: &[f64]| {
            -0.5 * a.iter().zip(f).map(|(x, y)| x * y).sum::<f64>() + log_lik(f, &y)
        };
        let mut obj = psi(&a, &f);
        let mut iters = 0;
        let mut converged = false;
        while iters < params.max_iters() {
            iters += 1;
            // GPML Alg. 3.1 lines 4–8.
            let (grad, sw) = likelihood_terms(&f, &y);
            let b = b_matrix(&k, &sw);
            let chol = Cholesky::new(b.as_ref(), &params.jitter())?;
            let w: Vec<f64> = sw.iter().map(|s| s * s).collect();
            let bvec: Vec<f64> = (0..n).map(|i| w[i] * f[i] + grad[i]).collect();
            let kb = mat_vec(&k, &bvec);
            let mut rhs = col(&(0..n).map(|i| sw[i] * kb[i]).collect::<Vec<_>>());
            chol.solve_l_in_place(&mut rhs);
            chol.solve_lt_in_place(&mut rhs);
            let a_new: Vec<f64> = (0..n).map(|i| bvec[i] - sw[i] * rhs[(i, 0)]).collect();
            // Step halving on Ψ along a ↦ a_old + s (a_new − a_old).
            let da: Vec<f64> = a_new.iter().zip(&a).map(|(n, o)| n - o).collect();
            let mut step = 1.0;
            let (mut a_try, mut f_try, mut obj_try);
            loop {
                a_try = a
                    .iter()
                    .zip(&da)
                    .map(|(o, d)| o + step * d)
                    .collect::<Vec<_>>();
                f_try = mat_vec(&k, &a_try);
                obj_try = psi(&a_try, &f_try);
                if obj_try >= obj - 1e-12 * obj.abs() || step < 1e-6 {
                    break;
                }
                step *= 0.5;
            }
            let change = obj_try - obj;
            a = a_try;
            f = f_try;
            obj = obj_try;
            if change.abs() < params.tol() * (1.0 + obj.abs()) {
                converged = true;
                break;
            }
        }
        let (grad, sw) = likelihood_terms(&f, &y);
        let b = b_matrix(&k, &sw);
        let chol_b = Cholesky::new(b.as_ref(), &params.jitter())?;
        // GPML Alg. 3.1 line 10: log q(y|X,θ) = Ψ(f̂) − Σ log L_ii.
        let log_marginal = obj - 0.5 * chol_b.log_det();
        Ok(Self {
            params,
            x_sq: row_sq_norms(x.as_ref()),
            x,
            y,
            f_hat: f,
            grad_loglik: grad,
            sqrt_w: sw,
            chol_b,
            log_marginal,
            newton_iters: iters,
            converged,
        })
    }

    /// Latent predictive means and variances at the rows of `xs` (GPML Alg. 3.2
    /// lines 4–6).
    pub fn predict_latent<R: AsRef<[f64]>>(
        &self,
        xs: &[R],
    ) -> Result<(Vec<f64>, Vec<f64>), GpError> {
        let xs = rows_to_mat(xs, Some(self.x.ncols()), "test inputs")?;
        Ok(self.latent(xs.as_ref()))
    }

    fn latent(&self, xs: MatRef<'_, f64>) -> (Vec<f64>, Vec<f64>) {
        let ks = self
            .params
            .kernel_ref()
            .matrix_from(&InnerProducts::cross_with_norms(
                xs,
                self.x.as_ref(),
                self.x_sq.clone(),
            )); // m × n
        let m = xs.nrows();
        let n = self.x.nrows();
        let mean: Vec<f64> = (0..m)
            .map(|i| (0..n).map(|j| ks[(i, j)] * self.grad_loglik[j]).sum())
            .collect();
        let mut v = Mat::from_fn(n, m, |j, i| self.sqrt_w[j] * ks[(i, j)]);
        drop(ks);
        self.chol_b.solve_l_in_place(&mut v);
        let kss = self.params.kernel_ref().diag(xs);
        let var = (0..m)
            .map(|i| {
                let s: f64 = v.col_as_slice(i).iter().map(|a| a * a).sum();
                (kss[i] - s).max(0.0)
            })
            .collect();
        (mean, var)
    }

    /// Averaged predictive probabilities `π̄* = p(y* = +1 | x*)` (GPML Alg. 3.2
    /// line 7, probit approximation of the logistic — see the module docs).
    pub fn predict_proba<R: AsRef<[f64]>>(&self, xs: &[R]) -> Result<Vec<f64>, GpError> {
        let (mean, var) = self.predict_latent(xs)?;
        Ok(mean
            .iter()
            .zip(&var)
            .map(|(m, v)| {
                let kappa = 1.0 / (1.0 + std::f64::consts::PI * v / 8.0).sqrt();
                sigmoid(kappa * m)
            })
            .collect())
    }

    /// `predict_proba > threshold` for every row.
    pub fn classify<R: AsRef<[f64]>>(&self, xs: &[R]) -> Result<Vec<bool>, GpError> {
        Ok(self
            .predict_proba(xs)?
            .into_iter()
            .map(|p| p > self.params.threshold())
            .collect())
    }

    /// Approximate log marginal likelihood `log q(y|X,θ)` (GPML Eq. 3.32).
    pub fn log_marginal_likelihood(&self) -> f64 {
        self.log_marginal
    }

    /// Posterior mode `f̂` at the training inputs.
    pub fn latent_mode(&self) -> &[f64] {
        &self.f_hat
    }

    /// Newton iterations run and whether they converged.
    pub fn newton(&self) -> (usize, bool) {
        (self.newton_iters, self.converged)
    }

    /// The hyper-parameters.
    pub fn params(&self) -> &GpClassifierValidParams<K> {
        &self.params
    }
}
