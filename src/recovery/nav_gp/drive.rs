//! One GP-driven recovery under way ([`GpDrive`]): the regressor's mean
//! command every control step, the variance gate until the robot has made
//! progress, and the hand-back when the stack can take over.

use super::base::{MobileBase, VelocityCommand};
use super::{FittedPlace, ValidNavGpParams, VarianceGate};

/// Below this linear speed (m/s) a command is "still" (settle rule).
const STILL_V: f64 = 0.03;
/// Below this angular speed (rad/s) a command is "still".
const STILL_W: f64 = 0.05;
/// A step commanding at least [`STILL_V`] that moves the robot less than this
/// (m) is blocked (the bumper stopped the base).
const BLOCKED_MOVE: f64 = 1e-3;

/// A GP-driven recovery under way.
#[derive(Debug, Clone)]
pub(super) struct GpDrive {
    /// The place's regressor, input map and variance threshold.
    pub fitted: FittedPlace,
    /// The place (diagnosis label).
    pub place: String,
    /// Edge index at the start: a new one means its goal was reached.
    pub edge: usize,
    /// Positions driven, from the start.
    pub path: Vec<(f64, f64)>,
    /// Distance driven, m.
    pub driven: f64,
    /// Commands driven so far.
    pub steps: usize,
    /// Consecutive near-zero commands.
    pub settled: usize,
    /// Consecutive steps commanding motion without moving (a bumper stop).
    pub blocked: usize,
}

/// Why a GP-driven recovery stopped.
pub(super) enum GpEnd {
    /// The goal was reached, the stack can take over, or the commands
    /// settled: hand back (what happened).
    HandBack(String),
    /// The regressor could not go on (why).
    Unsure(String),
    /// `max_steps` passed.
    OutOfSteps,
}

impl GpDrive {
    /// Drive one control step with the regressor's mean command; `Some` when
    /// the recovery ends. Before `min_progress` m the normalised variance must
    /// pass the gate (else unsure: ask or escalate); after it the learned
    /// commands are kept until the stack can take over
    /// ([`MobileBase::can_hand_back`]), the edge's goal is reached, the
    /// commands settle near zero, the base is blocked (moving commands
    /// without motion) for `settle_steps`, or `max_steps` pass.
    pub fn step<W: MobileBase>(
        &mut self,
        p: &ValidNavGpParams,
        world: &mut W,
        gp_steps: &mut usize,
    ) -> Option<GpEnd> {
        if self.steps >= p.max_steps() {
            return Some(GpEnd::OutOfSteps);
        }
        let step = self.steps;
        let Some(f) = self.fitted.input.of_world(world) else {
            return Some(GpEnd::Unsure("no feature window".to_string()));
        };
        let Ok((mean, latent)) = self.fitted.gp.predict_one(&f) else {
            return Some(GpEnd::Unsure("prediction failed".to_string()));
        };
        let var = match p.gate() {
            VarianceGate::Paper => latent + self.fitted.gp.noise_std().powi(2),
            VarianceGate::Calibrated => latent,
        };
        if self.driven < p.min_progress() && var >= self.fitted.tau {
            let tau = self.fitted.tau;
            return Some(GpEnd::Unsure(format!(
                "variance {var:.3} > τ = {tau:.3} after {step} steps"
            )));
        }
        let cmd = VelocityCommand::new(mean[0], mean[1]);
        let before = world.position();
        world.drive_command(cmd);
        *gp_steps += 1;
        let now = world.position();
        let moved = (now.0 - before.0).hypot(now.1 - before.1);
        self.driven += moved;
        self.path.push(now);
        self.steps += 1;
        self.blocked = if cmd.v.abs() >= STILL_V && moved < BLOCKED_MOVE {
            self.blocked + 1
        } else {
            0
        };
        self.after_step(p, world, cmd)
    }

    /// The end conditions checked after a step.
    fn after_step<W: MobileBase>(
        &mut self,
        p: &ValidNavGpParams,
        world: &W,
        cmd: VelocityCommand,
    ) -> Option<GpEnd> {
        let steps = self.steps;
        if world.edge_index() != self.edge || world.route_finished() {
            let place = &self.place;
            return Some(GpEnd::HandBack(format!(
                "GP reached the goal of {place} in {steps} steps"
            )));
        }
        if self.driven >= p.min_progress() && world.can_hand_back() {
            return Some(GpEnd::HandBack(format!(
                "GP drove {:.2} m in {steps} steps, the plan ahead is clear; navigation resumes",
                self.driven
            )));
        }
        self.settled = if cmd.v.abs() < STILL_V && cmd.w.abs() < STILL_W {
            self.settled + 1
        } else {
            0
        };
        if self.settled >= p.settle_steps() {
            return Some(GpEnd::HandBack(format!(
                "GP settled after {steps} steps; navigation resumes"
            )));
        }
        if self.blocked >= p.settle_steps() {
            return Some(GpEnd::HandBack(format!(
                "GP blocked (commanding motion without moving) after {steps} steps; navigation resumes"
            )));
        }
        (self.steps >= p.max_steps()).then_some(GpEnd::OutOfSteps)
    }
}
