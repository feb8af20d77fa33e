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
    /// Progress before the stack may take over and the gate stops judging:
    /// `min_progress`, or the distance to the edge's goal at the start when
    /// that is shorter (a robot stopped near its goal cannot drive further
    /// towards it), m.
    pub progress_needed: f64,
    /// Commands driven so far.
    pub steps: usize,
    /// Consecutive near-zero commands.
    pub settled: usize,
    /// Consecutive steps commanding motion without moving (a bumper stop).
    pub blocked: usize,
    /// The learned commands driven (not stopped by the bumper) and the
    /// distance each moved, oldest first: what a back-off retraces.
    pub history: Vec<(VelocityCommand, f64)>,
    /// The back-off under way.
    pub backing: Option<BackOff>,
    /// Back-offs started.
    pub back_offs: usize,
}

/// A back-off from a bumper contact ([`GpDrive::step`]): the learned commands
/// undone in reverse order, then straight back, until the robot is the
/// back-off distance from the contact.
#[derive(Debug, Clone)]
pub(super) struct BackOff {
    /// Where the bumper stopped the base.
    pub from: (f64, f64),
    /// Commands still to drive, the next one last.
    pub queue: Vec<VelocityCommand>,
}

impl BackOff {
    /// The back-off from a contact at `from`: the most recent commands of
    /// `history` whose moves add up to `dist` (or all), each undone as
    /// `n = ⌈|v| / speed⌉` steps of `(-v/n, -ω/n)` — for a differential drive
    /// the same arc driven backwards at most at `speed` — removed from the
    /// history.
    pub fn retrace(
        history: &mut Vec<(VelocityCommand, f64)>,
        from: (f64, f64),
        dist: f64,
        speed: f64,
    ) -> Self {
        let mut undo = Vec::new();
        let mut undone = 0.0;
        while undone < dist {
            let Some((cmd, moved)) = history.pop() else {
                break;
            };
            undone += moved;
            let n = (cmd.v.abs() / speed).ceil().max(1.0);
            let back = VelocityCommand::new(-cmd.v / n, -cmd.w / n);
            undo.extend(std::iter::repeat_n(back, n as usize));
        }
        undo.reverse();
        Self { from, queue: undo }
    }

    /// The next back-off command at `here`: `None` once the robot is `dist`
    /// from the contact; straight back at `speed` after the retraced ones.
    fn next(&mut self, here: (f64, f64), dist: f64, speed: f64) -> Option<VelocityCommand> {
        if (here.0 - self.from.0).hypot(here.1 - self.from.1) >= dist {
            return None;
        }
        Some(
            self.queue
                .pop()
                .unwrap_or(VelocityCommand::new(-speed, 0.0)),
        )
    }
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
    /// commands settle near zero, the base is blocked (bumper stops, or moving
    /// commands without motion) for `settle_steps`, or `max_steps` pass. A bumper stop
    /// of a learned command starts a back-off ([`BackOff`], at most
    /// `max_back_offs` per drive): the robot retraces its learned commands,
    /// then backs straight up, until it is `back_off` m from the contact or
    /// the bumper stops it again; then the learned commands resume from there
    /// (a new approach from a free pose; the gate, which judged the failure
    /// state this drive started from, does not judge the states after a
    /// back-off).
    pub fn step<W: MobileBase>(
        &mut self,
        p: &ValidNavGpParams,
        world: &mut W,
        gp_steps: &mut usize,
    ) -> Option<GpEnd> {
        if self.steps >= p.max_steps() {
            return Some(GpEnd::OutOfSteps);
        }
        if let Some(cmd) = self.back_off_command(p, world) {
            return self.drive(p, world, cmd, gp_steps);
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
        if self.driven < self.progress_needed && self.back_offs == 0 && var >= self.fitted.tau {
            let tau = self.fitted.tau;
            return Some(GpEnd::Unsure(format!(
                "variance {var:.3} > τ = {tau:.3} after {step} steps"
            )));
        }
        let cmd = VelocityCommand::new(mean[0], mean[1]);
        self.drive(p, world, cmd, gp_steps)
    }

    /// The back-off's next command, or `None` when the learned commands
    /// drive (no back-off under way, or it has ended: backed off far enough
    /// or stopped by the bumper again).
    fn back_off_command<W: MobileBase>(
        &mut self,
        p: &ValidNavGpParams,
        world: &W,
    ) -> Option<VelocityCommand> {
        let backing = self.backing.as_mut()?;
        let cmd = backing.next(world.position(), p.back_off(), p.back_off_speed());
        if cmd.is_none() {
            self.backing = None;
        }
        cmd
    }

    /// Drive one command (learned, or a back-off's) and book-keep: distance
    /// driven (a back-off's does not count as progress), the path, the
    /// retrace history, blocked steps; a bumper stop of a learned command
    /// starts a back-off while `max_back_offs` allow.
    fn drive<W: MobileBase>(
        &mut self,
        p: &ValidNavGpParams,
        world: &mut W,
        cmd: VelocityCommand,
        gp_steps: &mut usize,
    ) -> Option<GpEnd> {
        let backing = self.backing.is_some();
        let before = world.position();
        world.drive_command(cmd);
        *gp_steps += 1;
        let now = world.position();
        let moved = (now.0 - before.0).hypot(now.1 - before.1);
        self.path.push(now);
        self.steps += 1;
        if backing {
            (self.blocked, self.settled) = (0, 0);
            if world.bumped() {
                self.backing = None;
            }
            return self.reached(world).or_else(|| self.out_of_steps(p));
        }
        self.driven += moved;
        if world.bumped() && self.back_offs < p.max_back_offs() {
            self.back_offs += 1;
            self.blocked = 0;
            self.backing = Some(BackOff::retrace(
                &mut self.history,
                now,
                p.back_off(),
                p.back_off_speed(),
            ));
            return self.after_step(p, world, cmd);
        }
        if !world.bumped() {
            self.history.push((cmd, moved));
        }
        self.blocked = if world.bumped() || (cmd.v.abs() >= STILL_V && moved < BLOCKED_MOVE) {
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
        if let Some(end) = self.reached(world) {
            return Some(end);
        }
        let steps = self.steps;
        if self.driven >= self.progress_needed && world.can_hand_back() {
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
        self.out_of_steps(p)
    }

    /// The edge's goal was reached, or the route ended: hand back.
    fn reached<W: MobileBase>(&self, world: &W) -> Option<GpEnd> {
        let what = if world.edge_index() != self.edge {
            "GP reached the goal of"
        } else if world.route_finished() {
            "the route ended (time limit) during the GP's drive on"
        } else {
            return None;
        };
        Some(GpEnd::HandBack(format!(
            "{what} {} in {} steps",
            self.place, self.steps
        )))
    }

    /// `max_steps` have been driven.
    fn out_of_steps(&self, p: &ValidNavGpParams) -> Option<GpEnd> {
        (self.steps >= p.max_steps()).then_some(GpEnd::OutOfSteps)
    }
}
