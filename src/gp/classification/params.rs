//! Checked hyper-parameters of [`super::GpClassifier`], as linfa's
//! `ParamGuard`: [`GpClassifierParams`] is the builder,
//! [`GpClassifierParams::check`] returns the validated
//! [`GpClassifierValidParams`] (private values, getters), and only validated
//! parameters reach the fit.

use super::super::cholesky::JitterPolicy;
use super::super::kernel::{Kernel, Linear};
use super::super::GpError;
use serde::{Deserialize, Serialize};

/// The values (shared by the builder and the validated type).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(bound = "K: Kernel")]
struct Values<K> {
    /// Covariance function of the latent function.
    kernel: K,
    /// Probability above which [`super::GpClassifier::classify`] answers `true`.
    threshold: f64,
    /// Maximum Newton iterations.
    max_iters: usize,
    /// Convergence tolerance on the change of `Ψ(f)`.
    tol: f64,
    /// Jitter policy of the Cholesky factorisations.
    jitter: JitterPolicy,
}

/// Hyper-parameters of [`super::GpClassifier`], unchecked: defaults and
/// setters, then [`GpClassifierParams::check`] (or
/// [`GpClassifierParams::fit`], which checks).
///
/// Defaults: decision threshold 0.78 on the predicted probability (Del
/// Duchetto et al. 2018), at most 100 Newton iterations, tolerance 1e-9 on
/// the relative change of `Ψ(f)`, the [`JitterPolicy`] default; the default
/// kernel is [`Linear`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent, bound = "K: Kernel")]
pub struct GpClassifierParams<K>(Values<K>);

/// Validated hyper-parameters (from [`GpClassifierParams::check`];
/// deserialising one checks it too).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    try_from = "GpClassifierParams<K>",
    into = "GpClassifierParams<K>",
    bound = "K: Kernel"
)]
pub struct GpClassifierValidParams<K>(Values<K>);

impl<K: Kernel> From<GpClassifierValidParams<K>> for GpClassifierParams<K> {
    /// Back to a builder, to change a value and check again.
    fn from(p: GpClassifierValidParams<K>) -> Self {
        Self(p.0)
    }
}

impl<K: Kernel> TryFrom<GpClassifierParams<K>> for GpClassifierValidParams<K> {
    type Error = GpError;
    fn try_from(p: GpClassifierParams<K>) -> Result<Self, GpError> {
        p.check()
    }
}

impl Default for GpClassifierParams<Linear> {
    fn default() -> Self {
        Self::new(Linear::default())
    }
}

impl<K: Kernel> GpClassifierParams<K> {
    /// Defaults around `kernel` (see the type's docs).
    pub fn new(kernel: K) -> Self {
        Self(Values {
            kernel,
            threshold: 0.78,
            max_iters: 100,
            tol: 1e-9,
            jitter: JitterPolicy::default(),
        })
    }

    setter!(kernel, K, "Set the kernel.");
    setter!(
        threshold,
        f64,
        "Set the decision threshold on the predicted probability."
    );
    setter!(
        max_iters,
        usize,
        "Set the maximum number of Newton iterations."
    );
    setter!(tol, f64, "Set the Newton tolerance.");
    setter!(jitter, JitterPolicy, "Set the jitter policy.");

    /// Validate every value: the validated parameters, or the first bad
    /// value, named.
    pub fn check(self) -> Result<GpClassifierValidParams<K>, GpError> {
        let v = &self.0;
        v.kernel.validate()?;
        let bad = |name, value, reason| {
            Err(GpError::InvalidParam {
                name,
                value,
                reason,
            })
        };
        if !(v.threshold > 0.0 && v.threshold < 1.0) {
            return bad("threshold", v.threshold, "must be in (0, 1)");
        }
        if v.max_iters == 0 {
            return bad("max_iters", 0.0, "must be >= 1");
        }
        if !(v.tol.is_finite() && v.tol > 0.0) {
            return bad("tol", v.tol, "must be finite and > 0");
        }
        v.jitter.check()?;
        Ok(GpClassifierValidParams(self.0))
    }
}

impl<K: Kernel> GpClassifierValidParams<K> {
    getter!(kernel, K, "GpClassifierParams");
    getter!(threshold, f64, "GpClassifierParams");
    getter!(max_iters, usize, "GpClassifierParams");
    getter!(tol, f64, "GpClassifierParams");
    getter!(jitter, JitterPolicy, "GpClassifierParams");

    /// The kernel, borrowed.
    pub(crate) fn kernel_ref(&self) -> &K {
        &self.0.kernel
    }
}
