//! Human interaction for persistent anomalies (IMP book §6.4, Wu, Rojas et al.).
//!
//! When a fault stays until the robot changes its motion (a wall in the
//! transport path), or when reverse execution failed twice, the robot asks the
//! human for a demonstration from the current start node. The world learns a new
//! primitive from it, derives its goal by the transformation between the
//! demonstration and the original movement (Eq. 6.5, `N_g^h = P · T`), and adds
//! it as an exploring branch of the task graph. The next time the same fault
//! occurs in the same behaviour, the branch is taken without asking. When the
//! same persistent fault keeps recurring (more than `retrain_after` times), the
//! branch's introspection model is retrained with the runs of the branch (the
//! book's "exploration of exploration").

use super::{watch_retry, TaskProgress};
use crate::anomaly::RecoveryPolicy;
use crate::anomaly::{Anomaly, Attempt, Detector, Diagnosis, Human, Nature, Outcome};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A world that can learn and take exploring branches from demonstrations.
pub trait Teachable: TaskProgress {
    /// The learned branch for `fault` in `behaviour`, if any.
    fn branch_for(&self, fault: &str, behaviour: &str) -> Option<usize>;
    /// Learn a branch (new primitive, goal by Eq. 6.5, exploring node) from a
    /// demonstration given at the current state; returns its id.
    fn add_branch(
        &mut self,
        fault: &str,
        behaviour: &str,
        demonstration: Self::Demonstration,
    ) -> Result<usize, String>;
    /// Execute branch `id` in place of the current behaviour from the next step
    /// on, then continue the task after it.
    fn take_branch(&mut self, id: usize) -> Result<(), String>;
    /// Retrain the introspection model of branch `id` from the runs it made.
    fn retrain_branch(&mut self, id: usize) -> Result<(), String>;
}

/// The human-interaction policy over any [`Teachable`] world.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct HumanInteraction {
    /// Recurrences of a branch before its introspection model is retrained.
    pub retrain_after: usize,
    /// World steps the branch may take before the attempt counts as failed.
    pub max_retry_steps: usize,
    /// Demonstrations asked for, per `fault|behaviour`.
    pub demonstrations: BTreeMap<String, usize>,
    /// Times a learned branch was taken, per `fault|behaviour`.
    pub reuses: BTreeMap<String, usize>,
    /// Branches retrained, per `fault|behaviour`.
    pub retrained: BTreeMap<String, usize>,
    #[serde(skip)]
    failed_branch: Option<(String, usize)>,
}

impl Default for HumanInteraction {
    /// Retrain after 3 recurrences; 20 000 steps per branch run.
    fn default() -> Self {
        Self {
            retrain_after: 3,
            max_retry_steps: 20_000,
            demonstrations: BTreeMap::new(),
            reuses: BTreeMap::new(),
            retrained: BTreeMap::new(),
            failed_branch: None,
        }
    }
}

impl HumanInteraction {
    /// Name used in reports.
    pub const NAME: &'static str = "human_interaction";
}

impl<W: Teachable + ?Sized> RecoveryPolicy<W> for HumanInteraction {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn handles(&self, diagnosis: &Diagnosis) -> bool {
        diagnosis.nature == Nature::Persistent
    }

    fn accepts_escalation(&self, _diagnosis: &Diagnosis) -> bool {
        true
    }

    fn recover(
        &mut self,
        anomaly: &Anomaly,
        diagnosis: &Diagnosis,
        world: &mut W,
        human: &mut dyn Human<W>,
        detector: &mut dyn Detector,
    ) -> Attempt {
        let pair = format!("{}|{}", diagnosis.label, anomaly.skill);
        let known = world
            .branch_for(&diagnosis.label, &anomaly.skill)
            .filter(|id| self.failed_branch.as_ref() != Some(&(pair.clone(), *id)));
        let (id, action) = match known {
            Some(id) => {
                let n = self.reuses.entry(pair.clone()).or_insert(0);
                *n += 1;
                if *n > self.retrain_after && self.retrained.get(&pair).copied().unwrap_or(0) == 0 {
                    if let Err(e) = world.retrain_branch(id) {
                        return Attempt::Failed {
                            action: format!("retrain branch {id}: {e}"),
                        };
                    }
                    *self.retrained.entry(pair.clone()).or_insert(0) += 1;
                }
                (id, format!("take learned branch {id}"))
            }
            None => {
                let Some(demo) = human.demonstrate(world, anomaly, diagnosis) else {
                    return Attempt::Escalate {
                        reason: "no demonstration given".into(),
                    };
                };
                *self.demonstrations.entry(pair.clone()).or_insert(0) += 1;
                match world.add_branch(&diagnosis.label, &anomaly.skill, demo) {
                    Ok(id) => (id, format!("learn branch {id} from a demonstration")),
                    Err(e) => {
                        return Attempt::Failed {
                            action: format!("learn branch: {e}"),
                        }
                    }
                }
            }
        };
        if let Err(e) = world.take_branch(id) {
            return Attempt::Failed {
                action: format!("{action}: {e}"),
            };
        }
        let faulty = world.task_position();
        let result = watch_retry(world, detector, self.max_retry_steps, |w| {
            w.task_position() > faulty
        });
        if result.ok() {
            self.failed_branch = None;
            Attempt::Resolved { action }
        } else {
            self.failed_branch = Some((pair, id));
            Attempt::Failed {
                action: format!("{action}: {}", result.describe()),
            }
        }
    }

    fn learn(&mut self, _outcome: &Outcome) {
        self.failed_branch = None;
    }
}
