//! nav2's default recovery as a baseline [`RecoveryPolicy`]: the recovery
//! subtree of the `navigate_to_pose_w_replanning_and_recovery` behaviour tree
//! (ROS 2 Navigation), a round robin of
//! 1. clear the local and global costmaps,
//! 2. spin 1.57 rad,
//! 3. wait 5 s,
//! 4. back up 0.30 m at 0.05 m/s,
//!
//! each followed by navigation retried by the stack, up to 6 retries per edge.
//! Every call of [`RecoveryPolicy::recover`] runs the next behaviour and hands
//! back; the supervisor calls again when the stack fails again. This is what a
//! ROS user would run instead of a learned recovery.

use super::nav_gp::{MobileBase, VelocityCommand};
use crate::anomaly::{Anomaly, Attempt, Detector, Diagnosis, Human, Outcome, RecoveryPolicy};
use serde::{Deserialize, Serialize};

/// What nav2's recovery behaviours need beyond a [`MobileBase`].
pub trait Nav2Base: MobileBase {
    /// Clear the obstacle layers of the local and global costmaps (the
    /// static map stays).
    fn clear_costmaps(&mut self);

    /// Heading in the map frame, rad.
    fn heading(&self) -> f64;

    /// Control period, s.
    fn control_period(&self) -> f64;
}

/// Parameters (nav2's defaults).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Nav2Params {
    /// Spin angle, rad (`spin_dist` 1.57).
    pub spin_dist: f64,
    /// Spin speed, rad/s (`max_rotational_vel` 1.0).
    pub spin_speed: f64,
    /// Wait, s (5).
    pub wait: f64,
    /// Back-up distance, m (0.30).
    pub backup_dist: f64,
    /// Back-up speed, m/s (0.05).
    pub backup_speed: f64,
    /// Longest spin or back-up, s (`time_allowance` 10).
    pub time_allowance: f64,
    /// Recoveries per edge before giving up (`number_of_retries` 6).
    pub retries: usize,
}

impl Default for Nav2Params {
    fn default() -> Self {
        Self {
            spin_dist: 1.57,
            spin_speed: 1.0,
            wait: 5.0,
            backup_dist: 0.30,
            backup_speed: 0.05,
            time_allowance: 10.0,
            retries: 6,
        }
    }
}

/// nav2's recovery behaviours in round robin.
#[derive(Debug, Clone, Default)]
pub struct Nav2Recovery {
    /// Parameters.
    pub params: Nav2Params,
    /// Next behaviour of the round robin.
    next: usize,
    /// Edge index and recoveries run on it.
    used: (usize, usize),
}

impl Nav2Recovery {
    /// Name in reports.
    pub const NAME: &'static str = "nav2";

    /// A policy with `params`.
    pub fn new(params: Nav2Params) -> Self {
        Self {
            params,
            ..Self::default()
        }
    }

    /// Drive `cmd` until `done` or `seconds` pass (or the route ends).
    fn drive_for<W: Nav2Base>(
        world: &mut W,
        cmd: VelocityCommand,
        seconds: f64,
        mut done: impl FnMut(&W) -> bool,
    ) {
        let steps = (seconds / world.control_period()).round() as usize;
        for _ in 0..steps {
            if done(&*world) || world.route_finished() {
                break;
            }
            world.drive_command(cmd);
        }
    }

    /// Run behaviour `k` of the round robin; returns its name.
    fn behave<W: Nav2Base>(&self, world: &mut W, k: usize) -> &'static str {
        let p = self.params;
        match k % 4 {
            0 => {
                world.clear_costmaps();
                "clear costmaps"
            }
            1 => {
                let mut last = world.heading();
                let mut turned = 0.0;
                let cmd = VelocityCommand::new(0.0, p.spin_speed);
                Self::drive_for(world, cmd, p.time_allowance, |w| {
                    let h = w.heading();
                    let d = (h - last + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                        - std::f64::consts::PI;
                    turned += d.abs();
                    last = h;
                    turned >= p.spin_dist
                });
                "spin"
            }
            2 => {
                Self::drive_for(world, VelocityCommand::default(), p.wait, |_| false);
                "wait"
            }
            _ => {
                let start = world.position();
                let cmd = VelocityCommand::new(-p.backup_speed, 0.0);
                Self::drive_for(world, cmd, p.time_allowance, |w| {
                    let q = w.position();
                    (q.0 - start.0).hypot(q.1 - start.1) >= p.backup_dist
                });
                "back up"
            }
        }
    }
}

impl<W: Nav2Base> RecoveryPolicy<W> for Nav2Recovery {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn handles(&self, _diagnosis: &Diagnosis) -> bool {
        true
    }

    fn recover(
        &mut self,
        _anomaly: &Anomaly,
        _diagnosis: &Diagnosis,
        world: &mut W,
        _human: &mut dyn Human<W>,
        _detector: &mut dyn Detector,
    ) -> Attempt {
        let edge = world.edge_index();
        if self.used.0 != edge {
            self.used = (edge, 0);
        }
        if self.used.1 >= self.params.retries {
            return Attempt::Escalate {
                reason: format!("{} nav2 recoveries used on this edge", self.used.1),
            };
        }
        self.used.1 += 1;
        let k = self.next;
        self.next += 1;
        let name = self.behave(world, k);
        world.hand_back();
        Attempt::Resolved {
            action: format!("nav2 {name}; navigation resumes"),
        }
    }

    fn learn(&mut self, _outcome: &Outcome) {}
}
