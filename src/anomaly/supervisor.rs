//! The supervisor loop: step the world, detect, confirm, diagnose, recover,
//! escalate, learn.

use super::{
    Anomaly, Attempt, Detector, Diagnoser, Diagnosis, Human, Observation, Outcome, RecoveryPolicy,
    Tick, World,
};
use serde::{Deserialize, Serialize};

/// What one supervised run produced.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SupervisorReport {
    /// World steps taken.
    pub steps: usize,
    /// Every confirmed anomaly with its diagnosis, attempts and result, in order.
    pub outcomes: Vec<Outcome>,
    /// Detections the human rejected (false alarms).
    pub rejected: Vec<Anomaly>,
    /// Whether the world reports success at the end.
    pub succeeded: bool,
    /// Whether the run stopped because an anomaly could not be resolved.
    pub aborted: bool,
}

/// Owns the loop of the shared anomaly interface (see the [module docs](super)).
///
/// For each step of the world: the detector sees the observation; an alarm is
/// shown to the human, who may reject it (the detector learns a false alarm and
/// the task goes on) — or the human may report a failure the detector missed.
/// A confirmed anomaly is diagnosed; the first policy that
/// [`handles`](RecoveryPolicy::handles) the diagnosis makes attempts until it
/// resolves the anomaly or escalates; an escalation goes to the next policy (in
/// the supervisor's order) that
/// [`accepts_escalation`](RecoveryPolicy::accepts_escalation). At most
/// `max_attempts` attempts are made per anomaly.
///
/// Each attempt is [started](RecoveryPolicy::start) and then
/// [ticked](RecoveryPolicy::tick) until it finishes. Before every tick the
/// human may [stop it](Human::stops_recovery) (the attempt is cancelled and
/// escalated), and an attempt that has used `max_ticks` ticks is cancelled and
/// counts as failed (the same policy may try again). Without a tick budget an
/// attempt runs until the policy's own limits end it. Every policy then learns from
/// the outcome, the detector is reset (the recovered skill starts afresh), and
/// the task continues — or, if the anomaly stayed unresolved, the run stops.
pub struct Supervisor<'a, W: World + ?Sized> {
    detector: Box<dyn Detector + 'a>,
    diagnoser: Box<dyn Diagnoser + 'a>,
    policies: Vec<Box<dyn RecoveryPolicy<W> + 'a>>,
    max_attempts: usize,
    max_ticks: Option<usize>,
}

impl<'a, W: World + ?Sized> Supervisor<'a, W> {
    /// A supervisor with a detector, a diagnoser and no policies yet; at most 8
    /// attempts per anomaly, no tick budget.
    pub fn new(detector: Box<dyn Detector + 'a>, diagnoser: Box<dyn Diagnoser + 'a>) -> Self {
        Self {
            detector,
            diagnoser,
            policies: Vec::new(),
            max_attempts: 8,
            max_ticks: None,
        }
    }

    /// Add a recovery policy (tried in the order added).
    pub fn with_policy(mut self, policy: Box<dyn RecoveryPolicy<W> + 'a>) -> Self {
        self.policies.push(policy);
        self
    }

    /// Cap on attempts per anomaly (≥ 1).
    pub fn max_attempts(mut self, n: usize) -> Self {
        self.max_attempts = n.max(1);
        self
    }

    /// Budget of one attempt, in [ticks](RecoveryPolicy) (control
    /// steps of recovery motion): an attempt still running after `n` ticks is
    /// cancelled and counts as failed.
    pub fn max_ticks(mut self, n: usize) -> Self {
        self.max_ticks = Some(n);
        self
    }

    /// The policies, in order.
    pub fn policies(&self) -> &[Box<dyn RecoveryPolicy<W> + 'a>] {
        &self.policies
    }

    /// The policies, mutably (e.g. to save what they learned).
    pub fn policies_mut(&mut self) -> &mut [Box<dyn RecoveryPolicy<W> + 'a>] {
        &mut self.policies
    }

    /// The detector.
    pub fn detector_mut(&mut self) -> &mut (dyn Detector + 'a) {
        self.detector.as_mut()
    }

    /// Run the world to its end under supervision.
    pub fn run(&mut self, world: &mut W, human: &mut dyn Human<W>) -> SupervisorReport {
        let mut report = SupervisorReport::default();
        self.detector.reset();
        while let Some(sample) = world.step() {
            report.steps += 1;
            let anomaly = match self.detector.observe(sample.as_observation()) {
                Some(a) => {
                    let real = human.confirm(world, &a);
                    self.detector.learn(&a, real);
                    if !real {
                        report.rejected.push(a);
                        continue;
                    }
                    a
                }
                None => match human.notices_failure(world) {
                    Some(_) => {
                        let window = vec![sample.values.clone()];
                        let a = Anomaly::noticed_by_human(
                            sample.time,
                            sample.skill.clone(),
                            0.0,
                            window,
                        );
                        self.detector.learn(&a, true);
                        a
                    }
                    None => continue,
                },
            };
            let outcome = self.handle(anomaly, world, human);
            for p in &mut self.policies {
                p.learn(&outcome);
            }
            self.detector.reset();
            let resolved = outcome.resolved;
            report.outcomes.push(outcome);
            if !resolved {
                report.aborted = true;
                break;
            }
        }
        report.succeeded = !report.aborted && world.succeeded();
        report
    }

    /// Diagnose one anomaly and run the policies on it.
    pub fn handle(&mut self, anomaly: Anomaly, world: &mut W, human: &mut dyn Human<W>) -> Outcome {
        let diagnosis = self.diagnoser.diagnose(&anomaly);
        let mut attempts = Vec::new();
        let mut retry_alarms = Vec::new();
        let mut retrain = Vec::new();
        let mut current = self.policies.iter().position(|p| p.handles(&diagnosis));
        let mut resolved = false;
        while let Some(i) = current {
            if attempts.len() >= self.max_attempts {
                break;
            }
            let mut recording = Recording {
                inner: self.detector.as_mut(),
                alarms: &mut retry_alarms,
                retrain: &mut retrain,
            };
            let policy = self.policies[i].as_mut();
            let attempt = attempt(
                policy,
                self.max_ticks,
                (&anomaly, &diagnosis),
                world,
                human,
                &mut recording,
            );
            attempts.push((policy.name().to_string(), attempt.clone()));
            match attempt {
                Attempt::Resolved { .. } => {
                    resolved = true;
                    break;
                }
                Attempt::Failed { .. } => {}
                Attempt::Escalate { .. } => {
                    current = self
                        .policies
                        .iter()
                        .enumerate()
                        .skip(i + 1)
                        .find(|(_, p)| p.accepts_escalation(&diagnosis))
                        .map(|(j, _)| j);
                }
            }
        }
        Outcome {
            anomaly,
            diagnosis,
            attempts,
            resolved,
            retry_alarms,
            retrain,
        }
    }
}

/// One attempt of `policy`: start it, then tick it until it finishes, the
/// human stops it (cancelled, escalated) or `max_ticks` ticks are used
/// (cancelled, failed).
fn attempt<W: World + ?Sized>(
    policy: &mut (dyn RecoveryPolicy<W> + '_),
    max_ticks: Option<usize>,
    (anomaly, diagnosis): (&Anomaly, &Diagnosis),
    world: &mut W,
    human: &mut dyn Human<W>,
    detector: &mut dyn Detector,
) -> Attempt {
    let mut status = policy.start(anomaly, diagnosis, world, human, detector);
    let mut ticks = 0;
    loop {
        if let Tick::Done(attempt) = status {
            return attempt;
        }
        if human.stops_recovery(world, policy.name()) {
            policy.cancel(world);
            return Attempt::Escalate {
                reason: format!("stopped by the human after {ticks} ticks"),
            };
        }
        if max_ticks.is_some_and(|max| ticks >= max) {
            policy.cancel(world);
            return Attempt::Failed {
                action: format!("cancelled: budget of {ticks} ticks used"),
            };
        }
        status = policy.tick(anomaly, diagnosis, world, human, detector);
        ticks += 1;
    }
}

/// The detector as the policies see it: every alarm raised during a retry and
/// every retraining request is noted for the outcome.
struct Recording<'r, 'a> {
    inner: &'r mut (dyn Detector + 'a),
    alarms: &'r mut Vec<(f64, String)>,
    retrain: &'r mut Vec<String>,
}

impl Detector for Recording<'_, '_> {
    fn observe(&mut self, obs: Observation<'_>) -> Option<Anomaly> {
        let a = self.inner.observe(obs)?;
        self.alarms.push((a.time, a.skill.clone()));
        Some(a)
    }
    fn reset(&mut self) {
        self.inner.reset()
    }
    fn learn(&mut self, anomaly: &Anomaly, real: bool) {
        self.inner.learn(anomaly, real)
    }
    fn request_retraining(&mut self, behaviour: &str) {
        self.retrain.push(behaviour.to_string());
        self.inner.request_retraining(behaviour)
    }
    fn settle_steps(&self) -> usize {
        self.inner.settle_steps()
    }
}
