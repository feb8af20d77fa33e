//! Checked hyper-parameters of [`super::SparseGp`], as linfa's `ParamGuard`:
//! [`SparseGpParams`] is the builder, [`SparseGpParams::check`] returns the
//! validated [`SparseGpValidParams`] (private values, getters), and only
//! validated parameters reach the fit.

use super::super::cholesky::JitterPolicy;
use super::super::kernel::{Kernel, SquaredExponential};
use super::super::GpError;
use serde::{Deserialize, Serialize};

/// The values (shared by the builder and the validated type).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(bound = "K: Kernel")]
struct Values<K> {
    /// Covariance function: the optimiser's starting point (or the final
    /// hyper-parameters when `optimize` is off).
    kernel: K,
    /// Noise standard deviation σ_n (normalised output units when `normalize_y`).
    noise_std: f64,
    /// Number of inducing inputs m (at most n are used).
    n_inducing: usize,
    /// Seed of the k-means++ choice of the inducing inputs.
    seed: u64,
    /// Maximise the collapsed bound over the hyper-parameters.
    optimize: bool,
    /// Include `log σ_n` in the maximisation.
    optimize_noise: bool,
    /// L-BFGS iterations.
    max_iters: u64,
    /// L-BFGS tolerance on the gradient's largest component.
    grad_tol: f64,
    /// Normalise every output to zero mean and unit variance.
    normalize_y: bool,
    /// Relative jitter always added to `K_mm` (× its mean diagonal).
    kmm_jitter: f64,
    /// Further jitter policy of the Cholesky of `K_mm` (see [`super::super::cholesky`]).
    jitter: JitterPolicy,
    /// Normalised predictive-variance threshold τ.
    variance_threshold: f64,
    /// Box on every log hyper-parameter outside which the optimiser is penalised.
    log_bounds: (f64, f64),
}

/// Hyper-parameters of the sparse GP, unchecked: defaults and setters, then
/// [`SparseGpParams::check`].
///
/// Defaults: m = 100 inducing inputs chosen by k-means++ seeding (seed 0),
/// σ_n = 0.1, hyper-parameters (kernel and noise) optimised by L-BFGS for at
/// most 100 iterations (gradient tolerance 1e-5), outputs normalised, `K_mm`
/// jitter 1e-6 × mean diagonal (GPflow's default jitter) plus the
/// [`JitterPolicy`] default, τ = 0.03 (Del Duchetto et al. 2018), log box
/// `[ln 1e-5, ln 1e5]` (scikit-learn's bounds).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent, bound = "K: Kernel")]
pub struct SparseGpParams<K>(Values<K>);

/// Validated hyper-parameters (from [`SparseGpParams::check`]; deserialising
/// one checks it too).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    try_from = "SparseGpParams<K>",
    into = "SparseGpParams<K>",
    bound = "K: Kernel"
)]
pub struct SparseGpValidParams<K>(Values<K>);

impl<K: Kernel> From<SparseGpValidParams<K>> for SparseGpParams<K> {
    /// Back to a builder, to change a value and check again.
    fn from(p: SparseGpValidParams<K>) -> Self {
        Self(p.0)
    }
}

impl<K: Kernel> TryFrom<SparseGpParams<K>> for SparseGpValidParams<K> {
    type Error = GpError;
    fn try_from(p: SparseGpParams<K>) -> Result<Self, GpError> {
        p.check()
    }
}

impl<K: Kernel> SparseGpParams<K> {
    /// Defaults around `kernel` (see the type's docs).
    pub fn new(kernel: K) -> Self {
        Self(Values {
            kernel,
            noise_std: 0.1,
            n_inducing: 100,
            seed: 0,
            optimize: true,
            optimize_noise: true,
            max_iters: 100,
            grad_tol: 1e-5,
            normalize_y: true,
            kmm_jitter: 1e-6,
            jitter: JitterPolicy::default(),
            variance_threshold: 0.03,
            log_bounds: (1e-5f64.ln(), 1e5f64.ln()),
        })
    }

    setter!(
        kernel,
        K,
        "Set the kernel (the optimiser's starting point)."
    );
    setter!(noise_std, f64, "Set σ_n.");
    setter!(n_inducing, usize, "Set the number of inducing inputs m.");
    setter!(seed, u64, "Set the seed of the inducing-input choice.");
    setter!(optimize, bool, "Optimise the hyper-parameters or not.");
    setter!(optimize_noise, bool, "Optimise σ_n too (or keep it fixed).");
    setter!(max_iters, u64, "Set the L-BFGS iterations.");
    setter!(grad_tol, f64, "Set the L-BFGS gradient tolerance.");
    setter!(normalize_y, bool, "Normalise the outputs or not.");
    setter!(
        kmm_jitter,
        f64,
        "Set the relative jitter always added to K_mm."
    );
    setter!(
        jitter,
        JitterPolicy,
        "Set the Cholesky jitter policy of K_mm."
    );
    setter!(variance_threshold, f64, "Set τ.");

    /// Optimiser box on the log hyper-parameters.
    pub fn log_bounds(mut self, lo: f64, hi: f64) -> Self {
        self.0.log_bounds = (lo, hi);
        self
    }

    /// Validate every value.
    pub fn check(self) -> Result<SparseGpValidParams<K>, GpError> {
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
            return bad("noise_std", v.noise_std, "must be finite and > 0");
        }
        if v.n_inducing == 0 {
            return bad("n_inducing", 0.0, "must be ≥ 1");
        }
        if !(v.grad_tol.is_finite() && v.grad_tol >= 0.0) {
            return bad("grad_tol", v.grad_tol, "must be finite and >= 0");
        }
        if !(v.kmm_jitter.is_finite() && v.kmm_jitter >= 0.0) {
            return bad("kmm_jitter", v.kmm_jitter, "must be finite and >= 0");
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
        Ok(SparseGpValidParams(self.0))
    }
}

impl SparseGpParams<SquaredExponential> {
    /// Defaults with a squared-exponential kernel (ℓ = 1, σ_f = 1).
    pub fn squared_exponential() -> Self {
        Self::new(SquaredExponential::default())
    }

    /// Initial (or fixed) length-scale ℓ.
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

impl<K: Kernel> SparseGpValidParams<K> {
    getter!(kernel, K, "SparseGpParams");
    getter!(noise_std, f64, "SparseGpParams");
    getter!(n_inducing, usize, "SparseGpParams");
    getter!(seed, u64, "SparseGpParams");
    getter!(optimize, bool, "SparseGpParams");
    getter!(optimize_noise, bool, "SparseGpParams");
    getter!(max_iters, u64, "SparseGpParams");
    getter!(grad_tol, f64, "SparseGpParams");
    getter!(normalize_y, bool, "SparseGpParams");
    getter!(kmm_jitter, f64, "SparseGpParams");
    getter!(jitter, JitterPolicy, "SparseGpParams");
    getter!(variance_threshold, f64, "SparseGpParams");
    getter!(log_bounds, (f64, f64), "SparseGpParams");

    /// The same parameters with the fitted kernel and noise (valid: both come
    /// from a successful fit).
    pub(crate) fn with_fitted(&self, kernel: K, noise_std: f64) -> Self {
        let mut v = self.0.clone();
        v.kernel = kernel;
        v.noise_std = noise_std;
        Self(v)
    }
}
