//! Reverse execution (IMP book §6.3, Wu, Rojas et al.).
//!
//! For a fault `F_x` during behaviour `B_i`, the robot returns to an earlier
//! behaviour `B_*` ∈ {B_0, …, B_i} (possibly re-doing `B_i` itself) through a new
//! exploring node and executes the task from there. Which one is a multinomial
//! learned from the choices that succeeded when a human picked them,
//!
//! ```text
//! P(B_* = B_j | F_x, B_i) = (n_{x,i,j} + α_j) / Σ_k (n_{x,i,k} + α_k),   j = 0..i     (Eq. 6.3)
//! ```
//!
//! where `n_{x,i,j}` counts successful reversals to `B_j` after `F_x` in `B_i`.
//! The Dirichlet prior `α` gives an untried `(F_x, B_i)` pair a policy: the
//! default puts a little more mass on the nearest behaviours (`α_j = α₀ · ρ^{i−j}`,
//! `ρ < 1`), the sensible guess of re-doing the current motion. While a pair has
//! fewer than `ask_until` successes the human is asked to choose; afterwards the
//! robot acts alone on the posterior mode and keeps counting its own successes.
//! After `max_failures` failed reversals for one anomaly the policy escalates
//! (to human interaction).

use super::{CapabilityError, RetryWatch, TaskProgress};
use crate::anomaly::{Anomaly, Attempt, Detector, Diagnosis, Human, Nature, Outcome};
use crate::anomaly::{RecoveryPolicy, Tick};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A world that can go back to an earlier behaviour of the current task run.
pub trait Reversible: TaskProgress {
    /// Names of the behaviours from the task (or cycle) start up to and including
    /// the current one: `B_0, …, B_i`.
    fn behaviours_so_far(&self) -> Vec<String>;
    /// Move back to the start of behaviour `k` (index into
    /// [`behaviours_so_far`](Self::behaviours_so_far)) and continue the task from
    /// there on the next [`World::step`].
    fn reverse_to(&mut self, k: usize) -> Result<(), CapabilityError>;
}

/// A Dirichlet prior of Eq. 6.3 out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("reverse prior needs alpha0 > 0 and decay in (0, 1], got {alpha0}, {decay}")]
pub struct BadPrior {
    /// The concentration given.
    pub alpha0: f64,
    /// The decay given.
    pub decay: f64,
}

/// Counts and prior of Eq. 6.3, per `(fault, behaviour)` pair.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReverseTable {
    /// Prior concentration of the current behaviour, `α₀ > 0`.
    pub alpha0: f64,
    /// Decay of the prior per behaviour further back, `ρ ∈ (0, 1]`.
    pub decay: f64,
    /// `counts["fault|behaviour"][j]` = successful reversals to `B_j`.
    pub counts: BTreeMap<String, Vec<u64>>,
}

impl Default for ReverseTable {
    /// `α₀ = 1`, `ρ = 0.9`.
    fn default() -> Self {
        Self {
            alpha0: 1.0,
            decay: 0.9,
            counts: BTreeMap::new(),
        }
    }
}

fn key(fault: &str, behaviour: &str) -> String {
    format!("{fault}|{behaviour}")
}

impl ReverseTable {
    /// A table with the given prior; `alpha0 > 0`, `decay ∈ (0, 1]`.
    pub fn new(alpha0: f64, decay: f64) -> Result<Self, BadPrior> {
        if !(alpha0 > 0.0 && alpha0.is_finite() && decay > 0.0 && decay <= 1.0) {
            return Err(BadPrior { alpha0, decay });
        }
        Ok(Self {
            alpha0,
            decay,
            counts: BTreeMap::new(),
        })
    }

    /// Prior `α_j` for target `j` of `n` behaviours (`j = n − 1` is the current one).
    pub fn prior(&self, j: usize, n: usize) -> f64 {
        self.alpha0 * self.decay.powi((n - 1 - j) as i32)
    }

    /// Successes counted for the pair (zeros if untried), length `n`.
    pub fn counts(&self, fault: &str, behaviour: &str, n: usize) -> Vec<u64> {
        let mut c = self
            .counts
            .get(&key(fault, behaviour))
            .cloned()
            .unwrap_or_default();
        c.resize(n, 0);
        c
    }

    /// Posterior predictive probabilities over the `n` candidate targets (Eq. 6.3).
    pub fn probabilities(&self, fault: &str, behaviour: &str, n: usize) -> Vec<f64> {
        let c = self.counts(fault, behaviour, n);
        let w: Vec<f64> = (0..n).map(|j| c[j] as f64 + self.prior(j, n)).collect();
        let z: f64 = w.iter().sum();
        w.iter().map(|v| v / z).collect()
    }

    /// The most probable target not in `exclude` (ties go to the nearest
    /// behaviour); `None` if every target is excluded or `n = 0`.
    pub fn best(&self, fault: &str, behaviour: &str, n: usize, exclude: &[usize]) -> Option<usize> {
        let p = self.probabilities(fault, behaviour, n);
        (0..n).rev().filter(|j| !exclude.contains(j)).fold(
            None,
            |best: Option<usize>, j| match best {
                Some(b) if p[b] >= p[j] => Some(b),
                _ => Some(j),
            },
        )
    }

    /// Total successes recorded for the pair.
    pub fn successes(&self, fault: &str, behaviour: &str) -> u64 {
        self.counts
            .get(&key(fault, behaviour))
            .map_or(0, |c| c.iter().sum())
    }

    /// Count one successful reversal to `target` of `n` candidates.
    pub fn record_success(&mut self, fault: &str, behaviour: &str, n: usize, target: usize) {
        let c = self.counts.entry(key(fault, behaviour)).or_default();
        if c.len() < n {
            c.resize(n, 0);
        }
        if target < c.len() {
            c[target] += 1;
        }
    }
}

/// The reverse-execution policy over any [`Reversible`] world.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ReverseExecution {
    /// The learned multinomial.
    pub table: ReverseTable,
    /// Ask the human while a pair has fewer successes than this.
    pub ask_until: u64,
    /// Failed reversals per anomaly before escalating.
    pub max_failures: usize,
    /// World steps a retry may take before it counts as failed.
    pub max_retry_steps: usize,
    #[serde(skip)]
    episode: Option<EpisodeState>,
}

#[derive(Debug, Clone)]
struct EpisodeState {
    fault: String,
    behaviour: String,
    n: usize,
    tried: Vec<usize>,
    human_chose: bool,
    succeeded_with: Option<usize>,
    running: Option<Reversal>,
}

/// A reversal under way: the retry from the target watched step by step.
#[derive(Debug, Clone)]
struct Reversal {
    target: usize,
    action: String,
    /// Task position of the faulty behaviour: the retry passes beyond it.
    faulty: usize,
    watch: RetryWatch,
}

impl Default for ReverseExecution {
    /// Ask until one success per pair, escalate after two failures, 20 000 steps per retry.
    fn default() -> Self {
        Self {
            table: ReverseTable::default(),
            ask_until: 1,
            max_failures: 2,
            max_retry_steps: 20_000,
            episode: None,
        }
    }
}

impl ReverseExecution {
    /// Name used in reports.
    pub const NAME: &'static str = "reverse_execution";

    /// Open the episode of `anomaly` over `n` candidate behaviours, unless it
    /// is the one already open (same fault in the same behaviour).
    fn open_episode(&mut self, anomaly: &Anomaly, diagnosis: &Diagnosis, n: usize) {
        let open = matches!(&self.episode, Some(e) if e.fault == diagnosis.label && e.behaviour == anomaly.skill);
        if !open {
            self.episode = Some(EpisodeState {
                fault: diagnosis.label.clone(),
                behaviour: anomaly.skill.clone(),
                n,
                tried: Vec::new(),
                human_chose: false,
                succeeded_with: None,
                running: None,
            });
        }
    }

    /// The behaviour to go back to (an index into `names`) and who chose it,
    /// or why there is none (the reason to escalate).
    fn choose_target<W: Reversible + ?Sized>(
        &mut self,
        anomaly: &Anomaly,
        diagnosis: &Diagnosis,
        names: &[String],
        world: &W,
        human: &mut dyn Human<W>,
    ) -> Result<(usize, &'static str), String> {
        let n = names.len();
        self.open_episode(anomaly, diagnosis, n);
        let Some(ep) = self.episode.as_mut() else {
            return Err("no episode state".into());
        };
        let failures = ep.tried.len();
        if failures >= self.max_failures {
            return Err(format!("{failures} reversals failed"));
        }
        if n == 0 {
            return Err("no behaviour to go back to".into());
        }
        let learned = self.table.successes(&ep.fault, &ep.behaviour) >= self.ask_until;
        let human_pick = if learned {
            None
        } else {
            human
                .choose(world, anomaly, diagnosis, names)
                .filter(|&j| j < n && !ep.tried.contains(&j))
        };
        ep.human_chose |= human_pick.is_some();
        let target = human_pick.or_else(|| self.table.best(&ep.fault, &ep.behaviour, n, &ep.tried));
        let Some(target) = target else {
            return Err("every earlier behaviour was tried".into());
        };
        ep.tried.push(target);
        let who = if human_pick.is_some() {
            "human's choice"
        } else {
            "learned policy"
        };
        Ok((target, who))
    }
}

impl<W: Reversible + ?Sized> RecoveryPolicy<W> for ReverseExecution {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn handles(&self, diagnosis: &Diagnosis) -> bool {
        diagnosis.nature == Nature::Accidental
    }

    /// Choose a target behaviour (the human while the pair is not learned, else
    /// the posterior mode of Eq. 6.3) and reverse to it; the ticks then watch
    /// the retry from there.
    fn start(
        &mut self,
        anomaly: &Anomaly,
        diagnosis: &Diagnosis,
        world: &mut W,
        human: &mut dyn Human<W>,
        detector: &mut dyn Detector,
    ) -> Tick {
        let names = world.behaviours_so_far();
        let n = names.len();
        let (target, who) = match self.choose_target(anomaly, diagnosis, &names, world, human) {
            Ok(t) => t,
            Err(reason) => return Tick::Done(Attempt::Escalate { reason }),
        };
        let action = format!(
            "reverse to {} ({} back, {who})",
            names[target],
            n - 1 - target
        );
        if let Err(e) = world.reverse_to(target) {
            return Tick::Done(Attempt::Failed {
                action: format!("{action}: {e}"),
            });
        }
        let faulty = world.task_position() + (n - 1 - target);
        let watch = RetryWatch::start(detector, self.max_retry_steps);
        if let Some(ep) = self.episode.as_mut() {
            ep.running = Some(Reversal {
                target,
                action,
                faulty,
                watch,
            });
        }
        Tick::Running
    }

    /// One world step of the retry, watched by the detector.
    fn tick(
        &mut self,
        _anomaly: &Anomaly,
        _diagnosis: &Diagnosis,
        world: &mut W,
        _human: &mut dyn Human<W>,
        detector: &mut dyn Detector,
    ) -> Tick {
        let Some(ep) = self.episode.as_mut() else {
            return Tick::Done(not_started());
        };
        let Some(run) = ep.running.as_mut() else {
            return Tick::Done(not_started());
        };
        let faulty = run.faulty;
        let Some(result) = run
            .watch
            .tick(world, detector, |w| w.task_position() > faulty)
        else {
            return Tick::Running;
        };
        let Some(run) = ep.running.take() else {
            return Tick::Done(not_started());
        };
        Tick::Done(if result.ok() {
            ep.succeeded_with = Some(run.target);
            Attempt::Resolved { action: run.action }
        } else {
            Attempt::Failed {
                action: format!("{}: {}", run.action, result.describe()),
            }
        })
    }

    /// Drop the running retry; its target stays tried (a failed reversal).
    fn cancel(&mut self, _world: &mut W) {
        if let Some(ep) = self.episode.as_mut() {
            ep.running = None;
        }
    }

    fn learn(&mut self, _outcome: &Outcome) {
        if let Some(ep) = self.episode.take() {
            if let Some(t) = ep.succeeded_with {
                self.table.record_success(&ep.fault, &ep.behaviour, ep.n, t);
            }
        }
    }
}

/// The attempt reported when a policy is ticked without a running attempt.
pub(crate) fn not_started() -> Attempt {
    Attempt::Failed {
        action: "no recovery running".into(),
    }
}
