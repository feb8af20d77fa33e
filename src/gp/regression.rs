//! Gaussian-process regression (GPML ch. 2 and 5), several outputs sharing one
//! kernel and one noise level — in the navigation recovery, the two outputs are the
//! linear and angular velocity `(v, ω)`.
//!
//! * Prediction: GPML Algorithm 2.1 (Cholesky, `α = Lᵀ\(L\y)`, mean `k*ᵀα`,
//!   variance `k** − vᵀv` with `v = L\k*`).
//! * Evidence: log marginal likelihood, GPML Eq. 2.30, summed over the outputs:
//!   `log p(Y|X,θ) = Σ_k [−½ y_kᵀ α_k] − p Σ_i log L_ii − (n p / 2) log 2π`.
//! * Its gradient, GPML Eq. 5.9, summed over the outputs:
//!   `∂/∂θ_j = ½ tr((α αᵀ − p K⁻¹) ∂K/∂θ_j)`, with `K = K_f + σ_n² I`.
//! * Hyper-parameters `θ = (kernel log params…, log σ_n)` by maximising the log
//!   marginal likelihood with L-BFGS ([`super::lbfgs`]: memory 10, step-limited,
//!   backtracking Armijo line search; see there why not `argmin`), starting from
//!   the kernel given to the builder (so the initial
//!   length-scale is configurable, [`GpRegressionParams::length_scale`]). The
//!   search is unconstrained in log space, with a quadratic penalty outside the box
//!   `[log 1e-5, log 1e5]` on every log hyper-parameter (scikit-learn's default
//!   bounds) so that it cannot run away on degenerate data. An evaluation whose
//!   gram matrix cannot be factorised counts as a failed trial step (the line
//!   search shortens the step); the best point seen inside the box is returned.
//!
//! Outputs are normalised per column (mean, std; stored in the model) before
//! fitting, as scikit-learn's `normalize_y=True`. Predictive variances are returned
//! on that normalised scale — the scale on which Del Duchetto et al. (RA-L 2018)
//! threshold the variance (`τ = 0.03`, [`GpRegressionParams::variance_threshold`]) —
//! and per output in the original units.

use super::cholesky::{Cholesky, JitterPolicy};
use super::kernel::{check_kernel_name, row_sq_norms, InnerProducts, Kernel};
use super::lbfgs::{minimize, LbfgsSettings};
use super::{mat_to_rows, rows_to_mat, GpError};
use crate::model_file::ModelFormat;
use faer::{Accum, Mat, MatRef};
use serde::{Deserialize, Serialize};

const LN_2PI: f64 = 1.837_877_066_409_345_5;

mod params;
pub use params::{GpRegressionParams, GpRegressionValidParams};

impl<K: Kernel> GpRegressionParams<K> {
    /// Validate, then fit on rows `x` (n × d) and targets `y` (n × p).
    pub fn fit<R: AsRef<[f64]>, S: AsRef<[f64]>>(
        &self,
        x: &[R],
        y: &[S],
    ) -> Result<GpRegression<K>, GpError> {
        self.clone().check()?.fit(x, y)
    }
}

impl<K: Kernel> GpRegressionValidParams<K> {
    /// Fit on rows `x` (n × d) and targets `y` (n × p).
    pub fn fit<R: AsRef<[f64]>, S: AsRef<[f64]>>(
        &self,
        x: &[R],
        y: &[S],
    ) -> Result<GpRegression<K>, GpError> {
        let xm = rows_to_mat(x, None, "training inputs")?;
        let ym = rows_to_mat(y, None, "training targets")?;
        if ym.nrows() != xm.nrows() {
            return Err(GpError::InvalidData(format!(
                "{} input rows but {} target rows",
                xm.nrows(),
                ym.nrows()
            )));
        }
        GpRegression::fit_mats(self.clone(), xm, ym)
    }
}

/// What the hyper-parameter optimiser did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OptimizerReport {
    /// Optimiser used.
    pub method: String,
    /// Iterations run.
    pub iterations: u64,
    /// Log-marginal-likelihood evaluations (each one Cholesky).
    pub evaluations: u64,
    /// Log marginal likelihood at the starting point.
    pub initial_lml: f64,
    /// Log marginal likelihood at the returned point.
    pub final_lml: f64,
    /// Why it stopped.
    pub termination: String,
}

/// Predictions for a set of test inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// Predictive means in original units, one row per test input (length p).
    pub mean: Vec<Vec<f64>>,
    /// Latent (noise-free) predictive variance on the normalised scale, shared by
    /// all outputs: `k** − vᵀv` (GPML Alg. 2.1 line 6).
    pub variance: Vec<f64>,
    /// Normalised noise variance σ_n² (add it to `variance` for the variance of a
    /// new noisy observation).
    pub noise_variance: f64,
    /// Per test input and output, the latent variance in original units
    /// (`variance · std_k²`).
    pub variance_original: Vec<Vec<f64>>,
}

/// A fitted GP regression model (see the module docs).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(
    try_from = "GpRegressionFile<K>",
    into = "GpRegressionFile<K>",
    bound = "K: Kernel"
)]
pub struct GpRegression<K: Kernel> {
    params: GpRegressionValidParams<K>,
    x: Mat<f64>,
    /// Squared norms of the training rows (cached for predictions).
    x_sq: Vec<f64>,
    y_norm: Mat<f64>,
    y_mean: Vec<f64>,
    y_std: Vec<f64>,
    chol: Cholesky,
    alpha: Mat<f64>,
    lml: f64,
    report: Option<OptimizerReport>,
}

/// Serialised form: data and hyper-parameters; the factorisation is recomputed on
/// load with the stored jitter, so the file stays O(n·d) and not O(n²).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(bound = "K: Kernel")]
struct GpRegressionFile<K: Kernel> {
    kernel_name: String,
    params: GpRegressionValidParams<K>,
    x: Vec<Vec<f64>>,
    y_normalised: Vec<Vec<f64>>,
    y_mean: Vec<f64>,
    y_std: Vec<f64>,
    jitter: f64,
    jitter_added: f64,
    log_marginal_likelihood: f64,
    optimizer: Option<OptimizerReport>,
}

impl<K: Kernel> From<GpRegression<K>> for GpRegressionFile<K> {
    fn from(m: GpRegression<K>) -> Self {
        Self {
            kernel_name: K::NAME.to_string(),
            x: mat_to_rows(&m.x),
            y_normalised: mat_to_rows(&m.y_norm),
            y_mean: m.y_mean,
            y_std: m.y_std,
            jitter: m.chol.jitter(),
            jitter_added: m.chol.jitter_added(),
            log_marginal_likelihood: m.lml,
            optimizer: m.report,
            params: m.params,
        }
    }
}

impl<K: Kernel> TryFrom<GpRegressionFile<K>> for GpRegression<K> {
    type Error = GpError;
    fn try_from(f: GpRegressionFile<K>) -> Result<Self, GpError> {
        check_kernel_name::<K>(&f.kernel_name)?;
        let params = f.params;
        let x = rows_to_mat(&f.x, None, "stored inputs")?;
        let y_norm = rows_to_mat(&f.y_normalised, None, "stored targets")?;
        let p = y_norm.ncols();
        if y_norm.nrows() != x.nrows() || f.y_mean.len() != p || f.y_std.len() != p {
            return Err(GpError::InconsistentModel(format!(
                "{} inputs, {}×{} targets, {} means, {} stds",
                x.nrows(),
                y_norm.nrows(),
                p,
                f.y_mean.len(),
                f.y_std.len()
            )));
        }
        if !(f.jitter_added.is_finite() && f.jitter_added >= 0.0) {
            return Err(GpError::InconsistentModel(format!(
                "jitter_added = {}",
                f.jitter_added
            )));
        }
        let ip = InnerProducts::new(x.as_ref());
        let k = noisy_gram(params.kernel_ref(), params.noise_std(), &ip);
        let chol = Cholesky::with_added(k.as_ref(), f.jitter_added, f.jitter)?;
        let alpha = chol.solve(y_norm.as_ref());
        Ok(Self {
            params,
            x_sq: row_sq_norms(x.as_ref()),
            x,
            y_norm,
            y_mean: f.y_mean,
            y_std: f.y_std,
            chol,
            alpha,
            lml: f.log_marginal_likelihood,
            report: f.optimizer,
        })
    }
}

impl<K: Kernel> ModelFormat for GpRegression<K> {
    const FORMAT: &'static str = "spair.gp.regression";
    const VERSION: u32 = 1;
}

fn noisy_gram<K: Kernel>(kernel: &K, noise_std: f64, ip: &InnerProducts) -> Mat<f64> {
    let mut k = kernel.matrix_from(ip);
    let s2 = noise_std * noise_std;
    for i in 0..k.nrows() {
        k[(i, i)] += s2;
    }
    k
}

/// Result of one evidence evaluation.
struct Evidence {
    lml: f64,
    /// Gradient w.r.t. (kernel log params…, log σ_n).
    grad: Option<Vec<f64>>,
    chol: Cholesky,
    alpha: Mat<f64>,
}

/// Log marginal likelihood (GPML Eq. 2.30, summed over outputs) and optionally its
/// gradient (Eq. 5.9).
fn evidence<K: Kernel>(
    kernel: &K,
    noise_std: f64,
    ip: &InnerProducts,
    y: &Mat<f64>,
    jitter: &JitterPolicy,
    want_grad: bool,
) -> Result<Evidence, GpError> {
    let n = y.nrows();
    let p = y.ncols() as f64;
    let mut k = noisy_gram(kernel, noise_std, ip);
    let chol = Cholesky::new(k.as_ref(), jitter)?;
    let alpha = chol.solve(y.as_ref());
    let mut fit = 0.0;
    for c in 0..y.ncols() {
        for i in 0..n {
            fit += y[(i, c)] * alpha[(i, c)];
        }
    }
    let lml = -0.5 * fit - 0.5 * p * chol.log_det() - 0.5 * n as f64 * p * LN_2PI;
    let grad = if want_grad {
        // W = α αᵀ − p K⁻¹
        let mut w = chol.inverse();
        for j in 0..n {
            for v in w.col_as_slice_mut(j) {
                *v *= -p;
            }
        }
        faer::linalg::matmul::matmul(
            w.as_mut(),
            Accum::Add,
            alpha.as_ref(),
            alpha.transpose(),
            1.0,
            faer::get_global_parallelism(),
        );
        // Back to the noise-free gram for the kernel's own gradient.
        let s2 = noise_std * noise_std;
        for i in 0..n {
            k[(i, i)] -= s2;
        }
        let mut g: Vec<f64> = kernel
            .contract_gradient_with_gram(ip, &k, &w)
            .into_iter()
            .map(|v| 0.5 * v)
            .collect();
        let tr: f64 = (0..n).map(|i| w[(i, i)]).sum();
        g.push(noise_std * noise_std * tr);
        Some(g)
    } else {
        None
    };
    Ok(Evidence {
        lml,
        grad,
        chol,
        alpha,
    })
}

/// The optimisation problem: minimise `−log p(Y|X,θ)` (+ box penalty) over the
/// free log hyper-parameters.
struct NegLml<'a, K: Kernel> {
    kernel: K,
    log_noise: f64,
    optimize_noise: bool,
    ip: &'a InnerProducts,
    y: &'a Mat<f64>,
    jitter: JitterPolicy,
    bounds: (f64, f64),
    /// Best point seen inside the box: (θ, log marginal likelihood).
    best: Option<(Vec<f64>, f64)>,
}

/// Penalty weight outside the log box.
const PENALTY: f64 = 10.0;

impl<K: Kernel> NegLml<'_, K> {
    fn split(&self, theta: &[f64]) -> Result<(K, f64), GpError> {
        let nk = self.kernel.log_params().len();
        let mut k = self.kernel.clone();
        k.set_log_params(&theta[..nk])?;
        let ln = if self.optimize_noise {
            theta[nk]
        } else {
            self.log_noise
        };
        Ok((k, ln))
    }

    fn eval(&mut self, theta: &[f64]) -> Result<(f64, Vec<f64>), GpError> {
        let (k, ln) = self.split(theta)?;
        let ev = evidence(&k, ln.exp(), self.ip, self.y, &self.jitter, true)?;
        let full = ev.grad.unwrap_or_default();
        let nk = self.kernel.log_params().len();
        let mut grad: Vec<f64> = full[..nk].iter().map(|g| -g).collect();
        if self.optimize_noise {
            grad.push(-full[nk]);
        }
        let mut cost = -ev.lml;
        let (lo, hi) = self.bounds;
        for (t, g) in theta.iter().zip(grad.iter_mut()) {
            let over = if *t > hi {
                t - hi
            } else if *t < lo {
                t - lo
            } else {
                0.0
            };
            cost += 0.5 * PENALTY * over * over;
            *g += PENALTY * over;
        }
        if !cost.is_finite() || grad.iter().any(|g| !g.is_finite()) {
            return Err(GpError::Optimizer(
                "non-finite log marginal likelihood".into(),
            ));
        }
        let inside = theta.iter().all(|t| *t >= lo && *t <= hi);
        let better = match &self.best {
            Some((_, l)) => ev.lml > *l,
            None => true,
        };
        if better && (inside || self.best.is_none()) {
            self.best = Some((theta.to_vec(), ev.lml));
        }
        Ok((cost, grad))
    }
}

impl<K: Kernel> GpRegression<K> {
    fn fit_mats(
        mut params: GpRegressionValidParams<K>,
        x: Mat<f64>,
        y: Mat<f64>,
    ) -> Result<Self, GpError> {
        let (n, p) = (y.nrows(), y.ncols());
        let mut y_mean = vec![0.0; p];
        let mut y_std = vec![1.0; p];
        if params.normalize_y() {
            for c in 0..p {
                let m = (0..n).map(|i| y[(i, c)]).sum::<f64>() / n as f64;
                let v = (0..n).map(|i| (y[(i, c)] - m).powi(2)).sum::<f64>() / n as f64;
                y_mean[c] = m;
                // A constant output is only centred, never divided by zero.
                y_std[c] = if v.sqrt() > 0.0 { v.sqrt() } else { 1.0 };
            }
        }
        let y_norm = Mat::from_fn(n, p, |i, c| (y[(i, c)] - y_mean[c]) / y_std[c]);
        let ip = InnerProducts::new(x.as_ref());
        let mut report = None;
        if params.optimize() {
            let (kernel, noise, rep) = optimise(&params, &ip, &y_norm)?;
            params = params.with_fitted(kernel, noise);
            report = Some(rep);
        }
        let ev = evidence(
            params.kernel_ref(),
            params.noise_std(),
            &ip,
            &y_norm,
            &params.jitter(),
            false,
        )?;
        Ok(Self {
            params,
            x_sq: row_sq_norms(x.as_ref()),
            x,
            y_norm,
            y_mean,
            y_std,
            chol: ev.chol,
            alpha: ev.alpha,
            lml: ev.lml,
            report,
        })
    }

    /// Predictive means and variances at the rows of `xs` (GPML Alg. 2.1).
    pub fn predict<R: AsRef<[f64]>>(&self, xs: &[R]) -> Result<Prediction, GpError> {
        let xs = rows_to_mat(xs, Some(self.x.ncols()), "test inputs")?;
        Ok(self.predict_mat(xs.as_ref()))
    }

    /// Prediction at one input.
    pub fn predict_one(&self, x: &[f64]) -> Result<(Vec<f64>, f64), GpError> {
        let mut p = self.predict(&[x])?;
        let mean = p.mean.pop().unwrap_or_default();
        let var = p.variance.pop().unwrap_or(f64::NAN);
        Ok((mean, var))
    }

    fn predict_mat(&self, xs: MatRef<'_, f64>) -> Prediction {
        let m = xs.nrows();
        let p = self.y_mean.len();
        let ks = self
            .params
            .kernel_ref()
            .matrix_from(&InnerProducts::cross_with_norms(
                xs,
                self.x.as_ref(),
                self.x_sq.clone(),
            )); // m × n
        let mut mu = Mat::zeros(m, p);
        faer::linalg::matmul::matmul(
            mu.as_mut(),
            Accum::Replace,
            ks.as_ref(),
            self.alpha.as_ref(),
            1.0,
            faer::get_global_parallelism(),
        );
        let mut v = ks.transpose().to_owned(); // n × m
        drop(ks);
        self.chol.solve_l_in_place(&mut v);
        let kss = self.params.kernel_ref().diag(xs);
        let variance: Vec<f64> = (0..m)
            .map(|j| {
                let s: f64 = v.col_as_slice(j).iter().map(|a| a * a).sum();
                (kss[j] - s).max(0.0)
            })
            .collect();
        let mean = (0..m)
            .map(|i| {
                (0..p)
                    .map(|c| mu[(i, c)] * self.y_std[c] + self.y_mean[c])
                    .collect()
            })
            .collect();
        let variance_original = variance
            .iter()
            .map(|s| self.y_std.iter().map(|sd| s * sd * sd).collect())
            .collect();
        Prediction {
            mean,
            variance,
            noise_variance: self.params.noise_std().powi(2),
            variance_original,
        }
    }

    /// Leave-one-out latent variances at the training inputs, normalised scale:
    /// `1 / [K_y⁻¹]_ii − σ_n²` (GPML Eq. 5.12: the LOO predictive variance of
    /// `y_i` is `1 / [K_y⁻¹]_ii`), from the stored factorisation.
    pub fn loo_variances(&self) -> Vec<f64> {
        let inv = self.chol.inverse();
        let s2 = self.params.noise_std().powi(2);
        (0..inv.nrows())
            .map(|i| (1.0 / inv[(i, i)] - s2).max(0.0))
            .collect()
    }

    /// Whether a normalised latent variance is below the threshold τ.
    pub fn is_confident(&self, variance: f64) -> bool {
        variance < self.params.variance_threshold()
    }

    /// Log marginal likelihood of the fitted hyper-parameters (normalised outputs).
    pub fn log_marginal_likelihood(&self) -> f64 {
        self.lml
    }

    /// Log marginal likelihood and its gradient w.r.t. `(kernel log params…,
    /// log σ_n)` at the given hyper-parameters, on this model's (normalised)
    /// training data (GPML Eq. 2.30 and 5.9).
    pub fn log_marginal_likelihood_at(
        &self,
        kernel: &K,
        noise_std: f64,
    ) -> Result<(f64, Vec<f64>), GpError> {
        kernel.validate()?;
        let ip = InnerProducts::new(self.x.as_ref());
        let ev = evidence(
            kernel,
            noise_std,
            &ip,
            &self.y_norm,
            &self.params.jitter(),
            true,
        )?;
        Ok((ev.lml, ev.grad.unwrap_or_default()))
    }

    /// The fitted (or fixed) hyper-parameters.
    pub fn params(&self) -> &GpRegressionValidParams<K> {
        &self.params
    }

    /// The fitted kernel.
    pub fn kernel(&self) -> &K {
        self.params.kernel_ref()
    }

    /// The fitted noise standard deviation (normalised units).
    pub fn noise_std(&self) -> f64 {
        self.params.noise_std()
    }

    /// The optimiser's report, when the hyper-parameters were optimised.
    pub fn optimizer_report(&self) -> Option<&OptimizerReport> {
        self.report.as_ref()
    }

    /// Relative jitter the final Cholesky needed (0 when none).
    pub fn jitter(&self) -> f64 {
        self.chol.jitter()
    }

    /// Output means and standard deviations used for normalisation.
    pub fn normalisation(&self) -> (&[f64], &[f64]) {
        (&self.y_mean, &self.y_std)
    }

    /// Number of training samples.
    pub fn n_train(&self) -> usize {
        self.x.nrows()
    }

    /// Input dimension.
    pub fn input_dim(&self) -> usize {
        self.x.ncols()
    }

    /// Number of outputs.
    pub fn output_dim(&self) -> usize {
        self.y_mean.len()
    }
}

fn optimise<K: Kernel>(
    params: &GpRegressionValidParams<K>,
    ip: &InnerProducts,
    y: &Mat<f64>,
) -> Result<(K, f64, OptimizerReport), GpError> {
    let mut theta0 = params.kernel_ref().log_params();
    if params.optimize_noise() {
        theta0.push(params.noise_std().ln());
    }
    let mut problem = NegLml {
        kernel: params.kernel(),
        log_noise: params.noise_std().ln(),
        optimize_noise: params.optimize_noise(),
        ip,
        y,
        jitter: params.jitter(),
        bounds: params.log_bounds(),
        best: None,
    };
    let settings = LbfgsSettings {
        max_iters: params.max_iters() as usize,
        grad_tol: params.grad_tol(),
        ..LbfgsSettings::default()
    };
    let mut initial_lml = None;
    let result = minimize(
        |t: &[f64]| {
            let r = problem.eval(t);
            if initial_lml.is_none() {
                initial_lml = problem.best.as_ref().map(|b| b.1);
            }
            r
        },
        &theta0,
        &settings,
    )
    .map_err(|e| GpError::Optimizer(format!("at the initial hyper-parameters: {e}")))?;
    let initial_lml = initial_lml.unwrap_or(f64::NAN);
    let (theta, lml) = problem.best.clone().unwrap_or((theta0, initial_lml));
    let (kernel, ln) = problem.split(&theta)?;
    Ok((
        kernel,
        ln.exp(),
        OptimizerReport {
            method: "L-BFGS (spair gp::lbfgs, m = 10, backtracking Armijo line search)".into(),
            iterations: result.iterations as u64,
            evaluations: result.evaluations as u64,
            initial_lml,
            final_lml: lml,
            termination: result.termination.to_string(),
        },
    ))
}
