//! Checked hyper-parameters of [`super::GpRegression`], as linfa's
//! `ParamGuard`: [`GpRegressionParams`] is the builder,
//! [`GpRegressionParams::check`] returns the validated
//! [`GpRegressionValidParams`] (private values, getters), and only validated
//! parameters reach the fit.

use super::super::cholesky::JitterPolicy;
use super::super::kernel::{Kernel, SquaredExponential};
use super::super::GpError;
use serde::{Deserialize, Serialize};

/// The values (shared by the builder and the validated type).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(bound = "K: Kernel")]
struct Values<K> {
    /// Covariance function; its hyper-parameters are the starting point of
    /// the optimiser (or the final values when `optimize` is off).
    kernel: K,
    /// Observation noise standard deviation σ_n, in normalised output units
    /// when `normalize_y` is set.
    noise_std: f64,
    /// Maximise the log marginal likelihood over the hyper-parameters.
    optimize: bool,
    /// Include `log σ_n` in the optimisation.
    optimize_noise: bool,
    /// Maximum L-BFGS iterations.
    max_iters: u64,
    /// L-BFGS stopping tolerance on the gradient norm.
    grad_tol: f64,
    /// Normalise every output to zero mean and unit variance.
    normalize_y: bool,
    /// Jitter policy of the Cholesky factorisations.
    jitter: JitterPolicy,
    /// Normalised predictive-variance threshold above which a prediction is
    /// not trusted.
    variance_threshold: f64,
    /// Box (on every log hyper-parameter) outside which the optimiser is
    /// penalised.
    log_bounds: (f64, f64),
}

/// Hyper-parameters of [`super::GpRegression`], unchecked: defaults and
/// setters, then [`GpRegressionParams::check`] (or
/// [`GpRegressionParams::fit`], which checks).
///
/// Defaults: σ_n = 0.1, kernel and noise optimised by L-BFGS for at most 100
/// iterations (gradient tolerance 1e-5), outputs normalised, the
/// [`JitterPolicy`] default, τ = 0.03 (Del Duchetto et al. 2018), log box
/// `[ln 1e-5, ln 1e5]` (scikit-learn's bounds).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent, bound = "K: Kernel")]
pub struct GpRegressionParams<K>(Values<K>);

/// Validated hyper-parameters (from [`GpRegressionParams::check`];
/// deserialising one checks it too).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    try_from = "GpRegressionParams<K>",
    into = "GpRegressionParams<K>",
    bound = "K: Kernel"
)]
pub struct GpRegressionValidParams<K>(Values<K>);

impl<K: Kernel> From<GpRegressionValidParams<K>> for GpRegressionParams<K> {
    /// Back to a builder, to change a value and check again.
    fn from(p: GpRegressionValidParams<K>) -> Self {
        Self(p.0)
    }
}

impl<K: Kernel> TryFrom<GpRegressionParams<K>> for GpRegressionValidParams<K> {
    type Error = GpError;
    fn try_from(p: GpRegressionParams<K>) -> Result<Self, GpError> {
        p.check()
    }
}

impl<K: Kernel> GpRegressionParams<K> {
    /// Defaults around `kernel` (see the type's docs).
    pub fn new(kernel: K) -> Self {
        Self(Values {
            kernel,
            noise_std: 0.1,
            optimize: true,
            optimize_noise: true,
            max_iters: 100,
            grad_tol: 1e-5,
            normalize_y: true,
            jitter: JitterPolicy::default(),
            variance_threshold: 0.03,
            log_bounds: (1e-5f64.ln(), 1e5f64.ln()),
        })
    }

    setter!(
        kernel,
        K,
        "Set the kernel (and so the optimiser's starting point)."
    );
    setter!(noise_std, f64, "Set σ_n.");
    setter!(
        optimize,
        bool,
        "Switch hyper-parameter optimisation on or off."
    );
    setter!(optimize_noise, bool, "Optimise σ_n too (or keep it fixed).");
    setter!(max_iters, u64, "Maximum optimiser iterations.");
    setter!(grad_tol, f64, "Gradient-norm tolerance of the optimiser.");
    setter!(normalize_y, bool, "Output normalisation on or off.");
    setter!(jitter, JitterPolicy, "Cholesky jitter policy.");
    setter!(variance_threshold, f64, "Variance threshold τ.");

    /// Optimiser box on the log hyper-parameters.
    pub fn log_bounds(mut self, lo: f64, hi: f64) -> Self {
        self.0.log_bounds = (lo, hi);
        self
    }

    /// Validate every value: the validated parameters, or the first bad
    /// value, named.
    pub fn check(self) -> Result<GpRegressionValidParams<K>, GpError> {
        let v = &self.0;
        v.kernel.validate()?;
        let bad = |name, value, reason| {
            Err(GpError::InvalidParam {
                name,
                value,
                reason,
            })
        };
        if !(v.noise_std.is_finite() && v.noise_std > 0.0) {
            return bad(
                "noise_std",
                v.noise_std,
                "must be finite and > 0 (use a small value such as 1e-6 for noiseless data)",
            );
        }
        if !(v.grad_tol.is_finite() && v.grad_tol >= 0.0) {
            return bad("grad_tol", v.grad_tol, "must be finite and >= 0");
        }
        if !(v.variance_threshold.is_finite() && v.variance_threshold > 0.0) {
            return bad(
                "variance_threshold",
                v.variance_threshold,
                "must be finite and > 0",
            );
        }
        let (lo, hi) = v.log_bounds;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return bad("log_bounds", lo, "need finite lo < hi");
        }
        v.jitter.check()?;
        Ok(GpRegressionValidParams(self.0))
    }
}

impl GpRegressionParams<SquaredExponential> {
    /// Defaults with a squared-exponential kernel (ℓ = 1, σ_f = 1).
    pub fn squared_exponential() -> Self {
        Self::new(SquaredExponential::default())
    }

    /// Initial (or fixed) length-scale ℓ of the squared-exponential kernel.
    pub fn length_scale(mut self, l: f64) -> Self {
        self.0.kernel.length_scale = l;
        self
    }

    /// Initial (or fixed) signal standard deviation σ_f.
    pub fn signal_std(mut self, s: f64) -> Self {
        self.0.kernel.signal_std = s;
        self
    }
}

impl<K: Kernel> GpRegressionValidParams<K> {
    getter!(kernel, K, "GpRegressionParams");
    getter!(noise_std, f64, "GpRegressionParams");
    getter!(optimize, bool, "GpRegressionParams");
    getter!(optimize_noise, bool, "GpRegressionParams");
    getter!(max_iters, u64, "GpRegressionParams");
    getter!(grad_tol, f64, "GpRegressionParams");
    getter!(normalize_y, bool, "GpRegressionParams");
    getter!(jitter, JitterPolicy, "GpRegressionParams");
    getter!(variance_threshold, f64, "GpRegressionParams");
    getter!(log_bounds, (f64, f64), "GpRegressionParams");

    /// The kernel, borrowed (the fit and the predictions read it often).
    pub(crate) fn kernel_ref(&self) -> &K {
        &self.0.kernel
    }

    /// The same parameters with the fitted kernel and noise (valid: both come
    /// from a successful fit).
    pub(crate) fn with_fitted(&self, kernel: K, noise_std: f64) -> Self {
        let mut v = self.0.clone();
        v.kernel = kernel;
        v.noise_std = noise_std;
        Self(v)
    }
}
