//! Stages 4 and 5: the introspection models (monitor and skill-outcome
//! check) from anomaly-free runs of the learned primitives, and the diagnoser
//! from anomaly runs.

use super::detector::{run_of_log, KittingDetector};
use super::diagnose::{held_at_start, HoldLikelihood, SkillLikelihood};
use super::scoring::{occurrences, Occurrence};
use super::{stage, stage_seed, KittingError, KittingRunParams, RobotTask};
use crate::anomaly::{Detector, World};
use crate::hmm::HdpVarHmmParams;
use crate::introspect::diagnoser::{HmmDiagnoser, LabelledWindow};
use crate::introspect::{train as train_monitor, train_outcome, MonitorModel, OutcomeModel, Run};
use crate::signal::{TimeSeries, IMP_FEATURE_NAMES};
use crate::sim::baxter::kitting::{KittingWorld, LogRow};
use crate::sim::baxter::{AnomalyKind, AnomalyRates};

/// Labelling window of the diagnoser's training runs, s: the annotator gives an
/// alarm the label of the anomaly of its cycle that began at most this long
/// before it (a training choice; the evaluation scores by [`super::scoring`]).
const LABEL_WINDOW_S: f64 = 4.0;

/// The occurrence whose label an alarm at `t` in `cycle` of a training run gets.
fn labelled_occurrence(
    events: &[crate::sim::baxter::AnomalyEvent],
    log: &[LogRow],
    cycle: usize,
    t: f64,
) -> Option<Occurrence> {
    occurrences(events, log)
        .into_iter()
        .rfind(|o| o.cycle == cycle && o.start <= t + 1e-9 && t - o.start <= LABEL_WINDOW_S)
}

/// The robot's introspection models and the runs they were trained on.
pub struct Introspection {
    /// The per-skill monitor.
    pub monitor: MonitorModel,
    /// The skill-outcome check.
    pub outcome: OutcomeModel,
    /// The anomaly-free runs of the learned primitives.
    pub nominal: Vec<Run>,
    /// The runs both models were trained on: the nominal runs and every
    /// execution of the behaviours in `retrained`.
    pub runs: Vec<Run>,
    /// Behaviours (branch labels) whose executions the models were retrained
    /// with, in the order they were asked for.
    pub retrained: Vec<String>,
    /// Successful cycles / cycles of the nominal training runs.
    pub nominal_cycles: (usize, usize),
}

impl Introspection {
    /// Retrain both models on the nominal runs plus `executions`, every
    /// execution so far of the behaviours in `retrained` (IMP book §6.4: a
    /// branch that keeps being taken gets a model of its own, and keeps it when
    /// another one is added).
    pub fn retrain(
        &mut self,
        p: &KittingRunParams,
        executions: Vec<Run>,
    ) -> Result<(), KittingError> {
        self.runs = self.nominal.clone();
        self.runs.extend(executions);
        self.monitor = train_monitor(&self.runs, &p.monitor).map_err(stage("retraining"))?;
        self.outcome = train_outcome(&self.runs, &p.outcome).map_err(stage("retraining"))?;
        Ok(())
    }
}

fn run_world(world: &mut KittingWorld) {
    while world.step().is_some() {}
}

/// Anomaly-free run `k` of the learned primitives (stage seed 2, k): its
/// successful cycles as a training run, and (successful, all) cycles. A cycle
/// whose object did not reach the container failed on its own (e.g. the
/// fingers struck the object) and is not nominal.
pub fn nominal_run(
    p: &KittingRunParams,
    task: &RobotTask,
    k: usize,
) -> Result<(Run, (usize, usize)), KittingError> {
    let seed = stage_seed(p.sim.seed, 2, k);
    let mut w = KittingWorld::new(p.run(seed, AnomalyRates::default()), task.executor.clone())
        .map_err(stage("nominal runs"))?;
    run_world(&mut w);
    let ok: Vec<LogRow> = w
        .log
        .iter()
        .filter(|r| w.placed.get(r.cycle).copied().unwrap_or(false))
        .cloned()
        .collect();
    let cycles = (w.placed.iter().filter(|p| **p).count(), w.placed.len());
    Ok((run_of_log(&format!("nominal_{k}"), &ok)?, cycles))
}

/// Execute `p.nominal_runs` anomaly-free runs with the learned primitives and
/// train the monitor and the outcome check on their successful cycles
/// ([`nominal_run`]).
pub fn train_detector(
    p: &KittingRunParams,
    task: &RobotTask,
) -> Result<Introspection, KittingError> {
    let mut runs = Vec::new();
    let mut cycles = (0usize, 0usize);
    for k in 0..p.nominal_runs {
        let (run, (ok, all)) = nominal_run(p, task, k)?;
        cycles.0 += ok;
        cycles.1 += all;
        runs.push(run);
    }
    Ok(Introspection {
        monitor: train_monitor(&runs, &p.monitor).map_err(stage("monitor"))?,
        outcome: train_outcome(&runs, &p.outcome).map_err(stage("outcome check"))?,
        nominal: runs.clone(),
        runs,
        retrained: Vec::new(),
        nominal_cycles: cycles,
    })
}

/// The trained diagnoser and what it was trained on.
pub struct Diagnosis {
    /// The per-type window models.
    pub model: HmmDiagnoser,
    /// Where each type was seen, `p(skill | type)`.
    pub skills: SkillLikelihood,
    /// Whether each type began with an object held, `p(held | type)`.
    pub hold: HoldLikelihood,
    /// Training windows per type.
    pub training: Vec<(String, usize)>,
    /// Every alarm in the anomaly runs: injected type, skill, time, matched.
    pub alarms: Vec<(String, String, f64, bool)>,
}

/// Windows and skills of the first alarm of every injected occurrence.
struct Windows {
    windows: Vec<LabelledWindow>,
    skills: Vec<(String, String)>,
    held: Vec<(String, bool)>,
    alarms: Vec<(String, String, f64, bool)>,
}

/// Run `p.anomaly_runs` runs per anomaly type (the type injected on every
/// object) under the trained detector, and train the per-type diagnoser on the
/// window of the first alarm of each occurrence.
pub fn train_diagnoser(
    p: &KittingRunParams,
    task: &RobotTask,
    detector: &Introspection,
) -> Result<Diagnosis, KittingError> {
    let mut w = Windows {
        windows: Vec::new(),
        skills: Vec::new(),
        held: Vec::new(),
        alarms: Vec::new(),
    };
    for (ti, &kind) in AnomalyKind::ALL.iter().enumerate() {
        for k in 0..p.anomaly_runs {
            let seed = stage_seed(p.sim.seed, 3, ti * 100 + k);
            let mut world = KittingWorld::new(
                p.run(seed, AnomalyRates(vec![(kind, 1.0)])),
                task.executor.clone(),
            )
            .map_err(stage("anomaly runs"))?;
            run_world(&mut world);
            collect_windows(p, kind, k, &world, detector, &mut w)?;
        }
    }
    let mut training: Vec<(String, usize)> = Vec::new();
    for win in &w.windows {
        match training.iter_mut().find(|(l, _)| *l == win.label) {
            Some(e) => e.1 += 1,
            None => training.push((win.label.clone(), 1)),
        }
    }
    let hp = HdpVarHmmParams::default()
        .truncation(p.diagnoser_truncation)
        .seed(p.sim.seed);
    let model =
        HmmDiagnoser::train(&w.windows, "time", &hp, &p.diagnoser).map_err(stage("diagnoser"))?;
    let classes: Vec<String> = model.classes.iter().map(|c| c.label.clone()).collect();
    Ok(Diagnosis {
        skills: SkillLikelihood::fit(&w.skills, &classes),
        hold: HoldLikelihood::fit(&w.held, &classes),
        model,
        training,
        alarms: w.alarms,
    })
}

/// Replay one anomaly run's log through a fresh detector; the window of the
/// first alarm credited to each occurrence becomes a training window.
fn collect_windows(
    p: &KittingRunParams,
    kind: AnomalyKind,
    k: usize,
    world: &KittingWorld,
    models: &Introspection,
    w: &mut Windows,
) -> Result<(), KittingError> {
    let dt = p.sample_period();
    let mut det = KittingDetector::new(&models.monitor, &models.outcome)?;
    let mut credited: Vec<(usize, u64)> = Vec::new();
    for row in &world.log {
        let Some(a) = det.observe(row.observation()) else {
            continue;
        };
        let matched = labelled_occurrence(&world.events, &world.log, row.cycle, a.time);
        w.alarms.push((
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
        let Some(label) = matched else {
            continue;
        };
        let n = a.window.len();
        let series = TimeSeries::new(
            (0..n).map(|i| i as f64 * dt).collect(),
            IMP_FEATURE_NAMES.iter().map(|s| s.to_string()).collect(),
            a.window.iter().flatten().copied().collect(),
        )
        .map_err(stage("diagnoser window"))?;
        w.windows.push(LabelledWindow {
            name: format!("{}_{k}_t{:.2}", kind.name(), a.time),
            series,
            label: label.kind.name().to_string(),
        });
        w.skills
            .push((label.kind.name().to_string(), a.skill.clone()));
        if let Some(held) = held_at_start(&a.window, &a.columns) {
            w.held.push((label.kind.name().to_string(), held));
        }
    }
    Ok(())
}
