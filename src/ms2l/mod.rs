//! MS2L — self-supervised navigation from an imperfect sensor policy ("Indoor
//! Multi-Sensory Self-Supervised Autonomous Mobile Robotic Navigation").
//!
//! DAgger (Ross, Gordon & Bagnell 2011) in which the human labels only the first
//! (pre-training) iteration; afterwards a rule-based **sensor policy** labels
//! what the robot sees, and a learned **recording policy** decides which
//! observations are worth learning from:
//!
//! ```text
//! iteration 1: human drives, every observation x gets (π_human(x), π_sensor(x))
//!              ─► train π_p (Eq. 2) ─► train π_r on ε = [e > τ] (Eqs. 3–4)
//! iteration k: π_p drives with v scaled by (1 − π_r(x)); x is recorded with the
//!              label π_sensor(x) only if π_r(x) > β ─► aggregate ─► retrain π_p, π_r
//! ```
//!
//! * [`sensor_policy`] — Algorithm 1 (depth image left/middle/right, ultrasonic
//!   fall-back);
//! * [`human`] — the privileged human policy (knows the map) with human-like
//!   reaction delay and noise;
//! * [`features`] — the observation as the networks' input vector;
//! * [`net`] — π_p (navigation, a candle-nn MLP, Eq. 2) and π_r (recording,
//!   a classifier on π_p's last hidden layer, BCE);
//! * [`dagger`] — samples, the error metric (Eq. 3), its label (Eq. 4), the
//!   recording rule, dataset aggregation;
//! * [`episode`] — running a policy in a world (distance and time before the
//!   first collision, loop detection, recording);
//! * [`experiment`] — the paper's experiments (Tables I–III, Fig. 10) into a
//!   report;
//! * [`report`] — the result types (`report.json`);
//! * [`plot`] — SVG histograms and the path of a test run on the map.

pub mod dagger;
pub mod episode;
pub mod experiment;
pub mod features;
pub mod human;
pub mod net;
pub mod plot;
pub mod report;
pub mod sensor_policy;

pub use dagger::{Dataset, LabelSource, Sample};
pub use experiment::{run_experiment, Ms2lParams, Report};
pub use sensor_policy::{SensorPolicy, SensorPolicyParams};

use serde::{Deserialize, Serialize};

/// Errors of the MS2L learning pipeline.
#[derive(Debug, thiserror::Error)]
pub enum Ms2lError {
    /// An invalid hyper-parameter.
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParam {
        /// Parameter name.
        name: &'static str,
        /// Offending value.
        value: f64,
        /// Valid range.
        reason: &'static str,
    },
    /// The neural-network backend failed.
    #[error("neural network: {0}")]
    Net(#[from] candle_core::Error),
    /// The world failed.
    #[error(transparent)]
    Sim(#[from] crate::sim::ms2l::Ms2lSimError),
    /// Nothing to train on.
    #[error("empty training set for {0}")]
    EmptyData(&'static str),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
}

pub(crate) fn invalid(name: &'static str, value: f64, reason: &'static str) -> Ms2lError {
    Ms2lError::InvalidParam {
        name,
        value,
        reason,
    }
}

/// A velocity command `(v, ω)`, m/s and rad/s.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Command {
    /// Linear velocity, m/s.
    pub v: f64,
    /// Angular velocity, rad/s.
    pub w: f64,
}

/// Speed limits used to normalise commands (the Create's velocity box).
pub const V_MAX: f64 = 0.5;
/// Angular speed limit, rad/s.
pub const W_MAX: f64 = 4.5;

impl Command {
    /// A command.
    pub fn new(v: f64, w: f64) -> Self {
        Self { v, w }
    }

    /// `(v / 0.5, ω / 4.5)`: the units in which the networks learn and the error
    /// metric is measured (both components in `[−1, 1]`).
    pub fn normalised(self) -> [f32; 2] {
        [(self.v / V_MAX) as f32, (self.w / W_MAX) as f32]
    }

    /// Inverse of [`Command::normalised`], clamped to the velocity box.
    pub fn from_normalised(n: [f32; 2]) -> Self {
        Self {
            v: (n[0] as f64 * V_MAX).clamp(-V_MAX, V_MAX),
            w: (n[1] as f64 * W_MAX).clamp(-W_MAX, W_MAX),
        }
    }
}
