//! Detector variants replayed on the logged evaluation trials.
//!
//! The evaluation trials diverge as soon as one decision differs (another
//! alarm, another recovery, another trajectory), so two detector settings run
//! live cannot be compared trial by trial. Here each variant is fed the very
//! samples the trials logged — nominal execution, anomalies and recovery
//! motions alike — and its alarms are scored against the same occurrences as
//! the live detector, by the same rule ([`super::scoring`]): the first alarm
//! within an occurrence's latency budget detects it, alarms an occurrence
//! explains are repeats, and any other alarm is a false alarm. The variant is passive: it never triggers a recovery, but
//! it is reset wherever the live detector was (the supervisor restarts
//! detection after an alarm, at each retry and when a recovery ends), so it
//! sees every execution from the same starting point as the live one. Its
//! alarms are scored when raised (no samples are held back to fill the
//! diagnoser's window). The comparison is biased against variants slower than
//! the live detector: once the live supervisor interrupted an execution, the
//! samples a slower variant would have needed were never recorded.

use super::detector::KittingDetector;
use super::evaluate::TrialRecord;
use super::scoring::{assign, Alarm, AlarmSource, Occurrence, Verdict};
use super::trials::Evaluation;
use super::{stage, KittingError, KittingRunParams};
use crate::anomaly::Detector;
use crate::introspect::monitor::Detection;
use crate::introspect::{
    train as train_monitor, train_outcome, MonitorModel, MonitorParams, MonitorValidParams,
    OutcomeModel, OutcomeParams, Spread, ThresholdKind,
};
use serde::Serialize;

/// The figures of one replayed variant.
#[derive(Debug, Clone, Serialize)]
pub struct ReplayFigures {
    /// What was replayed (e.g. `persistence 0.10 s`).
    pub variant: String,
    /// Occurrences in all trials.
    pub occurrences: usize,
    /// Occurrences detected within their budget.
    pub detected: usize,
    /// Median latency of the detections, s.
    pub latency_median: Option<f64>,
    /// False alarms in all trials.
    pub false_alarms: usize,
    /// False alarms in the anomaly-free trials.
    pub false_alarms_nominal_trials: usize,
    /// Cycles of all trials.
    pub cycles: usize,
    /// Cycles of the anomaly-free trials.
    pub nominal_cycles: usize,
}

/// The alarms of a fresh detector fed `tr`'s log, reset where the live one was.
fn replayed_alarms<D: Detector>(tr: &TrialRecord, det: &mut D) -> Vec<Alarm> {
    let mut alarms = Vec::new();
    let mut resets = tr.detector_resets.iter().peekable();
    for row in &tr.log {
        while resets.next_if(|&&t| t < row.t - 1e-9).is_some() {
            det.reset();
        }
        if let Some(a) = det.observe(row.observation()) {
            alarms.push(Alarm {
                time: a.time,
                cycle: row.cycle,
                source: AlarmSource::Own,
            });
        }
    }
    alarms
}

/// Replay every trial's log through a fresh detector from `make`.
pub fn replay<D: Detector>(
    variant: &str,
    trials: &[TrialRecord],
    mut make: impl FnMut() -> Result<D, KittingError>,
) -> Result<ReplayFigures, KittingError> {
    let (mut n_occ, mut fa, mut fa_nom, mut cycles, mut nom_cycles) = (0, 0, 0, 0, 0);
    let mut latencies = Vec::new();
    for tr in trials {
        let occ: Vec<Occurrence> = tr
            .occurrences
            .iter()
            .map(|r| r.occurrence.clone())
            .collect();
        n_occ += occ.len();
        cycles += tr.placed.len();
        if tr.nominal {
            nom_cycles += tr.placed.len();
        }
        let alarms = replayed_alarms(tr, &mut make()?);
        for (a, verdict) in alarms.iter().zip(assign(&occ, &alarms)) {
            match verdict {
                Verdict::Detects(i) => latencies.push(a.time - occ[i].start),
                Verdict::Repeat(_) => {}
                Verdict::False => {
                    fa += 1;
                    fa_nom += tr.nominal as usize;
                }
            }
        }
    }
    latencies.sort_by(f64::total_cmp);
    Ok(ReplayFigures {
        variant: variant.to_string(),
        occurrences: n_occ,
        detected: latencies.len(),
        latency_median: latencies.get(latencies.len() / 2).copied(),
        false_alarms: fa,
        false_alarms_nominal_trials: fa_nom,
        cycles,
        nominal_cycles: nom_cycles,
    })
}

/// The trials replayed through `model` deciding by `detection`, with the
/// live outcome check.
fn replay_detection(
    name: &str,
    evaluation: &Evaluation,
    model: &MonitorModel,
    detection: Detection,
) -> Result<ReplayFigures, KittingError> {
    let outcome = &evaluation.detector.outcome;
    replay_with(name, evaluation, model, outcome, detection)
}

/// The trials replayed through `model` deciding by `detection` and `outcome`.
fn replay_with(
    name: &str,
    evaluation: &Evaluation,
    model: &MonitorModel,
    outcome: &OutcomeModel,
    detection: Detection,
) -> Result<ReplayFigures, KittingError> {
    replay(name, &evaluation.trials, || {
        // Alarms are scored when raised, not held back to fill a window.
        let mut d = KittingDetector::with_detection(model, outcome, detection)?;
        d.post = 0;
        Ok(d)
    })
}

/// The trials replayed through the cumulative band (the IMP monitor, c of
/// [`MonitorValidParams::default`]) with each threshold estimator
/// ([`Spread`]: moments, median/MAD, trimmed moments), through the latent-state
/// threshold ([`ThresholdKind::Latent`], Wu, Rojas et al. 2019) at the same c,
/// each with persistence 0, 0.1 and 0.2 s; then through the windowed band
/// ([`ThresholdKind::Windowed`], alone and with the cumulative one) at c = 3,
/// 4, 5 and persistence 0 and 0.1 s; then the live monitor with the outcome
/// check comparing end states in the other space (linear or log magnitudes)
/// at k = 3, 4, 5, 6, and in its own space with k raised by 1, 2 and 3. All are trained on the runs the
/// final monitor was trained on.
pub fn replay_variants(
    _p: &KittingRunParams,
    evaluation: &Evaluation,
) -> Result<Vec<ReplayFigures>, KittingError> {
    let live = &evaluation.detector;
    let live_spread = live.monitor.params.spread();
    let mut others = Vec::new();
    for spread in [Spread::Moments, Spread::Robust, Spread::Trimmed] {
        if spread != live_spread {
            let params = MonitorParams::from(live.monitor.params.clone()).spread(spread);
            others.push((
                train_monitor(&live.runs, &params).map_err(stage("replay"))?,
                spread,
            ));
        }
    }
    let cumulative = std::iter::once((&live.monitor, live_spread))
        .chain(others.iter().map(|(m, s)| (m, *s)))
        .map(|(m, s)| {
            (
                m,
                format!("{s:?}").to_lowercase(),
                ThresholdKind::Cumulative,
            )
        });
    let latent = (&live.monitor, "latent".to_string(), ThresholdKind::Latent);
    let live_detection = live.monitor.params.detection();
    let imp_c = MonitorValidParams::default().c();
    let mut figures = Vec::new();
    for (model, name, threshold) in cumulative.chain(std::iter::once(latent)) {
        for persistence in [0.0, 0.1, 0.2] {
            let detection = Detection {
                persistence,
                threshold,
                c: imp_c,
                ..live_detection
            };
            let name = format!("{name}, persistence {persistence:.2} s");
            figures.push(replay_detection(&name, evaluation, model, detection)?);
        }
    }
    for threshold in [ThresholdKind::Windowed, ThresholdKind::CumulativeOrWindowed] {
        for c in [3.0, 4.0, 5.0] {
            for persistence in [0.0, 0.1] {
                let detection = Detection {
                    persistence,
                    threshold,
                    c,
                    ..live_detection
                };
                let name = format!("{threshold} c {c}, persistence {persistence:.2} s");
                figures.push(replay_detection(
                    &name,
                    evaluation,
                    &live.monitor,
                    detection,
                )?);
            }
        }
    }
    let own = live.outcome.params.log_magnitudes();
    let live_k = live.outcome.params.k();
    let other_space = [3.0, 4.0, 5.0, 6.0].map(|k| (!own, k));
    let wider = [1.0, 2.0, 3.0].map(|dk| (own, live_k + dk));
    for (log, k) in other_space.into_iter().chain(wider) {
        let params = OutcomeParams::from(live.outcome.params.clone())
            .log_magnitudes(log)
            .k(k)
            .check()
            .map_err(stage("replay"))?;
        let outcome = train_outcome(&live.runs, &params).map_err(stage("replay"))?;
        let name = if log == own {
            format!("live monitor, outcome check k {k}")
        } else {
            format!("live monitor, outcome check log magnitudes {log} k {k}")
        };
        figures.push(replay_with(
            &name,
            evaluation,
            &live.monitor,
            &outcome,
            live_detection,
        )?);
    }
    Ok(figures)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anomaly::{Anomaly, Observation};
    use crate::experiments::kitting::evaluate::OccurrenceResult;
    use crate::experiments::kitting::scoring::occurrences;
    use crate::sim::baxter::kitting::LogRow;
    use crate::sim::baxter::{AnomalyEvent, AnomalyKind, Skill};

    /// Alarms on the first sample with a value above 0.5 since its last reset.
    struct Latch(bool);

    impl Detector for Latch {
        fn observe(&mut self, obs: Observation<'_>) -> Option<Anomaly> {
            if self.0 || obs.values[0] <= 0.5 {
                return None;
            }
            self.0 = true;
            let mut a = Anomaly::noticed_by_human(obs.time, obs.skill.into(), 0.0, Vec::new());
            a.source = crate::anomaly::AnomalySource::Detector;
            Some(a)
        }
        fn reset(&mut self) {
            self.0 = false;
        }
    }

    /// One 10 s cycle at 10 Hz in Lift, with spikes of the first feature at
    /// `spikes` s, a push at 3.2 s, the live detector reset at `resets`.
    fn trial(spikes: &[f64], resets: Vec<f64>) -> TrialRecord {
        let log: Vec<LogRow> = (0..100)
            .map(|k| {
                let t = k as f64 / 10.0;
                let spike = spikes.iter().any(|s| (s - t).abs() < 1e-9);
                LogRow {
                    t,
                    cycle: 0,
                    label: "lift".into(),
                    ee: [0.0; 3],
                    features: [if spike { 1.0 } else { 0.0 }, 0.0, 0.0, 0.0, 0.0, 0.0],
                    anomaly: false,
                    holding: true,
                    wall_contact: false,
                    phase: Some(Skill::Lift),
                }
            })
            .collect();
        let push = AnomalyEvent::injected(AnomalyKind::HumanCollision, Skill::Lift, 0, 3.2, 3.4);
        let occ = occurrences(&[push], &log);
        let results = occ
            .into_iter()
            .map(|o| OccurrenceResult::undetected(o, true))
            .collect();
        TrialRecord {
            index: 0,
            seed: 0,
            nominal: false,
            sim_time: 10.0,
            objects: 1,
            placed: vec![true],
            succeeded: true,
            occurrences: results,
            false_alarms: Vec::new(),
            false_alarms_in_retry: Vec::new(),
            chance_detection: 0.0,
            execution_failures: Vec::new(),
            interventions: Vec::new(),
            aborted: false,
            stopped: None,
            outcomes: Vec::new(),
            trace: Vec::new(),
            log,
            detector_resets: resets,
        }
    }

    fn replayed(tr: &TrialRecord) -> ReplayFigures {
        let trials = std::slice::from_ref(tr);
        replay("latch", trials, || Ok(Latch(false))).expect("replay")
    }

    #[test]
    fn a_replay_is_scored_by_the_live_rule() {
        // 3.4 s is within the push's 0.5 s budget: detected, no false alarm.
        let f = replayed(&trial(&[3.4], Vec::new()));
        assert_eq!((f.occurrences, f.detected, f.false_alarms), (1, 1, 0));
        assert!(f.latency_median.is_some_and(|l| (l - 0.2).abs() < 1e-9));
        // 3.8 s is past the budget but while the push lasts: a repeat, not
        // a detection and not a false alarm.
        let f = replayed(&trial(&[3.8], Vec::new()));
        assert_eq!((f.detected, f.false_alarms), (0, 0));
        // 6.0 s: a false alarm, counted over all trials and the anomaly-free ones.
        let mut tr = trial(&[6.0], Vec::new());
        tr.nominal = true;
        let f = replayed(&tr);
        assert_eq!((f.false_alarms, f.false_alarms_nominal_trials), (1, 1));
        assert_eq!((f.cycles, f.nominal_cycles), (1, 1));
    }

    #[test]
    fn a_replayed_detector_is_reset_where_the_live_one_was() {
        // Latched after the detection at 3.4 s, it cannot alarm again ...
        let f = replayed(&trial(&[3.4, 6.0], Vec::new()));
        assert_eq!((f.detected, f.false_alarms), (1, 0));
        // ... unless the live detector was reset in between (at 5 s).
        let f = replayed(&trial(&[3.4, 6.0], vec![5.0]));
        assert_eq!((f.detected, f.false_alarms), (1, 1));
    }
}
