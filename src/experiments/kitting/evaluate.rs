//! Scoring the kitting trials the way a user counts: every occurrence, every
//! object and every minute of robot time in the denominators, alarms matched
//! by [`super::scoring`]'s one rule, recovery judged on the world (the object
//! in the container at the end of its cycle), not on the absence of an alarm.

use super::detector::TracePoint;
use super::scoring::Verdict;
use super::scoring::{assign, chance_detection, occurrences, Alarm, AlarmSource, Occurrence};
use crate::anomaly::{AnomalySource, Outcome, SupervisorReport};
use crate::sim::baxter::kitting::{KittingWorld, LogRow, WorldEvent};
use serde::Serialize;

/// What happened to one occurrence.
#[derive(Debug, Clone, Serialize)]
pub struct OccurrenceResult {
    /// The occurrence.
    pub occurrence: Occurrence,
    /// Detection latency of the alarm that detected it, s (`None`: not
    /// detected within its budget).
    pub latency: Option<f64>,
    /// Detected only by an alarm that failed a recovery retry (no diagnosis
    /// and no recovery of its own).
    pub detected_in_retry: bool,
    /// The diagnosed label (own detections only).
    pub diagnosis: Option<String>,
    /// Index of the detecting alarm in the trial's outcomes (own detections).
    pub alarm: Option<usize>,
    /// The same alarm diagnosed by each variant of the diagnoser (paired
    /// comparison on identical windows): `(variant, label)`.
    pub diagnosis_variants: Vec<(String, String)>,
    /// The policies reported the anomaly resolved (own detections).
    pub resolved: bool,
    /// The world's verdict: the object of its cycle ended in the container.
    pub object_placed: bool,
    /// Recovery attempts.
    pub attempts: usize,
    /// The policy that resolved it.
    pub resolved_by: Option<String>,
    /// Demonstrations asked for.
    pub demonstrations: usize,
    /// Whether a branch learned earlier was taken (no new demonstration).
    pub reused_branch: bool,
    /// Human choices of a reverse target.
    pub human_choices: usize,
}

impl OccurrenceResult {
    pub(crate) fn undetected(occurrence: Occurrence, object_placed: bool) -> Self {
        Self {
            occurrence,
            latency: None,
            detected_in_retry: false,
            diagnosis: None,
            alarm: None,
            diagnosis_variants: Vec::new(),
            resolved: false,
            object_placed,
            attempts: 0,
            resolved_by: None,
            demonstrations: 0,
            reused_branch: false,
            human_choices: 0,
        }
    }

    /// Credit the supervisor's outcome `oi` (an own alarm) to this occurrence.
    fn detected_by(&mut self, oi: usize, out: &Outcome) {
        self.latency = Some(out.anomaly.time - self.occurrence.start);
        self.diagnosis = Some(out.diagnosis.label.clone());
        self.alarm = Some(oi);
        self.resolved = out.resolved;
        self.attempts = out.attempts.len();
        self.resolved_by = out.resolved_by().map(str::to_string);
        (self.demonstrations, self.human_choices) = human_requests(out);
        self.reused_branch = out
            .attempts
            .iter()
            .any(|(_, a)| format!("{a:?}").contains("take learned branch"));
    }
}

/// Demonstrations and reverse-target choices the policies asked a person for
/// while handling `out`.
pub fn human_requests(out: &Outcome) -> (usize, usize) {
    let (mut demos, mut choices) = (0, 0);
    for (_, att) in &out.attempts {
        let text = format!("{att:?}");
        demos += text.contains("from a demonstration") as usize;
        choices += text.contains("human's choice") as usize;
    }
    (demos, choices)
}

/// One evaluation trial.
#[derive(Debug, Clone, Serialize)]
pub struct TrialRecord {
    /// Index.
    pub index: usize,
    /// Seed.
    pub seed: u64,
    /// Whether it was an anomaly-free trial.
    pub nominal: bool,
    /// Simulated (robot) time, s.
    pub sim_time: f64,
    /// Objects the trial was given.
    pub objects: usize,
    /// Objects placed in the container, per cycle that started.
    pub placed: Vec<bool>,
    /// The world's verdict on the whole task (every object placed).
    pub succeeded: bool,
    /// Occurrences and their fate.
    pub occurrences: Vec<OccurrenceResult>,
    /// Own alarms that nothing explains (times, s).
    pub false_alarms: Vec<f64>,
    /// Retry alarms that nothing explains (times, s).
    pub false_alarms_in_retry: Vec<f64>,
    /// Chance baseline: the fraction of this trial's occurrences that its
    /// alarms detect at shuffled onsets ([`chance_detection`], seeded with
    /// the trial's seed).
    pub chance_detection: f64,
    /// Primitives the robot could not execute (each abandoned its cycle).
    pub execution_failures: Vec<WorldEvent>,
    /// What people did besides what the robot asked (e.g. the co-worker
    /// putting a fallen object back).
    pub interventions: Vec<WorldEvent>,
    /// Whether the supervisor stopped on an unresolved anomaly.
    pub aborted: bool,
    /// Why the world stopped the task (a cycle used its time budget); the
    /// trial then did not succeed.
    pub stopped: Option<WorldEvent>,
    /// The supervisor's outcomes (every alarm with its diagnosis and attempts).
    pub outcomes: Vec<Outcome>,
    /// The monitor trace.
    #[serde(skip)]
    pub trace: Vec<TracePoint>,
    /// The logged samples.
    #[serde(skip)]
    pub log: Vec<LogRow>,
    /// Where the live detector was reset (time of its last observation), s.
    #[serde(skip)]
    pub detector_resets: Vec<f64>,
}

/// The cycle running at time `t` of `log`.
pub fn cycle_at(log: &[LogRow], t: f64) -> usize {
    log.iter()
        .rev()
        .find(|r| r.t <= t + 1e-9)
        .map_or(0, |r| r.cycle)
}

/// The supervisor's alarms as scored: own alarms (one per outcome, tagged with
/// the outcome's index) and retry alarms (`None`). Alarms a person raised are
/// not the detector's and are left out.
fn alarms(log: &[LogRow], outcomes: &[Outcome]) -> Vec<(Alarm, Option<usize>)> {
    let mut out = Vec::new();
    for (oi, o) in outcomes.iter().enumerate() {
        if o.anomaly.source == AnomalySource::Human {
            continue;
        }
        let at = |time, source| Alarm {
            time,
            cycle: cycle_at(log, time),
            source,
        };
        out.push((at(o.anomaly.time, AlarmSource::Own), Some(oi)));
        for (t, _) in &o.retry_alarms {
            out.push((at(*t, AlarmSource::Retry), None));
        }
    }
    out
}

impl TrialRecord {
    /// Score a finished trial by the rule of [`super::scoring`].
    pub fn new(
        index: usize,
        seed: u64,
        nominal: bool,
        world: &KittingWorld,
        report: SupervisorReport,
        trace: Vec<TracePoint>,
    ) -> Self {
        let occ = occurrences(&world.events, &world.log);
        let placed_at = |c: usize| world.placed.get(c).copied().unwrap_or(false);
        let mut results: Vec<OccurrenceResult> = occ
            .iter()
            .map(|o| OccurrenceResult::undetected(o.clone(), placed_at(o.cycle)))
            .collect();
        let tagged = alarms(&world.log, &report.outcomes);
        let list: Vec<Alarm> = tagged.iter().map(|(a, _)| *a).collect();
        let (mut false_alarms, mut false_in_retry) = (Vec::new(), Vec::new());
        for ((a, oi), verdict) in tagged.iter().zip(assign(&occ, &list)) {
            match (verdict, oi) {
                (Verdict::Detects(i), Some(oi)) => {
                    results[i].detected_by(*oi, &report.outcomes[*oi])
                }
                (Verdict::Detects(i), None) => {
                    results[i].latency = Some(a.time - occ[i].start);
                    results[i].detected_in_retry = true;
                }
                (Verdict::Repeat(_), _) => {}
                (Verdict::False, Some(_)) => false_alarms.push(a.time),
                (Verdict::False, None) => false_in_retry.push(a.time),
            }
        }
        Self {
            index,
            seed,
            nominal,
            sim_time: world.time(),
            objects: world.params().objects,
            placed: world.placed.clone(),
            succeeded: crate::anomaly::World::succeeded(world),
            chance_detection: chance_detection(
                &occ,
                &list,
                world.time(),
                |t| cycle_at(&world.log, t),
                seed,
            ),
            occurrences: results,
            false_alarms,
            false_alarms_in_retry: false_in_retry,
            execution_failures: world.failures.clone(),
            interventions: world.interventions.clone(),
            aborted: report.aborted,
            stopped: world.stopped.clone(),
            outcomes: report.outcomes,
            trace,
            log: world.log.clone(),
            detector_resets: Vec::new(),
        }
    }
}
