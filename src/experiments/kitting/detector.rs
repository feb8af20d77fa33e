//! The kitting detector: the log-likelihood monitor and the skill-outcome
//! check behind the shared [`Detector`] trait.

use super::{stage, KittingError};
use crate::anomaly::{Anomaly, Detector, Observation};
use crate::introspect::monitor::Detection;
use crate::introspect::{MonitorModel, MonitorRunner, OutcomeChecker, OutcomeModel, Run};
use crate::signal::{TimeSeries, IMP_FEATURE_NAMES};
use crate::sim::baxter::kitting::LogRow;

/// A logged run as a monitor training run (the six IMP features, the sample
/// label as the skill).
pub fn run_of_log(name: &str, log: &[LogRow]) -> Result<Run, KittingError> {
    let time: Vec<f64> = log.iter().map(|r| r.t).collect();
    let data: Vec<f64> = log.iter().flat_map(|r| r.features).collect();
    let columns = IMP_FEATURE_NAMES.iter().map(|s| s.to_string()).collect();
    Ok(Run {
        name: name.to_string(),
        series: TimeSeries::new(time, columns, data).map_err(stage("training run"))?,
        skills: log.iter().map(|r| r.label.clone()).collect(),
    })
}

/// One point of the monitor's trace.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TracePoint {
    /// Time, s.
    pub t: f64,
    /// Skill.
    pub skill: String,
    /// Cumulative log-likelihood L_t.
    pub loglik: f64,
    /// Threshold θ(t).
    pub threshold: f64,
}

/// The supervisor's detector: the log-likelihood monitor, and the skill-outcome
/// check for what the monitor cannot see (an expected event that does not
/// happen). Both see every sample; the monitor's alarm wins if both fire at
/// once. An alarm is handed on after `post` more samples have been added to
/// its window, so that the diagnoser sees the anomaly itself and not only
/// what led up to it (the robot keeps still for that long in the IMP setup;
/// here the motion goes on for `post` samples). The reported alarm time is the
/// time of the alarm, not of the hand-over. Keeps a trace of L_t and θ(t).
pub struct KittingDetector<'m> {
    runner: MonitorRunner<'m>,
    outcome: OutcomeChecker<'m>,
    pending: Option<(Anomaly, usize)>,
    /// Samples added to an alarm's window before it is handed on.
    pub post: usize,
    /// Every modelled sample's L_t and θ(t).
    pub trace: Vec<TracePoint>,
    /// Alarms raised by the outcome check.
    pub outcome_alarms: usize,
    /// Times of the last observation before each [`Detector::reset`] (where
    /// the supervisor restarted detection), so a replay can restart there too.
    pub resets: Vec<f64>,
    last_time: f64,
}

impl<'m> KittingDetector<'m> {
    /// Combine a trained monitor and outcome check.
    pub fn new(model: &'m MonitorModel, outcome: &'m OutcomeModel) -> Result<Self, KittingError> {
        Self::with_detection(model, outcome, model.params.detection())
    }

    /// As [`KittingDetector::new`], with the monitor deciding by `detection`.
    pub fn with_detection(
        model: &'m MonitorModel,
        outcome: &'m OutcomeModel,
        detection: Detection,
    ) -> Result<Self, KittingError> {
        Ok(Self {
            runner: MonitorRunner::with_detection(model, detection).map_err(stage("detector"))?,
            outcome: OutcomeChecker::new(outcome),
            pending: None,
            post: 10,
            trace: Vec::new(),
            outcome_alarms: 0,
            resets: Vec::new(),
            last_time: f64::NEG_INFINITY,
        })
    }
}

impl Detector for KittingDetector<'_> {
    fn observe(&mut self, obs: Observation<'_>) -> Option<Anomaly> {
        self.last_time = obs.time;
        let from_outcome = self.outcome.observe(obs);
        let a = self.runner.observe(obs).or_else(|| {
            self.outcome_alarms += from_outcome.is_some() as usize;
            from_outcome
        });
        if let Some(s) = self.runner.status() {
            if self.trace.last().is_none_or(|p| p.t < obs.time) {
                self.trace.push(TracePoint {
                    t: obs.time,
                    skill: obs.skill.to_string(),
                    loglik: s.loglik,
                    threshold: s.threshold,
                });
            }
        }
        if let Some((mut p, left)) = self.pending.take() {
            p.window.push(obs.values.to_vec());
            if left <= 1 {
                return Some(p);
            }
            self.pending = Some((p, left - 1));
            return None;
        }
        match a {
            Some(a) if self.post > 0 => {
                self.pending = Some((a, self.post));
                None
            }
            other => other,
        }
    }

    fn reset(&mut self) {
        self.runner.reset();
        self.outcome.reset();
        self.pending = None;
        self.resets.push(self.last_time);
    }

    /// The outcome check judges a skill's end state on the first sample of the
    /// next skill, and any alarm is held back `post` samples.
    fn settle_steps(&self) -> usize {
        self.post + 1
    }
}
