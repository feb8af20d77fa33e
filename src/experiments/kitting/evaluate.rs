//! Scoring the kitting pipeline against the injected ground truth.
//!
//! **Occurrences.** Every injected anomaly is one occurrence. A wall stays until
//! the end of its trial, so every later cycle's Pre-place meets it again: each
//! such cycle is one more wall-collision occurrence (starting when that cycle's
//! Pre-place starts).
//!
//! Failures nobody injected (the fingers strike an object and the grasp
//! fails, an object drops) are logged by the world as *natural* occurrences
//! and counted apart.
//!
//! **Matching an alarm.** An alarm at time `t` in cycle `c` belongs to the
//! latest occurrence of cycle `c` that started at most `MATCH_WINDOW_S` before
//! it (and not after it); an alarm that belongs to none is a false alarm.

use super::detector::TracePoint;
use crate::anomaly::{Anomaly, AnomalySource, Outcome, SupervisorReport};
use crate::recovery::ReverseExecution;
use crate::sim::baxter::kitting::{KittingWorld, LogRow};
use crate::sim::baxter::teacher::ScriptedTeacher;
use crate::sim::baxter::{AnomalyEvent, AnomalyKind, Skill};
use serde::Serialize;

/// Longest time from the start of an occurrence to an alarm that is credited to it, s.
pub const MATCH_WINDOW_S: f64 = 4.0;

/// One occurrence of an anomaly in a trial.
#[derive(Debug, Clone, Serialize)]
pub struct Occurrence {
    /// Type.
    pub kind: AnomalyKind,
    /// Cycle (object).
    pub cycle: usize,
    /// Start time, s.
    pub start: f64,
    /// Whether it is a recurrence of a standing wall (not a new injection).
    pub recurrence: bool,
    /// Whether nobody injected it (a natural failure of the execution).
    pub natural: bool,
}

impl Occurrence {
    /// Whether an alarm at time `t` in cycle `cycle` is credited to this
    /// occurrence: same cycle, at most [`MATCH_WINDOW_S`] after its start.
    pub fn credits(&self, cycle: usize, t: f64) -> bool {
        self.cycle == cycle && self.start <= t + 1e-9 && t - self.start <= MATCH_WINDOW_S
    }
}

/// The occurrences of a logged trial (see the module docs).
pub fn occurrences(events: &[AnomalyEvent], log: &[LogRow]) -> Vec<Occurrence> {
    let mut out: Vec<Occurrence> = events
        .iter()
        .map(|e| Occurrence {
            kind: e.kind,
            cycle: e.object,
            start: e.start_time,
            recurrence: false,
            natural: e.nature == "natural",
        })
        .collect();
    if let Some(wall) = events.iter().find(|e| e.kind == AnomalyKind::WallCollision) {
        let mut seen = wall.object;
        for r in log {
            if r.cycle > seen && r.label == Skill::PrePlace.name() {
                seen = r.cycle;
                out.push(Occurrence {
                    kind: AnomalyKind::WallCollision,
                    cycle: r.cycle,
                    start: r.t,
                    recurrence: true,
                    natural: false,
                });
            }
        }
    }
    out.sort_by(|a, b| a.start.total_cmp(&b.start));
    out
}

/// The occurrence an alarm in `cycle` belongs to, if any.
pub fn match_alarm(
    events: &[AnomalyEvent],
    log: &[LogRow],
    cycle: usize,
    alarm: &Anomaly,
) -> Option<Occurrence> {
    occurrences(events, log)
        .into_iter()
        .rfind(|o| o.credits(cycle, alarm.time))
}

/// What happened to one occurrence.
#[derive(Debug, Clone, Serialize)]
pub struct OccurrenceResult {
    /// The occurrence.
    pub occurrence: Occurrence,
    /// Detection latency, s (`None`: not detected).
    pub latency: Option<f64>,
    /// The diagnosed label.
    pub diagnosis: Option<String>,
    /// Index of the matched alarm in the trial's outcomes.
    pub alarm: Option<usize>,
    /// Detected by an alarm that failed a recovery retry (not diagnosed on its own).
    pub detected_in_retry: bool,
    /// The same alarm diagnosed by each variant of the diagnoser (paired
    /// comparison on identical windows): `(variant, label)`.
    pub diagnosis_variants: Vec<(String, String)>,
    /// Whether it was resolved.
    pub recovered: bool,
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

/// One evaluation trial.
#[derive(Debug, Clone, Serialize)]
pub struct TrialRecord {
    /// Index.
    pub index: usize,
    /// Seed.
    pub seed: u64,
    /// Whether it was an anomaly-free trial.
    pub nominal: bool,
    /// Simulated time, s.
    pub sim_time: f64,
    /// Objects placed in the container, per cycle.
    pub placed: Vec<bool>,
    /// Occurrences and their fate.
    pub occurrences: Vec<OccurrenceResult>,
    /// Alarms that matched no occurrence.
    pub false_alarms: Vec<f64>,
    /// Seconds of the trial outside occurrences (start to +`MATCH_WINDOW_S`).
    pub nominal_time: f64,
    /// Whether the supervisor stopped on an unresolved anomaly.
    pub aborted: bool,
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

impl TrialRecord {
    /// Score a finished trial.
    pub fn new(
        index: usize,
        seed: u64,
        nominal: bool,
        world: &KittingWorld,
        report: SupervisorReport,
        trace: Vec<TracePoint>,
        _teacher: &ScriptedTeacher,
    ) -> Self {
        let occ = occurrences(&world.events, &world.log);
        let mut results: Vec<OccurrenceResult> = occ
            .iter()
            .map(|o| OccurrenceResult {
                occurrence: o.clone(),
                latency: None,
                diagnosis: None,
                alarm: None,
                detected_in_retry: false,
                diagnosis_variants: Vec::new(),
                recovered: false,
                attempts: 0,
                resolved_by: None,
                demonstrations: 0,
                reused_branch: false,
                human_choices: 0,
            })
            .collect();
        let cycle_at = |t: f64| {
            world
                .log
                .iter()
                .rev()
                .find(|r| r.t <= t + 1e-9)
                .map_or(0, |r| r.cycle)
        };
        let mut false_alarms = Vec::new();
        for (oi, out) in report.outcomes.iter().enumerate() {
            let a = &out.anomaly;
            if a.source == AnomalySource::Human {
                continue;
            }
            let c = cycle_at(a.time);
            let hit = results
                .iter_mut()
                .rfind(|r| r.occurrence.credits(c, a.time) && r.latency.is_none());
            match hit {
                Some(r) => {
                    r.latency = Some(a.time - r.occurrence.start);
                    r.diagnosis = Some(out.diagnosis.label.clone());
                    r.alarm = Some(oi);
                    r.recovered = out.resolved;
                    r.attempts = out.attempts.len();
                    r.resolved_by = out.resolved_by().map(str::to_string);
                    for (_, att) in &out.attempts {
                        let text = format!("{att:?}");
                        r.demonstrations += text.contains("from a demonstration") as usize;
                        r.reused_branch |= text.contains("take learned branch");
                        r.human_choices += text.contains("human's choice") as usize;
                    }
                }
                None => false_alarms.push(a.time),
            }
            // An alarm that failed a retry may be a new occurrence that started
            // during the recovery: it is detected (not diagnosed on its own; the
            // rest of the recovery dealt with it). Others are not false alarms:
            // they are the retry's verdict.
            for (t, _) in &out.retry_alarms {
                let c = cycle_at(*t);
                if let Some(r) = results
                    .iter_mut()
                    .rfind(|r| r.occurrence.credits(c, *t) && r.latency.is_none())
                {
                    r.latency = Some(t - r.occurrence.start);
                    r.detected_in_retry = true;
                    r.recovered = out.resolved;
                    r.resolved_by = out.resolved_by().map(str::to_string);
                }
            }
        }
        let anomalous: f64 = occ.len() as f64 * MATCH_WINDOW_S;
        Self {
            index,
            seed,
            nominal,
            sim_time: world.time(),
            placed: world.placed.clone(),
            occurrences: results,
            false_alarms,
            nominal_time: (world.time() - anomalous).max(0.0),
            aborted: report.aborted,
            outcomes: report.outcomes,
            trace,
            log: world.log.clone(),
            detector_resets: Vec::new(),
        }
    }
}

/// Per-type figures.
#[derive(Debug, Clone, Serialize)]
pub struct TypeSummary {
    /// Anomaly type.
    pub kind: String,
    /// Occurrences (injections and wall recurrences).
    pub injected: usize,
    /// Of which recurrences of a standing wall.
    pub recurrences: usize,
    /// Of which natural failures (not injected).
    pub natural: usize,
    /// Detected.
    pub detected: usize,
    /// Median detection latency, s.
    pub latency_median: Option<f64>,
    /// Largest detection latency, s.
    pub latency_max: Option<f64>,
    /// Diagnosed as this type.
    pub diagnosed_correctly: usize,
    /// Resolved.
    pub recovered: usize,
    /// Resolved by reverse execution.
    pub recovered_by_reverse: usize,
    /// Mean attempts per detected occurrence.
    pub mean_attempts: f64,
    /// Human requests (demonstrations and reverse choices).
    pub human_requests: usize,
}

fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// The figures of the whole evaluation.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Per type.
    pub per_type: Vec<TypeSummary>,
    /// All occurrences: detected / injected.
    pub detection_rate: f64,
    /// Correct diagnoses / diagnosed (detected by an alarm of their own, not
    /// by one that failed a recovery retry).
    pub diagnosis_accuracy: f64,
    /// Detected by an alarm that failed a recovery retry.
    pub detected_in_retry: usize,
    /// Per diagnoser variant: correct / diagnosed, on the same alarms.
    pub diagnosis_accuracy_by_variant: Vec<(String, f64)>,
    /// False alarms in all trials.
    pub false_alarms: usize,
    /// False alarms per nominal minute (time outside occurrences).
    pub false_alarms_per_nominal_minute: f64,
    /// False alarms in the anomaly-free trials / cycles of those trials.
    pub false_alarms_per_nominal_cycle: f64,
    /// Accidental occurrences resolved by reverse execution / detected accidental ones.
    pub accidental_recovered_by_reverse: f64,
    /// Persistent occurrences met with a branch learned earlier: resolved / all.
    pub persistent_recovered_after_one_demo: Option<f64>,
    /// Objects in the container / objects.
    pub object_success_rate: f64,
    /// Trials with every object placed / trials.
    pub task_success_rate: f64,
}

/// Summarise the trials.
pub fn summarise(trials: &[TrialRecord]) -> Summary {
    let all: Vec<&OccurrenceResult> = trials.iter().flat_map(|t| &t.occurrences).collect();
    let per_type = AnomalyKind::ALL
        .iter()
        .map(|k| {
            let of: Vec<&&OccurrenceResult> =
                all.iter().filter(|r| r.occurrence.kind == *k).collect();
            let mut lat: Vec<f64> = of.iter().filter_map(|r| r.latency).collect();
            let detected = lat.len();
            TypeSummary {
                kind: k.name().into(),
                injected: of.len(),
                recurrences: of.iter().filter(|r| r.occurrence.recurrence).count(),
                natural: of.iter().filter(|r| r.occurrence.natural).count(),
                detected,
                latency_max: lat.iter().copied().reduce(f64::max),
                latency_median: median(&mut lat),
                diagnosed_correctly: of
                    .iter()
                    .filter(|r| r.diagnosis.as_deref() == Some(k.name()))
                    .count(),
                recovered: of.iter().filter(|r| r.recovered).count(),
                recovered_by_reverse: of
                    .iter()
                    .filter(|r| r.resolved_by.as_deref() == Some(ReverseExecution::NAME))
                    .count(),
                mean_attempts: if detected > 0 {
                    of.iter().map(|r| r.attempts).sum::<usize>() as f64 / detected as f64
                } else {
                    0.0
                },
                human_requests: of.iter().map(|r| r.demonstrations + r.human_choices).sum(),
            }
        })
        .collect();
    let ratio = |a: usize, b: usize| if b > 0 { a as f64 / b as f64 } else { f64::NAN };
    let detected = all.iter().filter(|r| r.latency.is_some()).count();
    let in_retry = all.iter().filter(|r| r.detected_in_retry).count();
    let diagnosed = all.iter().filter(|r| r.diagnosis.is_some()).count();
    let correct = all
        .iter()
        .filter(|r| r.diagnosis.as_deref() == Some(r.occurrence.kind.name()))
        .count();
    let mut variants: Vec<(String, usize)> = Vec::new();
    for r in &all {
        for (v, label) in &r.diagnosis_variants {
            let ok = (label == r.occurrence.kind.name()) as usize;
            match variants.iter_mut().find(|(n, _)| n == v) {
                Some(e) => e.1 += ok,
                None => variants.push((v.clone(), ok)),
            }
        }
    }
    let fa: usize = trials.iter().map(|t| t.false_alarms.len()).sum();
    let nominal_min: f64 = trials.iter().map(|t| t.nominal_time).sum::<f64>() / 60.0;
    let nom: Vec<&TrialRecord> = trials.iter().filter(|t| t.nominal).collect();
    let nom_fa: usize = nom.iter().map(|t| t.false_alarms.len()).sum();
    let nom_cycles: usize = nom.iter().map(|t| t.placed.len()).sum();
    let acc_det: Vec<&&OccurrenceResult> = all
        .iter()
        .filter(|r| !r.occurrence.kind.persistent() && r.latency.is_some())
        .collect();
    let acc_rev = acc_det
        .iter()
        .filter(|r| r.resolved_by.as_deref() == Some(ReverseExecution::NAME))
        .count();
    let reused: Vec<&&OccurrenceResult> = all
        .iter()
        .filter(|r| r.occurrence.kind.persistent() && r.reused_branch)
        .collect();
    let objects: usize = trials.iter().map(|t| t.placed.len()).sum();
    let placed: usize = trials
        .iter()
        .map(|t| t.placed.iter().filter(|p| **p).count())
        .sum();
    Summary {
        per_type,
        detection_rate: ratio(detected, all.len()),
        diagnosis_accuracy: ratio(correct, diagnosed),
        detected_in_retry: in_retry,
        diagnosis_accuracy_by_variant: variants
            .into_iter()
            .map(|(v, c)| (v, ratio(c, diagnosed)))
            .collect(),
        false_alarms: fa,
        false_alarms_per_nominal_minute: if nominal_min > 0.0 {
            fa as f64 / nominal_min
        } else {
            f64::NAN
        },
        false_alarms_per_nominal_cycle: ratio(nom_fa, nom_cycles),
        accidental_recovered_by_reverse: ratio(acc_rev, acc_det.len()),
        persistent_recovered_after_one_demo: (!reused.is_empty())
            .then(|| ratio(reused.iter().filter(|r| r.recovered).count(), reused.len())),
        object_success_rate: ratio(placed, objects),
        task_success_rate: ratio(
            trials
                .iter()
                .filter(|t| t.placed.iter().all(|p| *p))
                .count(),
            trials.len(),
        ),
    }
}
