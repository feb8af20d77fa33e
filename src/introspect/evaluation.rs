//! Scoring a trained monitor on recorded runs, the run-level rule `spair
//! monitor eval` reports: a nominal run with any alarm is a false alarm; an
//! anomalous run is detected by its first alarm at or after its onset (the
//! first non-zero row of its truth column; any alarm when it has none).

use super::{Detection, IntrospectError, MonitorModel, MonitorValidParams, Run};
use crate::anomaly::Anomaly;
use serde::Serialize;
use std::path::PathBuf;

/// One alarm as the report lists it.
#[derive(Debug, Clone, Serialize)]
pub struct AlarmRecord {
    /// Time (s).
    pub time: f64,
    /// Skill it was raised in.
    pub skill: String,
    /// Time since the skill started (s).
    pub skill_time: f64,
    /// Cumulative log-likelihood.
    pub loglik: f64,
    /// The threshold it fell below.
    pub threshold: f64,
    /// Score minus threshold.
    pub margin: f64,
}

impl From<&Anomaly> for AlarmRecord {
    fn from(a: &Anomaly) -> Self {
        Self {
            time: a.time,
            skill: a.skill.clone(),
            skill_time: a.skill_time,
            loglik: a.score,
            threshold: a.threshold,
            margin: a.margin,
        }
    }
}

/// One run scored.
#[derive(Debug, Clone, Serialize)]
pub struct RunEvaluation {
    /// Run name.
    #[serde(rename = "file")]
    pub name: String,
    /// Whether it counts as anomalous.
    pub anomalous: bool,
    /// Onset of its anomaly (s), from the truth column.
    pub onset: Option<f64>,
    /// Start of every skill execution (skill, s).
    pub skill_starts: Vec<(String, f64)>,
    /// Every alarm.
    pub alarms: Vec<AlarmRecord>,
    /// Detection latency (s) of an anomalous run with an onset, detected.
    #[serde(skip)]
    pub latency: Option<f64>,
    /// Whether an anomalous run was detected.
    #[serde(skip)]
    pub detected: bool,
}

/// The report of `spair monitor eval`.
#[derive(Debug, Clone, Serialize)]
pub struct MonitorEvalReport {
    /// The spair version that wrote it.
    pub spair_version: &'static str,
    /// The model file.
    pub model: PathBuf,
    /// Its training parameters.
    pub params: MonitorValidParams,
    /// The rule scored.
    pub detection: Detection,
    /// Nominal runs.
    pub nominal_runs: usize,
    /// Of them, with at least one alarm.
    pub nominal_runs_with_alarm: usize,
    /// Anomalous runs.
    pub anomalous_runs: usize,
    /// Of them, detected.
    pub anomalous_runs_detected: usize,
    /// Latency of every detection with a known onset (s).
    pub detection_latency_s: Vec<f64>,
    /// Per run.
    pub per_file: Vec<RunEvaluation>,
}

/// Score `run` (with its `truth` column, empty when it has none) with `model`
/// deciding by `det`; `all_anomalous` counts it anomalous without an onset.
pub fn evaluate_run(
    model: &MonitorModel,
    det: &Detection,
    run: &Run,
    truth: &[i64],
    all_anomalous: bool,
) -> Result<RunEvaluation, IntrospectError> {
    let alarms = model.alarms(run, det)?;
    let onset = truth
        .iter()
        .position(|&v| v != 0)
        .map(|i| run.series.time[i]);
    let anomalous = all_anomalous || onset.is_some();
    let hit = alarms.iter().find(|a| onset.is_none_or(|o| a.time >= o));
    Ok(RunEvaluation {
        name: run.name.clone(),
        anomalous,
        onset,
        skill_starts: run
            .executions()
            .into_iter()
            .map(|(s, a, _)| (s, run.series.time[a]))
            .collect(),
        latency: onset
            .zip(hit)
            .filter(|_| anomalous)
            .map(|(o, a)| a.time - o),
        detected: anomalous && hit.is_some(),
        alarms: alarms.iter().map(AlarmRecord::from).collect(),
    })
}

impl MonitorEvalReport {
    /// The report of the scored runs `per_file`.
    pub fn new(
        model_file: PathBuf,
        model: &MonitorModel,
        det: Detection,
        per_file: Vec<RunEvaluation>,
    ) -> Self {
        let nominal = per_file.iter().filter(|r| !r.anomalous);
        let anomalous = per_file.iter().filter(|r| r.anomalous);
        Self {
            spair_version: env!("CARGO_PKG_VERSION"),
            model: model_file,
            params: model.params.clone(),
            detection: det,
            nominal_runs: nominal.clone().count(),
            nominal_runs_with_alarm: nominal.filter(|r| !r.alarms.is_empty()).count(),
            anomalous_runs: anomalous.clone().count(),
            anomalous_runs_detected: anomalous.filter(|r| r.detected).count(),
            detection_latency_s: per_file.iter().filter_map(|r| r.latency).collect(),
            per_file,
        }
    }
}
