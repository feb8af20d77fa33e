//! Introspection: knowing, sample by sample, whether a skill runs nominally
//! ([`monitor`]), and naming an anomaly when it does not.
//!
//! - [`filter`]: the online forward filter (cumulative log-likelihood);
//! - [`threshold`]: the `μ − c·σ` threshold curve over skill time;
//! - [`monitor`]: training (cross-validated calibration) and the online runner.

pub mod filter;
pub mod monitor;
pub mod threshold;

pub use filter::ForwardFilter;
pub use monitor::{train, MonitorModel, MonitorParams, MonitorRunner, Run, SkillMonitor};

/// Errors of the introspection module.
#[derive(Debug, thiserror::Error)]
pub enum IntrospectError {
    /// Invalid parameters.
    #[error("invalid parameters: {0}")]
    Params(String),
    /// Unusable data.
    #[error("data: {0}")]
    Data(String),
    /// Model fitting failed.
    #[error(transparent)]
    Hmm(#[from] crate::hmm::HmmError),
}
