//! The shared anomaly interface: every detector, diagnoser and recovery policy of
//! spair — manipulation or navigation — speaks these types.
//!
//! - An [`Anomaly`] says when, in which skill, how strongly (score against
//!   threshold) and on which window of observations a detector fired.
//! - A [`Detector`] consumes observations one at a time and may raise one.
//!
//! (Diagnoses, recovery policies and the supervisor loop build on these; see the
//! architecture notes. This module starts with the detection half, which the
//! introspection monitor implements.)

use serde::{Deserialize, Serialize};

/// An anomaly raised by a detector.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Anomaly {
    /// Time of the observation that triggered it (s).
    pub time: f64,
    /// Skill (primitive, task-graph edge, topological edge) running at that time.
    pub skill: String,
    /// Time since the skill started (s).
    pub skill_time: f64,
    /// The detector's score (e.g. cumulative log-likelihood).
    pub score: f64,
    /// The threshold it fell below (or rose above).
    pub threshold: f64,
    /// `score − threshold` (negative: how far past the threshold).
    pub margin: f64,
    /// Names of the observation channels in `window`.
    pub columns: Vec<String>,
    /// The most recent observations (oldest first), for the diagnoser.
    pub window: Vec<Vec<f64>>,
}

/// One observation: a time stamp, the skill it belongs to, and the channel values.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    /// Time (s).
    pub time: f64,
    /// Skill label.
    pub skill: &'a str,
    /// Channel values, in the detector's column order.
    pub values: &'a [f64],
}

/// An online detector: fed one observation at a time.
pub trait Detector {
    /// Consume one observation; return an anomaly if one is detected now.
    fn observe(&mut self, obs: Observation<'_>) -> Option<Anomaly>;
    /// Forget the current run (a new execution starts).
    fn reset(&mut self);
}
