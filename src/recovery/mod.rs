//! Recovery behaviours, each one implementation of
//! [`RecoveryPolicy`](crate::anomaly::RecoveryPolicy):
//!
//! * [`reverse`] — reverse execution for accidental anomalies (IMP book §6.3):
//!   go back to an earlier primitive chosen by a Dirichlet–multinomial policy
//!   learned from successful human choices (Eq. 6.3), and retry; escalate after
//!   two failed reversals.
//! * [`human`] — human interaction for persistent anomalies (§6.4): ask for a
//!   demonstration, learn a new primitive and goal (Eq. 6.5), add it as an
//!   exploring branch of the task graph and take that branch when the fault
//!   recurs.
//!
//! A policy states what it needs of a world as a trait bound ([`Reversible`],
//! [`Teachable`], both on [`TaskProgress`]), so the same policy drives every
//! world that offers it.

pub mod human;
// Needs `sim::scitos` until the navigation recovery is generic over a capability trait.
#[cfg(feature = "sim")]
pub mod nav_gp;
pub mod reverse;

pub use human::{HumanInteraction, Teachable};
pub use reverse::{ReverseExecution, ReverseTable, Reversible};

use crate::anomaly::{Detector, World};

/// A world whose task is a sequence of behaviours.
pub trait TaskProgress: World {
    /// Position of the current behaviour in the task: it advances as the task
    /// does, drops on a reversal, and stays while a branch replaces the current
    /// behaviour.
    fn task_position(&self) -> usize;
}

/// How a retried stretch of the task went, as watched by the detector.
#[derive(Debug, Clone, PartialEq)]
pub enum Retry {
    /// The world got past the faulty primitive without a new alarm.
    Passed,
    /// The detector raised a new alarm during the retry (in this skill, at this time).
    Alarm {
        /// Skill of the new alarm.
        skill: String,
        /// Its time, s.
        time: f64,
    },
    /// The retry took longer than allowed.
    Timeout,
    /// The task ended during the retry (success as the world reports it).
    Ended {
        /// The world's verdict.
        succeeded: bool,
    },
}

/// Step `world` feeding `detector` until `past(world)` holds (the faulty part
/// is behind) and the detector's [`Detector::settle_steps`] more samples have
/// passed without a verdict on it, a new alarm is raised, or the world ends.
/// At most `max_steps` (settling included).
pub fn watch_retry<W: World + ?Sized>(
    world: &mut W,
    detector: &mut dyn Detector,
    max_steps: usize,
    past: impl Fn(&W) -> bool,
) -> Retry {
    detector.reset();
    let mut settle: Option<usize> = None;
    for _ in 0..max_steps {
        if settle.is_none() && past(world) {
            settle = Some(detector.settle_steps());
        }
        match settle.as_mut() {
            Some(0) => return Retry::Passed,
            Some(left) => *left -= 1,
            None => {}
        }
        match world.step() {
            None => {
                return Retry::Ended {
                    succeeded: world.succeeded(),
                }
            }
            Some(s) => {
                if let Some(a) = detector.observe(s.as_observation()) {
                    return Retry::Alarm {
                        skill: a.skill,
                        time: a.time,
                    };
                }
            }
        }
    }
    Retry::Timeout
}

impl Retry {
    /// Whether the retry got the task going again.
    pub fn ok(&self) -> bool {
        matches!(self, Retry::Passed | Retry::Ended { succeeded: true })
    }

    /// A few words on how it went, for the attempt's record.
    pub fn describe(&self) -> String {
        match self {
            Retry::Passed => "passed".into(),
            Retry::Alarm { skill, time } => format!("new alarm in {skill} at {time:.2} s"),
            Retry::Timeout => "timed out".into(),
            Retry::Ended { succeeded } => format!("task ended (success: {succeeded})"),
        }
    }
}
