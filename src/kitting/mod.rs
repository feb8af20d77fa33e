//! The end-to-end IMP/SPAIR kitting pipeline on the simulated Baxter
//! (`spair kitting run`):
//!
//! 1. **Demonstrate**: the scripted demonstrator records `demos` six-object runs
//!    (kinesthetic teaching in the paper) → `DIR/demos/*.csv`.
//! 2. **Segment**: the sticky HDP-VAR-HMM segments the demonstrations' IMP
//!    features; its agreement with the demonstrator's skills is reported. The
//!    primitives themselves are the demonstrator's skills (their boundaries are
//!    known in simulation), so that one primitive per skill is learned even when
//!    the sampler splits or merges a phase.
//! 3. **Learn IMPs**: one DMP per skill from every execution of it in the
//!    demonstrations (joint space for free motion, Cartesian for the contact
//!    skills Pick and Place); the task graph Home → … → Reset.
//! 4. **Introspection**: the robot executes `nominal_runs` anomaly-free runs
//!    with its DMPs; a per-skill monitor (sticky HDP-VAR-HMM, `μ − cσ`) is
//!    trained on them, and a skill-outcome check
//!    ([`crate::introspect::outcome`]) for expected events that do not happen
//!    (a missed grasp looks like clean free motion to a likelihood). Separate anomaly runs (each type injected on every object
//!    of one run) are executed; the monitor's alarm windows, labelled with the
//!    injected type, train the per-type diagnoser.
//! 5. **Evaluate**: `trials` fresh six-object trials (seeds never used for
//!    training) with injected anomalies, and `nominal_trials` without, run under
//!    the [`Supervisor`](crate::anomaly::Supervisor) with reverse execution and
//!    human interaction; the policies and learned branches carry over from trial
//!    to trial.
//!
//! Every trial is scored against the injected ground truth ([`evaluate`]).

pub mod evaluate;
pub mod models;
pub mod replay;

use crate::anomaly::{Detector, Diagnoser, Supervisor};
use crate::hmm::HdpVarHmmParams;
use crate::introspect::diagnoser::{Diagnoser as HmmDiagnoser, DiagnoserOptions, LabelledWindow};
use crate::introspect::monitor::Detection;
use crate::introspect::Spread;
use crate::introspect::{train as train_monitor, train_outcome, MonitorModel, MonitorParams};
use crate::introspect::{OutcomeModel, OutcomeParams, Run};
use crate::primitive::DmpParams;
use crate::recovery::{HumanInteraction, ReverseExecution};
use crate::signal::{TimeSeries, IMP_FEATURE_NAMES};
use crate::sim::baxter::kitting::{Executor, KittingParams, KittingWorld, Knowledge, LogRow};
use crate::sim::baxter::teacher::ScriptedTeacher;
use crate::sim::baxter::{record_run, AnomalyKind, AnomalyRates, RunParams};
use evaluate::{match_alarm, TrialRecord};
use models::{run_of_log, KittingDetector, SkillLikelihood, WindowDiagnoser};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Parameters of `spair kitting run`.
#[derive(Debug, Clone, Serialize)]
pub struct KittingRunParams {
    /// Robot URDF.
    pub urdf: PathBuf,
    /// Base seed; every run and trial derives its own from it.
    pub seed: u64,
    /// Sensor and control rate, Hz.
    pub rate: f64,
    /// Scripted demonstrations.
    pub demos: usize,
    /// Anomaly-free DMP runs for the monitor.
    pub nominal_runs: usize,
    /// Anomaly runs per type for the diagnoser.
    pub anomaly_runs: usize,
    /// Evaluation trials with anomalies.
    pub trials: usize,
    /// Evaluation trials without anomalies (false alarms).
    pub nominal_trials: usize,
    /// Anomaly rates of the evaluation trials.
    pub anomalies: AnomalyRates,
    /// Objects per run.
    pub objects: usize,
    /// Monitor parameters.
    pub monitor: MonitorParams,
    /// Truncation of the per-type diagnoser models.
    pub diagnoser_truncation: usize,
    /// Combine the window models with the skill of the alarm
    /// ([`models::SkillLikelihood`]); `false`: signals only.
    pub diagnose_with_skill: bool,
    /// Skill-outcome check parameters.
    pub outcome: OutcomeParams,
}

impl KittingRunParams {
    /// Defaults that finish in a few minutes on 2 cores.
    pub fn new(urdf: PathBuf, seed: u64) -> Self {
        let monitor = MonitorParams {
            downsample: 2,
            window: 25,
            // Debounce: 0.1 s below the threshold (5 samples at 50 Hz, half the
            // shortest injected disturbance) before an alarm. Chosen from the
            // paired replays of seeds 0–1 (same detections, fewer false alarms);
            // seed 2 is run in CI as a seed no choice was made on.
            persistence: 0.1,
            // Moments, not the robust estimator: in the paired replays of seeds
            // 0–1 the median/MAD band detected more but raised 1.8–3.5× the
            // false alarms on anomaly-free cycles (report.json, `detector_replay`).
            spread: Spread::Moments,
            seed,
            ..MonitorParams::default()
        };
        Self {
            urdf,
            seed,
            rate: 50.0,
            demos: 3,
            nominal_runs: 4,
            anomaly_runs: 2,
            trials: 6,
            nominal_trials: 2,
            anomalies: AnomalyRates(
                AnomalyKind::ALL
                    .iter()
                    .map(|&k| (k, if k.persistent() { 0.05 } else { 0.12 }))
                    .collect(),
            ),
            objects: 6,
            monitor,
            diagnoser_truncation: 10,
            diagnose_with_skill: true,
            outcome: OutcomeParams::default(),
        }
    }

    /// Check the values.
    pub fn check(&self) -> Result<(), String> {
        if self.demos == 0 || self.nominal_runs == 0 || self.anomaly_runs == 0 {
            return Err("demos, nominal runs and anomaly runs must be ≥ 1".into());
        }
        if self.objects == 0 || self.objects > 6 {
            return Err(format!("objects must be in 1..=6, got {}", self.objects));
        }
        if !(self.rate > 0.0 && self.rate <= 500.0) {
            return Err(format!("rate must be in (0, 500] Hz, got {}", self.rate));
        }
        if self.nominal_runs * self.objects < 3 {
            return Err("the monitor needs ≥ 3 nominal executions per skill".into());
        }
        self.monitor.check().map_err(|e| e.to_string())
    }

    fn kitting(&self, seed: u64, anomalies: AnomalyRates) -> KittingParams {
        KittingParams {
            objects: self.objects,
            anomalies,
            ..KittingParams::new(self.urdf.clone(), seed)
        }
    }
}

/// Seeds of the pipeline's stages, kept apart so that no evaluation trial
/// shares a seed with a training run.
fn stage_seed(base: u64, stage: u64, k: usize) -> u64 {
    base.wrapping_mul(1_000_003)
        .wrapping_add(stage * 10_000)
        .wrapping_add(k as u64)
}

/// Everything the pipeline learned and measured.
pub struct PipelineOutput {
    /// Segmentation agreement with the demonstrator's skills.
    pub segmentation: evaluate::SegmentationSummary,
    /// The trained monitor.
    pub monitor: MonitorModel,
    /// The trained skill-outcome check.
    pub outcome: OutcomeModel,
    /// The trained diagnoser.
    pub diagnoser: HmmDiagnoser,
    /// Detector variants replayed on the logged trials with the final models
    /// ([`replay`]).
    pub detector_replay: Vec<replay::ReplayFigures>,
    /// Where each anomaly type was seen in training.
    pub skill_likelihood: SkillLikelihood,
    /// Successful cycles / cycles of the monitor's nominal training runs.
    pub nominal_training_cycles: (usize, usize),
    /// Training windows per type.
    pub diagnoser_training: Vec<(String, usize)>,
    /// Every alarm in the anomaly runs: injected type, skill, time, matched.
    pub training_alarms: Vec<(String, String, f64, bool)>,
    /// Evaluation trials.
    pub trials: Vec<TrialRecord>,
    /// The reverse policy after all trials.
    pub reverse: ReverseExecution,
    /// Branches whose introspection model was retrained.
    pub retrained_branches: Vec<String>,
    /// The human-interaction policy after all trials.
    pub human: HumanInteraction,
    /// Learned branches and the final task graph.
    pub knowledge: Knowledge,
    /// Wall-clock seconds of the stages.
    pub timings: Vec<(String, f64)>,
}

fn run_world(world: &mut KittingWorld) {
    use crate::anomaly::World;
    while world.step().is_some() {}
}

/// Run the pipeline; `progress` is told each stage.
pub fn run_pipeline(
    p: &KittingRunParams,
    out: &Path,
    progress: &dyn Fn(&str),
) -> Result<PipelineOutput, String> {
    p.check()?;
    let mut timings = Vec::new();
    let clock = std::time::Instant::now();
    let lap = |name: &str, timings: &mut Vec<(String, f64)>| {
        timings.push((name.to_string(), clock.elapsed().as_secs_f64()));
    };

    // 1. Demonstrations.
    progress("recording demonstrations");
    let demo_dir = out.join("demos");
    models::ensure_dir(&demo_dir)?;
    let mut demo_files = Vec::new();
    for k in 0..p.demos {
        let rp = RunParams {
            rate: p.rate,
            substeps: 4,
            objects: p.objects,
            ..RunParams::new(p.urdf.clone(), stage_seed(p.seed, 1, k))
        };
        let run = record_run(&rp).map_err(|e| e.to_string())?;
        let path = demo_dir.join(format!("demo_{k:02}.csv"));
        crate::model_file::write_atomic(&path, run.csv.as_bytes()).map_err(|e| e.to_string())?;
        demo_files.push(path);
    }
    lap("demonstrations", &mut timings);

    // 2. Segmentation.
    progress("segmenting demonstrations (sticky HDP-VAR-HMM)");
    let segmentation = evaluate::segment_demos(&demo_files, p.seed)?;
    lap("segmentation", &mut timings);

    // 3. Primitives.
    progress("learning DMPs");
    let dmps = models::learn_skill_primitives(&demo_files, &DmpParams::default())?;
    lap("primitives", &mut timings);

    // 4a. Nominal runs → monitor.
    progress("nominal runs and monitor training");
    let mut runs: Vec<Run> = Vec::new();
    let mut nominal_cycles = (0usize, 0usize);
    for k in 0..p.nominal_runs {
        let mut w = KittingWorld::new(
            p.kitting(stage_seed(p.seed, 2, k), AnomalyRates::default()),
            Executor::Dmp(dmps.clone()),
            Knowledge::new(),
        )
        .map_err(|e| e.to_string())?;
        run_world(&mut w);
        // Train on successful cycles only: a cycle whose object did not reach
        // the container failed on its own (e.g. the fingers struck the object)
        // and is not nominal.
        let ok: Vec<LogRow> = w
            .log
            .iter()
            .filter(|r| w.placed.get(r.cycle).copied().unwrap_or(false))
            .cloned()
            .collect();
        nominal_cycles.0 += w.placed.iter().filter(|p| **p).count();
        nominal_cycles.1 += w.placed.len();
        runs.push(run_of_log(&format!("nominal_{k}"), &ok)?);
    }
    let mut monitor = train_monitor(&runs, &p.monitor).map_err(|e| e.to_string())?;
    let mut outcome = train_outcome(&runs, &p.outcome).map_err(|e| e.to_string())?;
    // The runs the current monitor was trained on (for the replay's variants).
    let mut monitor_runs = runs.clone();
    lap("monitor", &mut timings);

    // 4b. Anomaly runs → diagnoser.
    progress("anomaly runs and diagnoser training");
    let mut windows = Vec::new();
    let mut window_skills: Vec<(String, String)> = Vec::new();
    let mut training_alarms = Vec::new();
    let dt = 1.0 / p.rate;
    for (ti, &kind) in AnomalyKind::ALL.iter().enumerate() {
        for k in 0..p.anomaly_runs {
            let seed = stage_seed(p.seed, 3, ti * 100 + k);
            let mut w = KittingWorld::new(
                p.kitting(seed, AnomalyRates(vec![(kind, 1.0)])),
                Executor::Dmp(dmps.clone()),
                Knowledge::new(),
            )
            .map_err(|e| e.to_string())?;
            run_world(&mut w);
            let mut det = KittingDetector::new(&monitor, &outcome)?;
            let mut credited: Vec<(usize, u64)> = Vec::new();
            for row in &w.log {
                let obs = crate::anomaly::Observation {
                    time: row.t,
                    skill: &row.label,
                    values: &row.features,
                };
                if let Some(a) = det.observe(obs) {
                    let matched = match_alarm(&w.events, &w.log, row.cycle, &a);
                    training_alarms.push((
                        kind.name().to_string(),
                        a.skill.clone(),
                        a.time,
                        matched.is_some(),
                    ));
                    // Only the first alarm of each occurrence is a training window.
                    let matched = matched.filter(|o| {
                        let key = (o.cycle, o.start.to_bits());
                        let fresh = !credited.contains(&key);
                        credited.push(key);
                        fresh
                    });
                    if let Some(label) = matched {
                        let n = a.window.len();
                        let series = TimeSeries::new(
                            (0..n).map(|i| i as f64 * dt).collect(),
                            IMP_FEATURE_NAMES.iter().map(|s| s.to_string()).collect(),
                            a.window.iter().flatten().copied().collect(),
                        )?;
                        windows.push(LabelledWindow {
                            name: format!("{}_{k}_t{:.2}", kind.name(), a.time),
                            series,
                            label: label.kind.name().to_string(),
                        });
                        window_skills.push((label.kind.name().to_string(), a.skill.clone()));
                    }
                }
            }
        }
    }
    let mut diagnoser_training: Vec<(String, usize)> = Vec::new();
    for w in &windows {
        match diagnoser_training.iter_mut().find(|(l, _)| *l == w.label) {
            Some(e) => e.1 += 1,
            None => diagnoser_training.push((w.label.clone(), 1)),
        }
    }
    let hp = HdpVarHmmParams::default()
        .truncation(p.diagnoser_truncation)
        .seed(p.seed);
    let diagnoser = HmmDiagnoser::train(&windows, "time", &hp, &DiagnoserOptions::default())
        .map_err(|e| format!("diagnoser: {e}"))?;
    let classes: Vec<String> = diagnoser.classes.iter().map(|c| c.label.clone()).collect();
    let skill_likelihood = SkillLikelihood::fit(&window_skills, &classes);
    lap("diagnoser", &mut timings);

    // 5. Evaluation.
    let persistent: Vec<String> = AnomalyKind::ALL
        .iter()
        .filter(|k| k.persistent())
        .map(|k| k.name().to_string())
        .collect();
    let wd_signals = WindowDiagnoser {
        model: &diagnoser,
        skills: None,
        persistent,
        sample_period: dt,
    };
    let wd_skill = WindowDiagnoser {
        skills: Some(&skill_likelihood),
        ..wd_signals.clone()
    };
    let wd = if p.diagnose_with_skill {
        &wd_skill
    } else {
        &wd_signals
    };
    let mut reverse = ReverseExecution::default();
    let mut human = HumanInteraction::default();
    let mut knowledge = Knowledge::new();
    let mut trials: Vec<TrialRecord> = Vec::new();
    let mut retrained: Vec<String> = Vec::new();
    let total = p.trials + p.nominal_trials;
    for k in 0..total {
        let nominal = k >= p.trials;
        progress(&format!(
            "evaluation trial {}/{}{}",
            k + 1,
            total,
            if nominal { " (nominal)" } else { "" }
        ));
        let rates = if nominal {
            AnomalyRates::default()
        } else {
            p.anomalies.clone()
        };
        let seed = stage_seed(p.seed, 4, k);
        let mut world = KittingWorld::new(
            p.kitting(seed, rates),
            Executor::Dmp(dmps.clone()),
            std::mem::take(&mut knowledge),
        )
        .map_err(|e| e.to_string())?;
        let mut teacher = ScriptedTeacher::new(seed ^ 0x5eed);
        let mut detector = KittingDetector::new(&monitor, &outcome)?;
        let report = {
            let mut sup = Supervisor::new(Box::new(&mut detector), Box::new(wd))
                .with_policy(Box::new(&mut reverse))
                .with_policy(Box::new(&mut human));
            sup.run(&mut world, &mut teacher)
        };
        let resets = std::mem::take(&mut detector.resets);
        let mut record =
            TrialRecord::new(k, seed, nominal, &world, report, detector.trace, &teacher);
        record.detector_resets = resets;
        for r in record.occurrences.iter_mut() {
            let Some(a) = r.alarm.map(|i| &record.outcomes[i].anomaly) else {
                continue;
            };
            for (name, d) in [
                ("signals only", &wd_signals),
                ("signals and skill", &wd_skill),
            ] {
                r.diagnosis_variants
                    .push((name.to_string(), d.diagnose(a).label));
            }
        }
        trials.push(record);
        knowledge = std::mem::take(&mut world.knowledge);
        // Exploration of exploration (IMP book §6.4): a branch taken more than
        // `retrain_after` times gets an introspection model of its own, trained
        // with the nominal runs plus every execution of the branch so far; from
        // the next trial on the branch is monitored like any other skill.
        let mut wanted: Vec<String> = Vec::new();
        for b in knowledge.branches.iter_mut() {
            if std::mem::take(&mut b.retrain_requested) {
                wanted.push(b.label.clone());
            }
        }
        if !wanted.is_empty() {
            let mut all = runs.clone();
            for (ti, tr) in trials.iter().enumerate() {
                // Every contiguous stretch of a branch's samples is one execution.
                let mut block: Vec<LogRow> = Vec::new();
                let mut flush = |block: &mut Vec<LogRow>| -> Result<(), String> {
                    if let Some(first) = block.first() {
                        let name = format!("trial_{ti}_{}_{:.2}", first.label, first.t);
                        all.push(run_of_log(&name, block)?);
                    }
                    block.clear();
                    Ok(())
                };
                for r in &tr.log {
                    if wanted.contains(&r.label) {
                        block.push(r.clone());
                    } else {
                        flush(&mut block)?;
                    }
                }
                flush(&mut block)?;
            }
            progress(&format!(
                "retraining the introspection models with branches {wanted:?}"
            ));
            monitor = train_monitor(&all, &p.monitor).map_err(|e| e.to_string())?;
            monitor_runs = all.clone();
            outcome = train_outcome(&all, &p.outcome).map_err(|e| e.to_string())?;
            retrained.extend(wanted);
        }
    }
    lap("evaluation", &mut timings);

    // 6. The same logged trials replayed through detector variants (paired).
    progress("replaying the logged trials through detector variants");
    let mut detector_replay = Vec::new();
    let other_spread = match p.monitor.spread {
        Spread::Moments => Spread::Robust,
        Spread::Robust => Spread::Moments,
    };
    let other = train_monitor(
        &monitor_runs,
        &MonitorParams {
            spread: other_spread,
            ..p.monitor.clone()
        },
    )
    .map_err(|e| e.to_string())?;
    for (model, spread) in [(&monitor, p.monitor.spread), (&other, other_spread)] {
        for persistence in [0.0, 0.1, 0.2] {
            let detection = Detection {
                persistence,
                ..model.params.detection()
            };
            detector_replay.push(replay::replay(
                &format!("{spread:?}, persistence {persistence:.2} s").to_lowercase(),
                &trials,
                || {
                    // Alarms are scored when raised, not held back to fill a window.
                    let mut d = KittingDetector::with_detection(model, &outcome, detection)?;
                    d.post = 0;
                    Ok(d)
                },
            )?);
        }
    }
    lap("replay", &mut timings);
    Ok(PipelineOutput {
        detector_replay,
        segmentation,
        monitor,
        outcome,
        diagnoser,
        skill_likelihood,
        nominal_training_cycles: nominal_cycles,
        diagnoser_training,
        training_alarms,
        trials,
        reverse,
        human,
        retrained_branches: retrained,
        knowledge,
        timings,
    })
}
