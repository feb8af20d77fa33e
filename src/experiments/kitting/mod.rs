//! The end-to-end IMP/SPAIR kitting pipeline on the simulated Baxter
//! (`spair kitting run`), one function per stage:
//!
//! 1. **Demonstrate** ([`demonstrate`]): the scripted demonstrator records
//!    `demos` six-object runs (kinesthetic teaching in the paper) →
//!    `DIR/demos/*.csv`.
//! 2. **Segment** ([`segment`]): the sticky HDP-VAR-HMM segments the
//!    demonstrations' IMP features; its agreement with the demonstrator's skills
//!    is reported. The primitives themselves are the demonstrator's skills
//!    (their boundaries are known in simulation), so that one primitive per
//!    skill is learned even when the sampler splits or merges a phase.
//! 3. **Learn primitives** ([`primitives`]): one DMP per skill from every
//!    execution of it in the demonstrations (joint space for free motion,
//!    Cartesian for the contact skills Pick and Place); the task graph
//!    Home → … → Reset.
//! 4. **Train the detector** ([`train::train_detector`]): the robot executes
//!    `nominal_runs` anomaly-free runs with its DMPs; a per-skill monitor
//!    (sticky HDP-VAR-HMM, `μ − cσ`) is trained on them, and a skill-outcome
//!    check ([`crate::introspect::outcome`]) for expected events that do not
//!    happen (a missed grasp looks like clean free motion to a likelihood).
//! 5. **Train the diagnoser** ([`train::train_diagnoser`]): separate anomaly
//!    runs (each type injected on every object of one run); the monitor's alarm
//!    windows, labelled with the injected type, train the per-type diagnoser.
//! 6. **Evaluate** ([`trials`]): `trials` fresh six-object trials (seeds never
//!    used for training) with injected anomalies, and `nominal_trials` without,
//!    run under the [`Supervisor`](crate::anomaly::Supervisor) with reverse
//!    execution and human interaction; the policies and what they learned carry
//!    over from trial to trial, and the introspection models are retrained
//!    between trials when a policy asked for it.
//! 7. **Replay** ([`replay`]): the logged trials through detector variants.
//!
//! Every trial is scored against the injected ground truth ([`scoring`],
//! [`evaluate`], [`summary`]).

pub mod arm;
pub mod demonstrate;
pub mod detector;
pub mod diagnose;
pub mod evaluate;
pub mod primitives;
pub mod replay;
pub mod report;
pub mod scoring;
pub mod segment;
pub mod summary;
pub mod train;
pub mod trials;

use crate::hmm::HdpVarHmmValidParams;
use crate::introspect::diagnoser::HmmDiagnoser;
use crate::introspect::{MonitorModel, MonitorParams, OutcomeModel, OutcomeValidParams, Spread};
use crate::primitive::DmpValidParams;
use crate::recovery::{HumanInteraction, ReverseExecution};
use crate::robot::RobotModel;
use crate::sim::baxter::{AnomalyKind, AnomalyRates, RunParams};
use arm::BaxterArm;
use diagnose::SkillLikelihood;
use evaluate::TrialRecord;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Errors of the kitting pipeline: the stage that failed and why.
#[derive(Debug, thiserror::Error)]
pub enum KittingError {
    /// A parameter is out of range.
    #[error("invalid kitting parameters: {0}")]
    Params(String),
    /// A stage of the pipeline failed.
    #[error("{stage}: {source}")]
    Stage {
        /// The stage (and what it was doing).
        stage: String,
        /// The cause.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

/// `map_err` adapter: an error of stage `name`.
pub(crate) fn stage<E>(name: impl Into<String>) -> impl FnOnce(E) -> KittingError
where
    E: Into<Box<dyn std::error::Error + Send + Sync>>,
{
    let stage = name.into();
    move |e| KittingError::Stage {
        stage,
        source: e.into(),
    }
}

/// Parameters of `spair kitting run`.
#[derive(Debug, Clone, Serialize)]
pub struct KittingRunParams {
    /// The simulated runs: robot URDF, base seed (every run and trial derives
    /// its own from it), sensor and control rate, physics steps per sample,
    /// objects per run, sensor noise. Its anomaly rates are unused: each stage
    /// sets its own.
    pub sim: RunParams,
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
    /// Monitor parameters.
    pub monitor: MonitorParams,
    /// Truncation of the per-type diagnoser models.
    pub diagnoser_truncation: usize,
    /// Combine the window models with the skill of the alarm
    /// ([`diagnose::SkillLikelihood`]); `false`: signals only.
    pub diagnose_with_skill: bool,
    /// Skill-outcome check parameters.
    pub outcome: OutcomeValidParams,
}

impl KittingRunParams {
    /// Defaults that finish in a few minutes on 2 cores: 50 Hz sensing with 4
    /// physics steps per sample (200 Hz physics), six objects.
    pub fn new(urdf: PathBuf, seed: u64) -> Self {
        let monitor = MonitorParams::default()
            .downsample(2)
            .window(25)
            // Debounce: 0.1 s below the threshold (5 samples at 50 Hz, half the
            // shortest injected disturbance) before an alarm. Chosen from the
            // paired replays of seeds 0–1 (same detections, fewer false alarms);
            // seed 2 is run in CI as a seed no choice was made on.
            .persistence(0.1)
            // Moments, not the robust estimator: in the paired replays of seeds
            // 0–1 the median/MAD band detected more but raised 1.8–3.5× the
            // false alarms on anomaly-free cycles (report.json, `detector_replay`).
            .spread(Spread::Moments)
            .hmm(HdpVarHmmValidParams::monitoring().with_seed(seed));
        Self {
            sim: RunParams {
                rate: 50.0,
                substeps: 4,
                ..RunParams::new(urdf, seed)
            },
            demos: 3,
            // The IMP book trained on 30 nominal runs; 12 (72 executions per
            // skill) was chosen over 4 on seeds 0–1 (docs/results-kitting.md).
            nominal_runs: 12,
            anomaly_runs: 2,
            trials: 6,
            nominal_trials: 2,
            anomalies: AnomalyRates(
                AnomalyKind::ALL
                    .iter()
                    .map(|&k| (k, if k.persistent() { 0.05 } else { 0.12 }))
                    .collect(),
            ),
            monitor,
            diagnoser_truncation: 10,
            diagnose_with_skill: true,
            outcome: OutcomeValidParams::default(),
        }
    }

    /// Check the values.
    pub fn check(&self) -> Result<(), KittingError> {
        let bad = |m: String| Err(KittingError::Params(m));
        if self.demos == 0 || self.nominal_runs == 0 || self.anomaly_runs == 0 {
            return bad("demos, nominal runs and anomaly runs must be ≥ 1".into());
        }
        if self.sim.objects == 0 || self.sim.objects > 6 {
            return bad(format!(
                "objects must be in 1..=6, got {}",
                self.sim.objects
            ));
        }
        if !(self.sim.rate > 0.0 && self.sim.rate <= 500.0) {
            return bad(format!(
                "rate must be in (0, 500] Hz, got {}",
                self.sim.rate
            ));
        }
        if self.nominal_runs * self.sim.objects < 3 {
            return bad("the monitor needs ≥ 3 nominal executions per skill".into());
        }
        self.monitor
            .checked()
            .map(|_| ())
            .map_err(|e| KittingError::Params(e.to_string()))
    }

    /// The simulated run of one stage: the shared simulation parameters with
    /// this run's seed and anomaly rates.
    pub fn run(&self, seed: u64, anomalies: AnomalyRates) -> RunParams {
        RunParams {
            seed,
            anomalies,
            ..self.sim.clone()
        }
    }

    /// The sample period of every run, s.
    pub fn sample_period(&self) -> f64 {
        1.0 / self.sim.rate
    }
}

/// Seeds of the pipeline's stages, kept apart so that no evaluation trial
/// shares a seed with a training run.
pub(crate) fn stage_seed(base: u64, stage: u64, k: usize) -> u64 {
    base.wrapping_mul(1_000_003)
        .wrapping_add(stage * 10_000)
        .wrapping_add(k as u64)
}

/// Everything the pipeline learned and measured.
pub struct PipelineOutput {
    /// Segmentation agreement with the demonstrator's skills.
    pub segmentation: segment::SegmentationSummary,
    /// The trained monitor (after any retraining).
    pub monitor: MonitorModel,
    /// The trained skill-outcome check (after any retraining).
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
    /// The human-interaction policy after all trials, with its branches and
    /// the final task graph.
    pub human: HumanInteraction<BaxterArm>,
    /// Wall-clock seconds of the stages.
    pub timings: Vec<(String, f64)>,
}

/// Run the pipeline into `out`; `progress` is told each stage.
pub fn run_pipeline(
    p: &KittingRunParams,
    out: &Path,
    progress: &dyn Fn(&str),
) -> Result<PipelineOutput, KittingError> {
    p.check()?;
    let mut timings = Vec::new();
    let clock = std::time::Instant::now();
    let mut lap = |name: &str| timings.push((name.to_string(), clock.elapsed().as_secs_f64()));

    progress("recording demonstrations");
    let demo_files = demonstrate::record_demonstrations(p, &out.join("demos"))?;
    lap("demonstrations");
    progress("segmenting demonstrations (sticky HDP-VAR-HMM)");
    let segmentation = segment::segment_demos(&demo_files, p.sim.seed)?;
    lap("segmentation");
    progress("learning DMPs");
    let chain = RobotModel::load(&p.sim.urdf)
        .and_then(|m| m.chain("base", "right_gripper"))
        .map_err(stage("robot model"))?;
    let dmps = Arc::new(primitives::SkillPrimitives {
        primitives: primitives::learn_skill_primitives(&demo_files, &DmpValidParams::default())?,
        chain,
    });
    lap("primitives");
    progress("nominal runs and monitor training");
    let detector = train::train_detector(p, &dmps)?;
    lap("monitor");
    progress("anomaly runs and diagnoser training");
    let diagnosis = train::train_diagnoser(p, &dmps, &detector)?;
    lap("diagnoser");
    let evaluation = trials::evaluate(p, &dmps, detector, &diagnosis, progress)?;
    lap("evaluation");
    progress("replaying the logged trials through detector variants");
    let detector_replay = replay::replay_variants(p, &evaluation)?;
    lap("replay");
    Ok(PipelineOutput {
        detector_replay,
        segmentation,
        retrained_branches: evaluation.detector.retrained.clone(),
        monitor: evaluation.detector.monitor,
        outcome: evaluation.detector.outcome,
        diagnoser: diagnosis.model,
        skill_likelihood: diagnosis.skills,
        nominal_training_cycles: evaluation.detector.nominal_cycles,
        diagnoser_training: diagnosis.training,
        training_alarms: diagnosis.alarms,
        trials: evaluation.trials,
        reverse: evaluation.reverse,
        human: evaluation.human,
        timings,
    })
}
