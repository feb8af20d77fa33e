//! Your own world, detector, diagnoser and recovery policies, run by spair's
//! [`Supervisor`] through the shared anomaly interface.
//!
//! ```sh
//! cargo run --example custom_recovery
//! ```
//!
//! The world is a gripper pushing a box 2 m along a rail (skill `push`), then
//! letting go (skill `release`). Two things go wrong on the way: at 0.8 m the box
//! jams (accidental: it clears after the gripper has backed off twice) and at
//! 1.5 m a wall blocks the rail (persistent: pushing again meets it again; the box
//! must move to the other lane). The robot senses its position and the push force.
//!
//! - the detector raises an alarm when the force exceeds 3 N;
//! - the diagnoser calls a moderate force a `jam` (accidental) and a large one a
//!   `wall` (persistent);
//! - `BackOffAndRetry` handles accidental anomalies and escalates after two failed
//!   retries; `ChangeLane` handles persistent ones and takes escalations; it asks
//!   the human which lane to use.
//!
//! A policy runs step-wise: `start` sets an attempt going (back off, change
//! lane), each `tick` takes one world step of the retry watched by the detector,
//! until the attempt is done; the supervisor can budget and cancel the ticks.
//!
//! A policy asks the world for what it needs through a capability trait
//! ([`BackOff`], [`Lanes`]), not through the concrete world type, so the same
//! policy serves any world that offers the capability — that is how spair's own
//! policies are written (`spair::recovery`).

use spair::anomaly::{
    Anomaly, Attempt, Detector, Diagnoser, Diagnosis, Human, Nature, Observation, Outcome,
    RecoveryPolicy, Sample, Supervisor, Tick, World,
};

/// Control period (s) and push speed (m per step).
const DT: f64 = 0.1;
const STEP: f64 = 0.02;
/// Where the rail ends and what is in the way.
const GOAL: f64 = 2.0;
const JAM_AT: f64 = 0.8;
const WALL_AT: f64 = 1.5;

/// The simulated rail.
struct Rail {
    t: f64,
    x: f64,
    lane: usize,
    /// Back-offs still needed before the jam clears.
    jam_holds: usize,
    release_steps: usize,
}

impl Rail {
    fn new() -> Self {
        Rail {
            t: 0.0,
            x: 0.0,
            lane: 0,
            jam_holds: 2,
            release_steps: 10,
        }
    }

    /// The force the gripper feels at its next step, and whether it is blocked.
    fn contact(&self) -> (f64, bool) {
        let ahead = self.x + STEP;
        if self.jam_holds > 0 && ahead >= JAM_AT && self.x < JAM_AT {
            (5.0, true)
        } else if self.lane == 0 && ahead >= WALL_AT && self.x < WALL_AT {
            (12.0, true)
        } else {
            (1.0, false)
        }
    }
}

impl World for Rail {
    /// This world takes no demonstrations.
    type Demonstration = ();

    fn step(&mut self) -> Option<Sample> {
        self.t += DT;
        if self.x < GOAL {
            let (force, blocked) = self.contact();
            if !blocked {
                self.x = (self.x + STEP).min(GOAL);
            }
            return Some(Sample {
                time: self.t,
                skill: "push".into(),
                values: vec![self.x, force],
            });
        }
        if self.release_steps == 0 {
            return None;
        }
        self.release_steps -= 1;
        Some(Sample {
            time: self.t,
            skill: "release".into(),
            values: vec![self.x, 0.0],
        })
    }

    fn succeeded(&self) -> bool {
        self.x >= GOAL && self.release_steps == 0
    }
}

/// Capability: move back along the path.
trait BackOff {
    fn back_off(&mut self, metres: f64);
}

/// Capability: move to another lane.
trait Lanes {
    fn lanes(&self) -> Vec<String>;
    fn change_lane(&mut self, lane: usize);
}

impl BackOff for Rail {
    fn back_off(&mut self, metres: f64) {
        self.x = (self.x - metres).max(0.0);
        self.jam_holds = self.jam_holds.saturating_sub(1); // the second back-off frees the box
    }
}

impl Lanes for Rail {
    fn lanes(&self) -> Vec<String> {
        vec!["lane 0 (walled)".into(), "lane 1".into()]
    }
    fn change_lane(&mut self, lane: usize) {
        self.lane = lane;
    }
}

/// Alarm when the push force exceeds a limit.
struct ForceLimit {
    limit: f64,
    skill_start: Option<(String, f64)>,
}

impl Detector for ForceLimit {
    fn observe(&mut self, obs: Observation<'_>) -> Option<Anomaly> {
        let start = match &self.skill_start {
            Some((s, t)) if s == obs.skill => *t,
            _ => {
                self.skill_start = Some((obs.skill.to_string(), obs.time));
                obs.time
            }
        };
        let force = obs.values[1];
        (force > self.limit).then(|| Anomaly {
            time: obs.time,
            skill: obs.skill.to_string(),
            skill_time: obs.time - start,
            score: -force,
            threshold: -self.limit,
            margin: self.limit - force,
            columns: vec!["x".into(), "force".into()],
            window: vec![obs.values.to_vec()],
            source: Default::default(),
        })
    }

    fn reset(&mut self) {
        self.skill_start = None;
    }
}

/// Names the anomaly from the force in its window.
struct ByForce;

impl Diagnoser for ByForce {
    fn diagnose(&self, a: &Anomaly) -> Diagnosis {
        let force = a.window.last().map_or(0.0, |row| row[1]);
        if force > 8.0 {
            Diagnosis::new("wall", 0.9, Nature::Persistent)
        } else {
            Diagnosis::new("jam", 0.8, Nature::Accidental)
        }
    }
}

/// World steps a retry must run without an alarm.
const RETRY_STEPS: usize = 10;

/// A retry under way: what the policy did and the world steps still to watch.
struct Retry {
    action: String,
    left: usize,
}

impl Retry {
    /// Start watching (the detector forgets its run).
    fn start(action: String, detector: &mut dyn Detector) -> Self {
        detector.reset();
        Self {
            action,
            left: RETRY_STEPS,
        }
    }

    /// One tick: one world step fed to the detector. `Some(true)` when the
    /// retry ran its steps (or the task ended) without an alarm, `Some(false)`
    /// on an alarm, `None` while it is still running.
    fn tick<W: World>(&mut self, world: &mut W, detector: &mut dyn Detector) -> Option<bool> {
        if self.left == 0 {
            return Some(true);
        }
        self.left -= 1;
        let Some(s) = world.step() else {
            return Some(true);
        };
        if detector.observe(s.as_observation()).is_some() {
            return Some(false);
        }
        (self.left == 0).then_some(true)
    }
}

/// The attempt ticked without a running retry.
fn not_started() -> Tick {
    Tick::Done(Attempt::Failed {
        action: "no retry running".into(),
    })
}

/// Accidental anomalies: back off 10 cm and push again; escalate after two failures.
#[derive(Default)]
struct BackOffAndRetry {
    failures: usize,
    resolved: usize,
    running: Option<Retry>,
}

impl<W: World + BackOff> RecoveryPolicy<W> for BackOffAndRetry {
    fn name(&self) -> &str {
        "back_off_and_retry"
    }
    fn handles(&self, d: &Diagnosis) -> bool {
        d.nature == Nature::Accidental
    }
    fn start(
        &mut self,
        _a: &Anomaly,
        _d: &Diagnosis,
        world: &mut W,
        _human: &mut dyn Human<W>,
        detector: &mut dyn Detector,
    ) -> Tick {
        if self.failures >= 2 {
            self.failures = 0;
            return Tick::Done(Attempt::Escalate {
                reason: "two retries failed".into(),
            });
        }
        world.back_off(0.1);
        let action = "back off 0.1 m and push again".to_string();
        self.running = Some(Retry::start(action, detector));
        Tick::Running
    }
    fn tick(
        &mut self,
        _a: &Anomaly,
        _d: &Diagnosis,
        world: &mut W,
        _human: &mut dyn Human<W>,
        detector: &mut dyn Detector,
    ) -> Tick {
        let Some(retry) = self.running.as_mut() else {
            return not_started();
        };
        let Some(ok) = retry.tick(world, detector) else {
            return Tick::Running;
        };
        let action = std::mem::take(&mut retry.action);
        self.running = None;
        if ok {
            Tick::Done(Attempt::Resolved { action })
        } else {
            self.failures += 1;
            Tick::Done(Attempt::Failed { action })
        }
    }
    fn cancel(&mut self, _world: &mut W) {
        if self.running.take().is_some() {
            self.failures += 1;
        }
    }
    fn learn(&mut self, outcome: &Outcome) {
        self.failures = 0;
        if outcome.resolved_by() == Some("back_off_and_retry") {
            self.resolved += 1;
        }
    }
}

/// Persistent anomalies (and escalations): change lane, the human chooses which.
#[derive(Default)]
struct ChangeLane {
    running: Option<Retry>,
}

impl<W: World + BackOff + Lanes> RecoveryPolicy<W> for ChangeLane {
    fn name(&self) -> &str {
        "change_lane"
    }
    fn handles(&self, d: &Diagnosis) -> bool {
        d.nature == Nature::Persistent
    }
    fn accepts_escalation(&self, _d: &Diagnosis) -> bool {
        true
    }
    fn start(
        &mut self,
        a: &Anomaly,
        d: &Diagnosis,
        world: &mut W,
        human: &mut dyn Human<W>,
        detector: &mut dyn Detector,
    ) -> Tick {
        let lanes = world.lanes();
        let lane = human.choose(world, a, d, &lanes).unwrap_or(lanes.len() - 1);
        world.back_off(0.1);
        world.change_lane(lane);
        let action = format!("change to {}", lanes[lane]);
        self.running = Some(Retry::start(action, detector));
        Tick::Running
    }
    fn tick(
        &mut self,
        _a: &Anomaly,
        _d: &Diagnosis,
        world: &mut W,
        _human: &mut dyn Human<W>,
        detector: &mut dyn Detector,
    ) -> Tick {
        let Some(retry) = self.running.as_mut() else {
            return not_started();
        };
        let Some(ok) = retry.tick(world, detector) else {
            return Tick::Running;
        };
        let action = std::mem::take(&mut retry.action);
        self.running = None;
        Tick::Done(if ok {
            Attempt::Resolved { action }
        } else {
            Attempt::Failed { action }
        })
    }
    fn cancel(&mut self, _world: &mut W) {
        self.running = None;
    }
    fn learn(&mut self, _outcome: &Outcome) {}
}

/// A scripted operator: trusts the detector and picks the free lane.
struct Operator;

impl<W: World> Human<W> for Operator {
    fn choose(
        &mut self,
        _w: &W,
        _a: &Anomaly,
        _d: &Diagnosis,
        options: &[String],
    ) -> Option<usize> {
        println!("  operator asked to choose among {options:?}: picks the last");
        options.len().checked_sub(1)
    }
    fn demonstrate(
        &mut self,
        _w: &mut W,
        _a: &Anomaly,
        _d: &Diagnosis,
    ) -> Option<W::Demonstration> {
        None
    }
}

fn main() {
    let mut world = Rail::new();
    let mut supervisor = Supervisor::new(
        Box::new(ForceLimit {
            limit: 3.0,
            skill_start: None,
        }),
        Box::new(ByForce),
    )
    .with_policy(Box::new(BackOffAndRetry::default()))
    .with_policy(Box::new(ChangeLane::default()));
    let report = supervisor.run(&mut world, &mut Operator);
    for o in &report.outcomes {
        println!(
            "t = {:.1} s, {}: diagnosed `{}` ({:?}); resolved: {}",
            o.anomaly.time, o.anomaly.skill, o.diagnosis.label, o.diagnosis.nature, o.resolved
        );
        for (policy, attempt) in &o.attempts {
            println!("  {policy}: {attempt:?}");
        }
    }
    println!(
        "{} steps, {} anomalies, task succeeded: {}",
        report.steps,
        report.outcomes.len(),
        report.succeeded
    );
}
