//! The values that flow through the interface: observations, anomalies,
//! diagnoses, recovery attempts and their outcomes.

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
    /// Who raised it.
    #[serde(default)]
    pub source: AnomalySource,
}

/// Who raised an anomaly.
impl Anomaly {
    /// A failure a person reported (no detector score): at `time` in `skill`,
    /// `skill_time` s into it, with the samples in `window`.
    pub fn noticed_by_human(
        time: f64,
        skill: String,
        skill_time: f64,
        window: Vec<Vec<f64>>,
    ) -> Self {
        Self {
            time,
            skill,
            skill_time,
            score: 0.0,
            threshold: 0.0,
            margin: 0.0,
            columns: Vec::new(),
            window,
            source: AnomalySource::Human,
        }
    }
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AnomalySource {
    /// The robot's own detector.
    #[default]
    Detector,
    /// A human who noticed a failure the detector missed.
    Human,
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

impl Observation<'_> {
    /// An owned copy.
    pub fn to_sample(&self) -> Sample {
        Sample {
            time: self.time,
            skill: self.skill.to_string(),
            values: self.values.to_vec(),
        }
    }
}

/// An owned observation, as a [`World`](super::World) produces it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Time (s).
    pub time: f64,
    /// Skill label (primitive, task-graph edge, topological edge).
    pub skill: String,
    /// Channel values.
    pub values: Vec<f64>,
}

impl Sample {
    /// Borrow as an [`Observation`].
    pub fn as_observation(&self) -> Observation<'_> {
        Observation {
            time: self.time,
            skill: &self.skill,
            values: &self.values,
        }
    }
}

/// Whether an anomaly goes away by itself once the robot retries (a push, a
/// slip) or stays until the robot changes its motion (a wall in the path).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Nature {
    /// Retrying (reverse execution) is expected to work.
    Accidental,
    /// The cause stays; the motion must change (human interaction).
    Persistent,
}

/// What a diagnoser says about an anomaly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Diagnosis {
    /// The anomaly type (`"unknown"` when no known type explains it).
    pub label: String,
    /// Probability of `label` (calibrated where the diagnoser can calibrate).
    pub confidence: f64,
    /// Accidental or persistent.
    pub nature: Nature,
}

impl Diagnosis {
    /// The label used for types no model explains.
    pub const UNKNOWN: &'static str = "unknown";

    /// A diagnosis with the given label, confidence and nature.
    pub fn new(label: impl Into<String>, confidence: f64, nature: Nature) -> Self {
        Self {
            label: label.into(),
            confidence,
            nature,
        }
    }

    /// Is the type unknown?
    pub fn is_unknown(&self) -> bool {
        self.label == Self::UNKNOWN
    }
}

/// The result of one [`RecoveryPolicy::recover`](super::RecoveryPolicy::recover) call.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "result", rename_all = "snake_case")]
pub enum Attempt {
    /// The world is back on its task.
    Resolved {
        /// What the policy did (e.g. `"reverse to pre_pick"`).
        action: String,
    },
    /// The policy acted but the anomaly persists; the supervisor may call it again.
    Failed {
        /// What the policy did.
        action: String,
    },
    /// The policy hands over (e.g. two failed reversals, GP variance too high).
    Escalate {
        /// Why.
        reason: String,
    },
}

impl Attempt {
    /// Did the attempt resolve the anomaly?
    pub fn resolved(&self) -> bool {
        matches!(self, Attempt::Resolved { .. })
    }
}

/// How an episode ended, given to every policy's `learn`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// The anomaly.
    pub anomaly: Anomaly,
    /// Its diagnosis.
    pub diagnosis: Diagnosis,
    /// Every attempt, in order, with the name of the policy that made it.
    pub attempts: Vec<(String, Attempt)>,
    /// Whether the anomaly was finally resolved.
    pub resolved: bool,
    /// Alarms the detector raised while the policies were retrying
    /// (`(time, skill)`): each failed a retry; one may be a new anomaly that
    /// started during the recovery.
    #[serde(default)]
    pub retry_alarms: Vec<(f64, String)>,
    /// Behaviours whose introspection model a policy asked to relearn while
    /// handling this anomaly ([`Detector::request_retraining`](super::Detector::request_retraining)).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub retrain: Vec<String>,
}

impl Outcome {
    /// The name of the policy whose attempt resolved the anomaly, if any.
    pub fn resolved_by(&self) -> Option<&str> {
        self.attempts
            .iter()
            .find(|(_, a)| a.resolved())
            .map(|(p, _)| p.as_str())
    }

    /// Number of attempts by policy `name`.
    pub fn attempts_by(&self, name: &str) -> usize {
        self.attempts.iter().filter(|(p, _)| p == name).count()
    }
}
