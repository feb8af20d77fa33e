//! Gaussian processes after Rasmussen & Williams, *Gaussian Processes for Machine
//! Learning* (MIT Press, 2006; "GPML" below).
//!
//! * [`kernel`] — covariance functions ([`Linear`], [`SquaredExponential`]) with
//!   gradients with respect to their log hyper-parameters.
//! * [`cholesky`] — faer Cholesky factorisation with a documented jitter policy.
//! * [`regression`] — multi-output GP regression (GPML Alg. 2.1), log marginal
//!   likelihood (Eq. 2.30) and its gradient (Eq. 5.9), hyper-parameters by
//!   maximising the marginal likelihood ([`lbfgs`], a small L-BFGS of our own).
//! * [`sparse`] — sparse GP regression with inducing inputs, the collapsed
//!   variational bound of Titsias (2009), O(n m²) per evaluation.
//! * [`classification`] — binary GP classification with the Laplace approximation
//!   (GPML Alg. 3.1 and 3.2).
//!
//! These are the learners of the navigation recovery of Del Duchetto, Kucukyilmaz,
//! Iocchi & Hanheide (RA-L 2018): a regressor maps a stack of virtual laser scans to
//! a velocity command `(v, ω)` and its predictive variance decides whether the robot
//! may act on its own (`τ = 0.03` on normalised outputs); a classifier decides
//! whether a recovery is needed at all (probability threshold 0.78).
//!
//! # Threads
//! Gram matrices, gradient contractions and faer's factorisations run on the
//! global rayon pool. On an oversubscribed machine (more runnable threads than
//! cores) that costs more than it gains: on the shared 2-core development machine,
//! a 500 × 600-D fit with hyper-parameter optimisation took 1.7 s with 2 rayon
//! threads and 0.39 s with `RAYON_NUM_THREADS=1`. Set it, or call
//! `faer::set_global_parallelism(faer::Par::Seq)`, when cores are shared.
//!
//! Inputs are given as rows (`&[R]` with `R: AsRef<[f64]>`, one sample per row);
//! internally they are held in column-major [`faer::Mat`]s.

/// A builder setter `fn $name(self, v) -> Self` on a checked-parameters
/// builder holding its values in `.0` (the generic builders of this module;
/// [`crate::checked_params!`] writes the non-generic ones).
macro_rules! setter {
    ($name:ident, $ty:ty, $doc:literal) => {
        #[doc = $doc]
        pub fn $name(mut self, v: $ty) -> Self {
            self.0.$name = v;
            self
        }
    };
}

/// A getter on validated parameters holding their values in `.0`.
macro_rules! getter {
    ($name:ident, $ty:ty, $builder:literal) => {
        #[doc = concat!("The value of `", stringify!($name), "` (see [`", $builder, "`]).")]
        pub fn $name(&self) -> $ty {
            self.0.$name.clone()
        }
    };
}

pub mod cholesky;
pub mod classification;
pub mod kernel;
pub mod lbfgs;
pub mod regression;
pub mod sparse;

pub use cholesky::{Cholesky, CholeskyError, JitterPolicy};
pub use classification::{GpClassifier, GpClassifierParams, GpClassifierValidParams};
pub use kernel::{Kernel, Linear, SquaredExponential};
pub use regression::{
    GpRegression, GpRegressionParams, GpRegressionValidParams, OptimizerReport, Prediction,
};
pub use sparse::{SparseGp, SparseGpParams, SparseGpValidParams};

use faer::Mat;

/// Errors of the Gaussian-process module.
#[derive(Debug, thiserror::Error)]
pub enum GpError {
    /// A hyper-parameter is out of its valid range (checked by the builders).
    #[error("invalid hyper-parameter `{name}` = {value}: {reason}")]
    InvalidParam {
        /// Name of the parameter.
        name: &'static str,
        /// Offending value.
        value: f64,
        /// What the valid range is.
        reason: &'static str,
    },
    /// The training or test data are unusable (empty, ragged, non-finite, ...).
    #[error("invalid data: {0}")]
    InvalidData(String),
    /// A matrix could not be factorised even with the maximum jitter.
    #[error(transparent)]
    Cholesky(#[from] CholeskyError),
    /// The hyper-parameter optimiser failed before finding any usable point.
    #[error("hyper-parameter optimisation failed: {0}")]
    Optimizer(String),
    /// A model (e.g. read from a file) is internally inconsistent.
    #[error("inconsistent model: {0}")]
    InconsistentModel(String),
}

/// Copy rows into an `n × d` matrix, checking that all rows have the same non-zero
/// length (`expected_dim`, if given) and hold finite values.
pub(crate) fn rows_to_mat<R: AsRef<[f64]>>(
    rows: &[R],
    expected_dim: Option<usize>,
    what: &str,
) -> Result<Mat<f64>, GpError> {
    let n = rows.len();
    if n == 0 {
        return Err(GpError::InvalidData(format!("{what}: no sample")));
    }
    let d = rows[0].as_ref().len();
    if d == 0 {
        return Err(GpError::InvalidData(format!(
            "{what}: samples have no feature"
        )));
    }
    if let Some(e) = expected_dim {
        if d != e {
            return Err(GpError::InvalidData(format!(
                "{what}: samples have {d} features, the model expects {e}"
            )));
        }
    }
    for (i, r) in rows.iter().enumerate() {
        let r = r.as_ref();
        if r.len() != d {
            return Err(GpError::InvalidData(format!(
                "{what}: row {i} has {} values, row 0 has {d}",
                r.len()
            )));
        }
        if let Some(j) = r.iter().position(|v| !v.is_finite()) {
            return Err(GpError::InvalidData(format!(
                "{what}: row {i} column {j} is not finite ({})",
                r[j]
            )));
        }
    }
    Ok(Mat::from_fn(n, d, |i, j| rows[i].as_ref()[j]))
}

/// Row-major copy of a matrix (for serialisation).
pub(crate) fn mat_to_rows(m: &Mat<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// Logistic sigmoid `1 / (1 + e^{-z})`, evaluated without overflow.
pub(crate) fn sigmoid(z: f64) -> f64 {
    if z >= 0.0 {
        1.0 / (1.0 + (-z).exp())
    } else {
        let e = z.exp();
        e / (1.0 + e)
    }
}
