//! Navigation recovery learned from demonstrations (Del Duchetto, Kucukyilmaz,
//! Iocchi & Hanheide, RA-L 2018) behind the shared anomaly interface:
//!
//! * [`GpFailureDetector`] — a [`Detector`]: binary GP classification (Laplace,
//!   linear kernel, [`crate::gp::GpClassifier`]) of the stacked virtual-scan
//!   window; it fires when the predicted failure probability exceeds 0.78 (the
//!   authors' threshold). Every failure the operator signals adds positive
//!   windows (at the signal and up to `positive_span` before it) and negative
//!   windows from the nominal part of the edge (`negative_gap` or more before
//!   it); every rejected detection adds a negative ([`Detector::learn`]).
//!   Inputs are standardised with the training set's mean and deviation; the
//!   kernel is `1 + s² x·x'/D` with `s` chosen from {0.3, 1, 3, 10} by the
//!   Laplace evidence (GPML Eq. 3.32).
//! * [`NavGpRecovery`] — a [`RecoveryPolicy`] over any [`MobileBase`] (the
//!   capability "drive a command, read the scan window"): per place
//!   (topological edge), sparse GP regression (Titsias 2009 variational bound,
//!   [`crate::gp::SparseGp`], m inducing inputs) with a squared-exponential
//!   kernel from the window to `(v, ω)` on every demonstration sample,
//!   length-scale, signal and noise by maximising the bound. It drives step by step
//!   while the normalised predictive variance passes the [`VarianceGate`] (the
//!   paper's Eq. 3, latent + σ_n² below τ = 0.03, or the latent variance below
//!   the calibrated [`effective_tau`]); when it fails the gate before the robot
//!   made progress, it asks the operator for a
//!   demonstration ([`Human::demonstrate`]), which joins the training set (or
//!   escalates when asking is off). After progress it hands control back to the
//!   navigation stack.
//! * [`PlaceDiagnoser`] — one failure kind per place: the label is the place
//!   ([`place_of`] the edge: both directions of a door are one place).

mod base;
mod detector;

pub use base::{MobileBase, NavDemonstration, VelocityCommand};
pub use detector::{DetectorParams, GpFailureDetector};

use super::reverse::not_started;
use crate::anomaly::{
    Anomaly, Attempt, Detector, Diagnoser, Diagnosis, Human, Nature, Outcome, RecoveryPolicy, Tick,
};
use crate::gp::{GpError, SparseGp, SparseGpParams, SquaredExponential};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One failure kind per place: the diagnosis is the edge (persistent: the
/// robot must change its motion there).
#[derive(Debug, Clone, Copy, Default)]
pub struct PlaceDiagnoser;

impl Diagnoser for PlaceDiagnoser {
    fn diagnose(&self, anomaly: &Anomaly) -> Diagnosis {
        Diagnosis::new(place_of(&anomaly.skill), 1.0, Nature::Persistent)
    }
}

/// The place of an edge `a->b`: its two ends, sorted, `a-b` (both directions
/// of a door are one place; the scans tell the directions apart).
pub fn place_of(skill: &str) -> String {
    let mut ends: Vec<&str> = skill.split("->").collect();
    ends.sort_unstable();
    ends.join("-")
}

/// How the regressor's predictive variance decides whether the policy may act.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VarianceGate {
    /// Del Duchetto et al. (RA-L 2018, Eq. 3): the predictive variance of a
    /// new observation, latent variance plus σ_n², on normalised outputs,
    /// below τ (0.03).
    Paper,
    /// The latent variance below [`effective_tau`]: τ raised to a quantile
    /// of the regressor's leave-one-out latent variances (spair's variant).
    #[default]
    Calibrated,
}

impl std::str::FromStr for VarianceGate {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "paper" => Ok(Self::Paper),
            "calibrated" => Ok(Self::Calibrated),
            _ => Err(format!("unknown variance gate `{s}` (paper | calibrated)")),
        }
    }
}

/// Parameters of the GP recovery policy.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NavGpParams {
    /// Scans per window (10 doors, 20 corners).
    pub window: usize,
    /// Variance threshold τ on normalised outputs (0.03).
    pub tau: f64,
    /// Keep every `stride`-th step of a demonstration for training (3).
    pub stride: usize,
    /// Inducing inputs of the sparse regressor (300; every training sample
    /// is used, the fit costs O(n m²); with 100 the corner recovery fell from
    /// 0.55 to 0.35 at 35 demonstrations, see docs/results-navigation.md).
    pub n_inducing: usize,
    /// Longest autonomous recovery, steps (400 = 40 s).
    pub max_steps: usize,
    /// Steps of near-zero command after which the recovery hands back (10).
    pub settle_steps: usize,
    /// Distance driven before a variance rise hands back instead of asking, m (0.3).
    pub min_progress: f64,
    /// Ask the operator for a demonstration when unsure (else escalate).
    pub ask_human: bool,
    /// L-BFGS iterations of the marginal-likelihood maximisation (60).
    pub max_iters: u64,
    /// Quantile of the leave-one-out variances for [`effective_tau`] (0.95).
    pub tau_quantile: f64,
    /// Which variance is compared with which threshold (calibrated).
    pub gate: VarianceGate,
}

impl Default for NavGpParams {
    fn default() -> Self {
        Self {
            window: 10,
            tau: 0.03,
            stride: 3,
            n_inducing: 300,
            max_steps: 400,
            settle_steps: 10,
            min_progress: 0.3,
            ask_human: true,
            max_iters: 60,
            tau_quantile: 0.95,
            gate: VarianceGate::Calibrated,
        }
    }
}

impl NavGpParams {
    /// Validate (window, stride, inducing inputs and steps ≥ 1; τ finite and
    /// > 0; the quantile in [0, 1]; the progress distance finite and ≥ 0).
    pub fn check(&self) -> Result<(), GpError> {
        let bad = |name, value: usize, reason| {
            Err(GpError::InvalidParam {
                name,
                value: value as f64,
                reason,
            })
        };
        for (name, v) in [
            ("window", self.window),
            ("stride", self.stride),
            ("n_inducing", self.n_inducing),
            ("max_steps", self.max_steps),
        ] {
            if v == 0 {
                return bad(name, v, "must be >= 1");
            }
        }
        let checks = [
            ("tau", self.tau, self.tau.is_finite() && self.tau > 0.0),
            (
                "tau_quantile",
                self.tau_quantile,
                (0.0..=1.0).contains(&self.tau_quantile),
            ),
            (
                "min_progress",
                self.min_progress,
                self.min_progress.is_finite() && self.min_progress >= 0.0,
            ),
        ];
        for (name, value, ok) in checks {
            if !ok {
                return Err(GpError::InvalidParam {
                    name,
                    value,
                    reason: "out of range (see NavGpParams::check)",
                });
            }
        }
        Ok(())
    }
}

/// Demonstrations and the fitted regressor of one place.
#[derive(Debug, Clone, Default)]
pub struct PlaceModel {
    /// Demonstrations, in the order given.
    pub demonstrations: Vec<NavDemonstration>,
    /// The regressor (fitted on all demonstrations).
    pub gp: Option<SparseGp<SquaredExponential>>,
    /// Variance threshold in force for this place (see [`effective_tau`]).
    pub tau: f64,
}

/// The variance threshold of a fitted regressor: the paper's τ, raised to the
/// `tau_quantile` quantile of the regressor's leave-one-out latent variances at
/// its own training inputs ([`SparseGp::loo_variances`]) when that is
/// larger. With a human's command noise the evidence puts σ_n high, and the
/// variance even at demonstrated states exceeds τ = 0.03; the threshold then
/// means "as familiar as a demonstrated state would be, were it not in the
/// training set". Computed from the training data only.
pub fn effective_tau(gp: &SparseGp<SquaredExponential>, tau: f64, tau_quantile: f64) -> f64 {
    let mut v = gp.loo_variances().to_vec();
    if v.is_empty() {
        return tau;
    }
    v.sort_by(f64::total_cmp);
    let i = ((v.len() - 1) as f64 * tau_quantile.clamp(0.0, 1.0)).round() as usize;
    tau.max(v[i])
}

/// What the policy did, for reports.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct NavGpStats {
    /// Autonomous recoveries started.
    pub recoveries: usize,
    /// Steps driven by the GP.
    pub gp_steps: usize,
    /// Demonstrations asked for.
    pub demonstrations_asked: usize,
    /// Escalations (variance above τ, not allowed to ask).
    pub escalations: usize,
    /// Paths driven by the GP (true positions), with their place.
    pub recovered_paths: Vec<(String, Vec<(f64, f64)>)>,
}

/// The GP recovery policy.
#[derive(Debug, Clone, Default)]
pub struct NavGpRecovery {
    /// Parameters.
    pub params: NavGpParams,
    /// Per-place models.
    pub places: BTreeMap<String, PlaceModel>,
    /// Statistics.
    pub stats: NavGpStats,
    /// The GP-driven recovery under way.
    running: Option<GpDrive>,
}

/// Median pairwise distance of (at most 200) rows: the starting length-scale.
fn median_distance(x: &[Vec<f64>]) -> f64 {
    let step = (x.len() / 200).max(1);
    let rows: Vec<&Vec<f64>> = x.iter().step_by(step).collect();
    let mut d = Vec::new();
    for i in 0..rows.len() {
        for j in i + 1..rows.len() {
            let s: f64 = rows[i]
                .iter()
                .zip(rows[j])
                .map(|(a, b)| (a - b).powi(2))
                .sum();
            d.push(s.sqrt());
        }
    }
    if d.is_empty() {
        return 1.0;
    }
    d.sort_by(f64::total_cmp);
    d[d.len() / 2].max(1e-3)
}

/// A GP-driven recovery under way.
#[derive(Debug, Clone)]
struct GpDrive {
    /// The place's regressor and variance threshold.
    gp: SparseGp<SquaredExponential>,
    tau: f64,
    place: String,
    /// Edge index at the start: a new one means its goal was reached.
    edge: usize,
    /// Positions driven, from the start.
    path: Vec<(f64, f64)>,
    /// Distance driven, m.
    driven: f64,
    /// Commands driven so far.
    steps: usize,
    /// Consecutive near-zero commands.
    settled: usize,
}

/// Why a GP-driven recovery stopped.
enum GpEnd {
    /// The goal was reached or the commands settled: hand back (what happened).
    HandBack(String),
    /// The regressor could not go on (why).
    Unsure(String),
    /// `max_steps` passed.
    OutOfSteps,
}

impl GpDrive {
    /// Drive one control step with the regressor's mean command, if its
    /// variance is below `tau`; `Some` when the recovery ends (the edge's goal
    /// reached, the commands settled near zero, `max_steps` passed, or unsure).
    fn step<W: MobileBase>(
        &mut self,
        p: &NavGpParams,
        world: &mut W,
        gp_steps: &mut usize,
    ) -> Option<GpEnd> {
        if self.steps >= p.max_steps {
            return Some(GpEnd::OutOfSteps);
        }
        let step = self.steps;
        let Some(f) = world.scan_window(p.window) else {
            return Some(GpEnd::Unsure("no feature window".to_string()));
        };
        let Ok((mean, latent)) = self.gp.predict_one(&f) else {
            return Some(GpEnd::Unsure("prediction failed".to_string()));
        };
        let var = match p.gate {
            VarianceGate::Paper => latent + self.gp.noise_std().powi(2),
            VarianceGate::Calibrated => latent,
        };
        if var >= self.tau {
            let tau = self.tau;
            return Some(GpEnd::Unsure(format!(
                "variance {var:.3} > τ = {tau:.3} after {step} steps"
            )));
        }
        let cmd = VelocityCommand::new(mean[0], mean[1]);
        let before = world.position();
        world.drive_command(cmd);
        *gp_steps += 1;
        let now = world.position();
        self.driven += (now.0 - before.0).hypot(now.1 - before.1);
        self.path.push(now);
        self.steps += 1;
        if world.edge_index() != self.edge || world.route_finished() {
            let place = &self.place;
            return Some(GpEnd::HandBack(format!(
                "GP reached the goal of {place} in {} steps",
                step + 1
            )));
        }
        self.settled = if cmd.v.abs() < 0.03 && cmd.w.abs() < 0.05 {
            self.settled + 1
        } else {
            0
        };
        if self.settled >= p.settle_steps {
            return Some(GpEnd::HandBack(format!(
                "GP settled after {} steps; navigation resumes",
                step + 1
            )));
        }
        (self.steps >= p.max_steps).then_some(GpEnd::OutOfSteps)
    }
}

impl NavGpRecovery {
    /// Name in reports.
    pub const NAME: &'static str = "nav_gp";

    /// A policy without demonstrations.
    pub fn new(params: NavGpParams) -> Self {
        Self {
            params,
            ..Self::default()
        }
    }

    /// Training rows of a set of demonstrations: the last `window` scans of each
    /// recorded window, every `stride`-th step (all of them).
    pub fn training_set(
        demos: &[NavDemonstration],
        window: usize,
        stride: usize,
        n_rays: usize,
    ) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        let (mut x, mut y) = (Vec::new(), Vec::new());
        let take = window * n_rays;
        for d in demos {
            for (f, c) in d.features.iter().zip(&d.commands).step_by(stride.max(1)) {
                if f.len() >= take {
                    x.push(f[f.len() - take..].to_vec());
                    y.push(vec![c.v, c.w]);
                }
            }
        }
        (x, y)
    }

    /// Fit a sparse regressor on demonstrations (the bound maximised from the
    /// median-distance length-scale, σ_f = 1, σ_n = 0.1 on normalised outputs;
    /// `n_inducing` inducing inputs by k-means++, seed 0); returns it with its
    /// [`effective_tau`].
    pub fn fit_demonstrations(
        &self,
        demos: &[NavDemonstration],
        n_rays: usize,
    ) -> Result<(SparseGp<SquaredExponential>, f64), GpError> {
        let p = &self.params;
        p.check()?;
        let (x, y) = Self::training_set(demos, p.window, p.stride, n_rays);
        if x.len() < 2 {
            return Err(GpError::InvalidData(
                "fewer than two demonstration samples".into(),
            ));
        }
        let gp = SparseGpParams::squared_exponential()
            .n_inducing(self.params.n_inducing)
            .length_scale(median_distance(&x))
            .signal_std(1.0)
            .noise_std(0.1)
            .variance_threshold(self.params.tau)
            .max_iters(self.params.max_iters)
            .fit(&x, &y)?;
        let tau = match self.params.gate {
            VarianceGate::Paper => self.params.tau,
            VarianceGate::Calibrated => {
                effective_tau(&gp, self.params.tau, self.params.tau_quantile)
            }
        };
        Ok((gp, tau))
    }

    /// Add a demonstration for its place and refit that place's regressor.
    pub fn add_demonstration(
        &mut self,
        demo: NavDemonstration,
        n_rays: usize,
    ) -> Result<(), GpError> {
        let skill = place_of(&demo.skill);
        let mut demos = self
            .places
            .get(&skill)
            .map(|p| p.demonstrations.clone())
            .unwrap_or_default();
        demos.push(demo);
        let (gp, tau) = self.fit_demonstrations(&demos, n_rays)?;
        self.places.insert(
            skill,
            PlaceModel {
                demonstrations: demos,
                gp: Some(gp),
                tau,
            },
        );
        Ok(())
    }

    /// Replace a place's demonstrations and regressor.
    pub fn set_place(
        &mut self,
        place: &str,
        demos: Vec<NavDemonstration>,
        gp: SparseGp<SquaredExponential>,
        tau: f64,
    ) {
        self.places.insert(
            place.to_string(),
            PlaceModel {
                demonstrations: demos,
                gp: Some(gp),
                tau,
            },
        );
    }

    /// The attempt of a finished GP drive: hand back, or ask for a
    /// demonstration when the regressor was unsure before making progress.
    fn finish<W: MobileBase>(
        &mut self,
        run: GpDrive,
        end: GpEnd,
        (anomaly, diagnosis): (&Anomaly, &Diagnosis),
        world: &mut W,
        human: &mut dyn Human<W>,
    ) -> Attempt {
        self.stats.recovered_paths.push((run.place, run.path));
        match end {
            GpEnd::HandBack(action) => {
                world.hand_back();
                Attempt::Resolved { action }
            }
            GpEnd::Unsure(why) if run.driven >= self.params.min_progress => {
                world.hand_back();
                Attempt::Resolved {
                    action: format!(
                        "GP drove {:.2} m, then {why}; navigation resumes",
                        run.driven
                    ),
                }
            }
            GpEnd::Unsure(why) => self.ask(world, human, anomaly, diagnosis, why),
            GpEnd::OutOfSteps => {
                world.hand_back();
                Attempt::Failed {
                    action: format!("GP drove {} steps without finishing", self.params.max_steps),
                }
            }
        }
    }

    fn ask<W: MobileBase>(
        &mut self,
        world: &mut W,
        human: &mut dyn Human<W>,
        anomaly: &Anomaly,
        diagnosis: &Diagnosis,
        why: String,
    ) -> Attempt {
        if !self.params.ask_human {
            self.stats.escalations += 1;
            return Attempt::Escalate { reason: why };
        }
        self.stats.demonstrations_asked += 1;
        let n_rays = world.scan_rays();
        match human.demonstrate(world, anomaly, diagnosis) {
            Some(demo) => {
                let reached = demo.reached;
                let steps = demo.commands.len();
                if let Err(e) = self.add_demonstration(demo, n_rays) {
                    return Attempt::Failed {
                        action: format!("demonstration not learned: {e}"),
                    };
                }
                world.hand_back();
                if reached {
                    Attempt::Resolved {
                        action: format!("demonstration ({steps} steps; {why})"),
                    }
                } else {
                    Attempt::Failed {
                        action: format!("demonstration did not reach the goal ({why})"),
                    }
                }
            }
            None => Attempt::Escalate {
                reason: format!("{why}; no demonstration given"),
            },
        }
    }
}

impl<W: MobileBase> RecoveryPolicy<W> for NavGpRecovery {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn handles(&self, _diagnosis: &Diagnosis) -> bool {
        true
    }

    /// Take the place's regressor (or ask for a first demonstration when
    /// there is none); the ticks then drive with it.
    fn start(
        &mut self,
        anomaly: &Anomaly,
        diagnosis: &Diagnosis,
        world: &mut W,
        human: &mut dyn Human<W>,
        _detector: &mut dyn Detector,
    ) -> Tick {
        let place = diagnosis.label.clone();
        let Some((gp, tau)) = self
            .places
            .get(&place)
            .and_then(|m| m.gp.clone().map(|g| (g, m.tau)))
        else {
            let why = format!("no model for {place}");
            return Tick::Done(self.ask(world, human, anomaly, diagnosis, why));
        };
        self.stats.recoveries += 1;
        self.running = Some(GpDrive {
            gp,
            tau,
            place,
            edge: world.edge_index(),
            path: vec![world.position()],
            driven: 0.0,
            steps: 0,
            settled: 0,
        });
        Tick::Running
    }

    /// One velocity command from the regressor (see [`NavGpRecovery`]).
    fn tick(
        &mut self,
        anomaly: &Anomaly,
        diagnosis: &Diagnosis,
        world: &mut W,
        human: &mut dyn Human<W>,
        _detector: &mut dyn Detector,
    ) -> Tick {
        let p = self.params;
        let Some(run) = self.running.as_mut() else {
            return Tick::Done(not_started());
        };
        let Some(end) = run.step(&p, world, &mut self.stats.gp_steps) else {
            return Tick::Running;
        };
        let Some(run) = self.running.take() else {
            return Tick::Done(not_started());
        };
        Tick::Done(self.finish(run, end, (anomaly, diagnosis), world, human))
    }

    /// Stop driving (the path so far is recorded) and hand back.
    fn cancel(&mut self, world: &mut W) {
        if let Some(run) = self.running.take() {
            self.stats.recovered_paths.push((run.place, run.path));
            world.hand_back();
        }
    }

    fn learn(&mut self, _outcome: &Outcome) {}
}
