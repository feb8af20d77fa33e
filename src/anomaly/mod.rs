//! # The shared anomaly interface
//!
//! Every introspection and recovery behaviour of spair — manipulation on the
//! simulated Baxter, navigation on the simulated Scitos, or a real robot — goes
//! through the same five steps and the same few types:
//!
//! ```text
//!            ┌──────────── learn from the outcome ────────────┐
//!            ▼                                                │
//! World ─► Detector ─► (Human confirms) ─► Diagnoser ─► RecoveryPolicy ─► World
//! step()   observe()     confirm()          diagnose()   start(), tick()… / escalate
//! ```
//!
//! | step | type / trait | manipulation (IMP/SPAIR) | navigation (Del Duchetto et al. 2018) |
//! |---|---|---|---|
//! | detect | [`Detector`] → [`Anomaly`] | per-skill HMM log-likelihood below `μ − cσ` ([`crate::introspect::MonitorRunner`]) | GP classifier on the virtual-scan window, p > 0.78 |
//! | confirm | [`Human::confirm`] | (the operator trusts the monitor) | operator confirms or rejects; a rejection is a negative example ([`Detector::learn`]) |
//! | diagnose | [`Diagnoser`] → [`Diagnosis`] | per-type HMM likelihoods; accidental vs persistent | one failure kind per place |
//! | recover | [`RecoveryPolicy::start`], [`RecoveryPolicy::tick`] → [`Tick`] → [`Attempt`] | reverse execution; human demonstration of a new branch | GP regressor drives while its variance is low |
//! | escalate | [`Attempt::Escalate`] | after two failed reversals, ask a human | variance above τ, ask for a demonstration |
//! | learn | [`RecoveryPolicy::learn`] ← [`Outcome`] | Dirichlet–multinomial counts of successful reverse targets; new task-graph branch | the demonstration joins the GP's training set |
//!
//! The [`Supervisor`] owns the loop: it steps the [`World`], feeds the detector,
//! and on an alarm asks the human to confirm, diagnoses, runs the first policy that
//! handles the diagnosis tick by tick (within a budget of ticks, cancelling it
//! when the budget runs out or the human stops it), follows escalations to the
//! next policy, records the
//! [`Outcome`] and lets every policy that acted learn from the [`Outcome`].
//!
//! The human is a role behind the [`Human`] trait: in simulation a scripted
//! teacher answers (it knows the ground truth), on a robot a person would. What a
//! demonstration *is* depends on the world ([`World::Demonstration`]: a joint
//! trajectory for the arm, a teleoperated velocity sequence for the base), so the
//! trait is generic over the world and neither side needs special cases.
//!
//! Where a policy needs a capability of the world (going back to an earlier
//! primitive, asking for the current route), it states it as a trait bound on `W`
//! (see [`crate::recovery`]), so one policy serves every world that offers it.

mod supervisor;
mod types;

pub use supervisor::{Supervisor, SupervisorReport};
pub use types::{Anomaly, AnomalySource, Attempt, Diagnosis, Nature, Observation, Outcome, Sample};

/// An online detector: fed one observation at a time.
pub trait Detector {
    /// Consume one observation; return an anomaly if one is detected now.
    fn observe(&mut self, obs: Observation<'_>) -> Option<Anomaly>;
    /// Forget the current run (a new execution starts, e.g. after a recovery).
    fn reset(&mut self);
    /// Learn from the human's verdict on a detection (`real == false`: a false
    /// alarm, e.g. a negative example for a learned classifier). Default: ignore.
    fn learn(&mut self, _anomaly: &Anomaly, _real: bool) {}
    /// A recovery policy asks for the introspection model of `behaviour` to be
    /// relearned from its executions so far (the IMP book's "exploration of
    /// exploration": a branch that keeps being taken gets a model of its own).
    /// The [`Supervisor`] records every request in the [`Outcome`]
    /// (`retrain`), so the learner that owns the models can act on it between
    /// tasks. Default: ignore.
    fn request_retraining(&mut self, _behaviour: &str) {}
    /// Samples after a behaviour ends during which a verdict on it can still
    /// come (e.g. a check of a skill's end state made on the next sample, or an
    /// alarm held back to fill its window). A retry is judged only after them.
    /// Default: 0.
    fn settle_steps(&self) -> usize {
        0
    }
}

/// Names the type of an anomaly from its window.
pub trait Diagnoser {
    /// Diagnose one anomaly.
    fn diagnose(&self, anomaly: &Anomaly) -> Diagnosis;
}

/// A world the supervisor drives: a simulated or real robot executing its task.
pub trait World {
    /// What a human demonstration is in this world.
    type Demonstration;

    /// Advance the nominal task by one control step and return the observation,
    /// or `None` when the task has ended.
    fn step(&mut self) -> Option<Sample>;

    /// Whether the task (so far, or at its end) achieved its goal.
    fn succeeded(&self) -> bool;
}

/// The human role: an operator who watches, confirms, chooses and demonstrates.
pub trait Human<W: World + ?Sized> {
    /// Is this detection a real failure? A rejected detection resumes the task.
    fn confirm(&mut self, _world: &W, _anomaly: &Anomaly) -> bool {
        true
    }

    /// Notice a failure the detector missed (polled every step, like a person
    /// watching the robot). Returns a description of what is wrong.
    fn notices_failure(&mut self, _world: &W) -> Option<String> {
        None
    }

    /// Stop the recovery `policy` is running (polled before every tick, like a
    /// person with a hand on the stop button). A stopped attempt is cancelled
    /// and escalated to the next policy. Default: never.
    fn stops_recovery(&mut self, _world: &W, _policy: &str) -> bool {
        false
    }

    /// Choose one of `options` (e.g. the primitive to go back to); `None`: no
    /// opinion, let the robot decide.
    fn choose(
        &mut self,
        world: &W,
        anomaly: &Anomaly,
        diagnosis: &Diagnosis,
        options: &[String],
    ) -> Option<usize>;

    /// Demonstrate a recovery from the world's current state.
    fn demonstrate(
        &mut self,
        world: &mut W,
        anomaly: &Anomaly,
        diagnosis: &Diagnosis,
    ) -> Option<W::Demonstration>;
}

/// What a running recovery behaviour reports after [`RecoveryPolicy::start`] or
/// one [`RecoveryPolicy::tick`]: nav2's behaviour-tree action status. `Running`
/// is nav2's RUNNING; a finished behaviour hands over its [`Attempt`]
/// ([`Attempt::Resolved`] is SUCCEEDED, [`Attempt::Failed`] and
/// [`Attempt::Escalate`] are FAILED, the latter naming the next policy's turn).
#[derive(Debug, Clone, PartialEq)]
pub enum Tick {
    /// The behaviour is still acting: tick it again (or cancel it).
    Running,
    /// The behaviour finished with this attempt.
    Done(Attempt),
}

/// A recovery behaviour: reverse execution, human interaction, a learned GP
/// recovery controller… Each is one implementation of this trait.
///
/// A behaviour runs step-wise, as nav2's recovery behaviours do, so that the
/// [`Supervisor`] can budget and cancel it: [`start`](Self::start) begins one
/// attempt on an anomaly, then [`tick`](Self::tick) is called until it returns
/// [`Tick::Done`]; [`cancel`](Self::cancel) stops a running attempt.
///
/// **The tick unit is one action on the world: at most one control step**
/// (one [`World::step`] of a retried motion watched by the detector, one
/// velocity command of a mobile base). A tick that only decides or asks (choose
/// a reverse target, a human demonstration, learning from it) takes no control
/// step of its own; a human demonstration is one tick however long the person
/// drives. A budget of `n` ticks is therefore at most `n` control periods of
/// robot motion.
pub trait RecoveryPolicy<W: World + ?Sized> {
    /// Name used in reports and escalation records.
    fn name(&self) -> &str;

    /// Whether this policy is the one to try first for `diagnosis` (the
    /// supervisor tries the handling policies in order; escalations go to the
    /// next policy that [`accepts_escalation`](Self::accepts_escalation)).
    fn handles(&self, diagnosis: &Diagnosis) -> bool;

    /// Whether this policy takes over when another one escalates.
    fn accepts_escalation(&self, _diagnosis: &Diagnosis) -> bool {
        false
    }

    /// Begin one attempt to recover the world from `anomaly`: decide what to do
    /// (may ask the human) and set it going. Returns [`Tick::Done`] when the
    /// attempt finished at once (e.g. an escalation), else [`Tick::Running`].
    fn start(
        &mut self,
        anomaly: &Anomaly,
        diagnosis: &Diagnosis,
        world: &mut W,
        human: &mut dyn Human<W>,
        detector: &mut dyn Detector,
    ) -> Tick;

    /// Advance the running attempt by one tick (see the trait docs for the
    /// unit). A retried motion is watched by `detector`: a new alarm during the
    /// retry fails the attempt. Ticking a policy with no running attempt
    /// returns a failed attempt.
    fn tick(
        &mut self,
        anomaly: &Anomaly,
        diagnosis: &Diagnosis,
        world: &mut W,
        human: &mut dyn Human<W>,
        detector: &mut dyn Detector,
    ) -> Tick;

    /// Stop the running attempt (its budget ran out, or the operator stopped
    /// it): leave the world to its nominal controller and count the attempt as
    /// failed in what the policy learns. Default: nothing to stop.
    fn cancel(&mut self, _world: &mut W) {}

    /// Run one attempt to its end without a budget: [`start`](Self::start),
    /// then [`tick`](Self::tick) until done.
    fn recover(
        &mut self,
        anomaly: &Anomaly,
        diagnosis: &Diagnosis,
        world: &mut W,
        human: &mut dyn Human<W>,
        detector: &mut dyn Detector,
    ) -> Attempt {
        let mut status = self.start(anomaly, diagnosis, world, human, detector);
        loop {
            match status {
                Tick::Done(attempt) => return attempt,
                Tick::Running => status = self.tick(anomaly, diagnosis, world, human, detector),
            }
        }
    }

    /// Learn from how the whole episode ended (also when another policy resolved it).
    fn learn(&mut self, outcome: &Outcome);
}

// Borrowed components: a supervisor built per run can use detectors, diagnosers
// and policies that live (and keep learning) across runs.

impl<D: Detector + ?Sized> Detector for &mut D {
    fn observe(&mut self, obs: Observation<'_>) -> Option<Anomaly> {
        (**self).observe(obs)
    }
    fn reset(&mut self) {
        (**self).reset()
    }
    fn learn(&mut self, anomaly: &Anomaly, real: bool) {
        (**self).learn(anomaly, real)
    }
    fn request_retraining(&mut self, behaviour: &str) {
        (**self).request_retraining(behaviour)
    }
    fn settle_steps(&self) -> usize {
        (**self).settle_steps()
    }
}

impl<G: Diagnoser + ?Sized> Diagnoser for &G {
    fn diagnose(&self, anomaly: &Anomaly) -> Diagnosis {
        (**self).diagnose(anomaly)
    }
}

impl<W: World + ?Sized, P: RecoveryPolicy<W> + ?Sized> RecoveryPolicy<W> for &mut P {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn handles(&self, diagnosis: &Diagnosis) -> bool {
        (**self).handles(diagnosis)
    }
    fn accepts_escalation(&self, diagnosis: &Diagnosis) -> bool {
        (**self).accepts_escalation(diagnosis)
    }
    fn start(
        &mut self,
        anomaly: &Anomaly,
        diagnosis: &Diagnosis,
        world: &mut W,
        human: &mut dyn Human<W>,
        detector: &mut dyn Detector,
    ) -> Tick {
        (**self).start(anomaly, diagnosis, world, human, detector)
    }
    fn tick(
        &mut self,
        anomaly: &Anomaly,
        diagnosis: &Diagnosis,
        world: &mut W,
        human: &mut dyn Human<W>,
        detector: &mut dyn Detector,
    ) -> Tick {
        (**self).tick(anomaly, diagnosis, world, human, detector)
    }
    fn cancel(&mut self, world: &mut W) {
        (**self).cancel(world)
    }
    fn learn(&mut self, outcome: &Outcome) {
        (**self).learn(outcome)
    }
}
