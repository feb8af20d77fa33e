//! The sticky HDP-VAR-HMM (Fox, Sudderth, Jordan, Willsky 2011) and its
//! weak-limit blocked Gibbs sampler: the segmenter that turns demonstrations into
//! movement primitives, and the likelihood model behind the monitors.
//!
//! Layout, following pyhsmm's separation of models, distributions and state
//! sequences:
//! - [`design`]: VAR(r) targets and regressors of a sequence;
//! - [`mniw`]: the matrix-normal inverse-Wishart prior of a state's dynamics;
//! - [`hdp`]: the sticky HDP prior of the transitions and its auxiliary variables;
//! - [`messages`]: log-space backward messages, forward sampling, Viterbi;
//! - [`dwell`]: the same on a minimum-dwell expanded state space;
//! - [`sampler`]: the Gibbs sweep and parallel chains;
//! - [`model`]: the fitted model and its file format;
//! - [`metrics`]: Hungarian-matched accuracy, NMI, boundary F1;
//! - [`random`]: underflow-safe Gamma/Dirichlet/Beta draws.
//!
//! Small per-state matrices (d, p ≲ 20) use nalgebra's fixed-cost dense routines;
//! faer is used where matrices are large (the GP module).

pub mod design;
pub mod dwell;
pub mod hdp;
pub mod messages;
pub mod metrics;
pub mod mniw;
pub mod model;
pub mod params;
pub mod random;
pub mod sampler;
pub mod synthetic;

pub use design::Design;
pub use model::{HdpVarHmm, SegmentationModel};
pub use params::{HdpVarHmmParams, ParamError};
pub use sampler::{fit, FitResult};

/// Errors of the HMM module.
#[derive(Debug, thiserror::Error)]
pub enum HmmError {
    /// Invalid hyper-parameter.
    #[error(transparent)]
    Param(ParamError),
    /// Data the model cannot use (dimensions, too short, constant columns).
    #[error("data: {0}")]
    Data(String),
    /// A numerical failure (matrix not positive definite even with jitter, ...).
    #[error("numerics: {0}")]
    Numerics(String),
}
