//! The Dynamic Window Approach (Fox, Burgard & Thrun, "The dynamic window
//! approach to collision avoidance", IEEE Robotics & Automation Magazine 4(1),
//! 1997), with the trajectory scoring of ROS `base_local_planner` (`move_base`'s
//! DWA local planner).
//!
//! * **Search space** (Fox § 3.1): circular trajectories of constant `(v, ω)`.
//! * **Dynamic window** (Eq. 15): `V_d = [v_c − v̇·Δt, v_c + v̇·Δt] × [ω_c − ω̇·Δt,
//!   ω_c + ω̇·Δt]`, Δt the control period, intersected with the speed limits
//!   (`V_s`).
//! * **Admissible velocities** (Eq. 14): `V_a = {(v, ω) | v ≤ √(2·dist(v,ω)·v̇_b) ∧
//!   ω ≤ √(2·ang(v,ω)·ω̇_b)}`, where `dist` is the arc length driven before the
//!   trajectory's first cell at or above the inscribed cost and `ang` the angle
//!   turned by then: the robot can stop before the obstacle.
//! * **Objective**: `base_local_planner`'s cost (lower is better) instead of
//!   Fox's weighted sum of heading, clearance and velocity: `path_distance_bias ·
//!   (distance of the trajectory's end to the global path) + goal_distance_bias ·
//!   (distance of the end to the local goal) + heading_bias · (how far a point
//!   `forward_point_distance` ahead of the end turns away from the local goal) +
//!   occdist_scale · (highest cost along the trajectory)`.

use super::super::diff_drive::{integrate_pose, DiffDriveParams};
use super::ScitosError;
use crate::nav::costmap::{Costmap, INSCRIBED, NO_INFORMATION};
use serde::{Deserialize, Serialize};

/// DWA parameters (`base_local_planner` / `dwa_local_planner` names, in metres).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DwaParams {
    /// Trajectory simulation horizon, s (default 1.7).
    pub sim_time: f64,
    /// Simulation step, s (default 0.1).
    pub sim_dt: f64,
    /// Control period (the window's Δt), s (default 0.1).
    pub control_period: f64,
    /// Translational velocity samples (default 8).
    pub vx_samples: usize,
    /// Rotational velocity samples (default 21).
    pub vth_samples: usize,
    /// Lowest translational velocity sampled, m/s (default 0: no reversing).
    pub min_vel_x: f64,
    /// Weight of the distance to the global path, 1/m (default 0.6).
    pub path_distance_bias: f64,
    /// Weight of the distance to the local goal, 1/m (default 0.8).
    pub goal_distance_bias: f64,
    /// Weight of the highest cell cost along the trajectory, per cost/252 (default 0.3).
    pub occdist_scale: f64,
    /// Point ahead of the trajectory end whose approach to the local goal
    /// scores the heading, m (default 0.325).
    pub forward_point_distance: f64,
    /// Weight of the heading term (0 facing the local goal, 1 facing away; off
    /// within `forward_point_distance` of it) (default 0.3).
    pub heading_bias: f64,
    /// Translational speeds below this count as "not moving" (default 0.05 m/s).
    pub min_trans_vel: f64,
}

impl Default for DwaParams {
    fn default() -> Self {
        Self {
            sim_time: 1.7,
            sim_dt: 0.1,
            control_period: 0.1,
            vx_samples: 8,
            vth_samples: 21,
            min_vel_x: 0.0,
            path_distance_bias: 0.6,
            goal_distance_bias: 0.8,
            occdist_scale: 0.3,
            forward_point_distance: 0.325,
            heading_bias: 0.3,
            min_trans_vel: 0.05,
        }
    }
}

impl DwaParams {
    /// Validate.
    pub fn check(&self) -> Result<(), ScitosError> {
        if !(self.sim_time > 0.0 && self.sim_dt > 0.0 && self.control_period > 0.0) {
            return Err(ScitosError::Config("DWA times must be positive".into()));
        }
        if self.vx_samples < 2 || self.vth_samples < 2 {
            return Err(ScitosError::Config(
                "DWA needs at least 2 samples per velocity".into(),
            ));
        }
        Ok(())
    }
}

/// The dynamic window (Fox Eq. 15 ∩ V_s): `([v_lo, v_hi], [ω_lo, ω_hi])`.
pub fn dynamic_window(
    limits: &DiffDriveParams,
    min_vel_x: f64,
    v: f64,
    w: f64,
    dt: f64,
) -> ([f64; 2], [f64; 2]) {
    let vmin = min_vel_x.max(limits.v_range[0]);
    let v_lo = (v - limits.a_v * dt).max(vmin);
    let v_hi = (v + limits.a_v * dt).min(limits.v_range[1]).max(v_lo);
    let w_lo = (w - limits.a_w * dt).max(-limits.w_max);
    let w_hi = (w + limits.a_w * dt).min(limits.w_max).max(w_lo);
    ([v_lo, v_hi], [w_lo, w_hi])
}

/// Fox Eq. 14: can the robot stop (braking at `a_v`, `a_w`) within the distance
/// `dist` and angle `ang` left before the first collision?
pub fn admissible(v: f64, w: f64, dist: f64, ang: f64, a_v: f64, a_w: f64) -> bool {
    v.abs() <= (2.0 * dist.max(0.0) * a_v).sqrt() + 1e-12
        && w.abs() <= (2.0 * ang.max(0.0) * a_w).sqrt() + 1e-12
}

/// Whether a costmap cell stops the robot's centre (inscribed or lethal).
fn blocked(c: Option<u8>) -> bool {
    matches!(c, Some(c) if c >= INSCRIBED && c != NO_INFORMATION)
}

/// Arc length and angle driven along `(v, ω)` from `pose` before the first
/// blocked cell within `sim_time` (`None`: no collision within the horizon).
pub fn distance_to_collision(
    costmap: &Costmap,
    pose: (f64, f64, f64),
    v: f64,
    w: f64,
    sim_time: f64,
    dt: f64,
) -> Option<(f64, f64)> {
    let steps = (sim_time / dt).ceil() as usize;
    for k in 0..=steps {
        let t = k as f64 * dt;
        let (x, y, _) = integrate_pose(pose.0, pose.1, pose.2, v, w, t);
        if blocked(costmap.cost_at_world(x, y)) {
            return Some((v.abs() * t, w.abs() * t));
        }
    }
    None
}

/// The chosen command and what the search saw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DwaResult {
    /// Best command `(v, ω)`, if any admissible trajectory moves the robot.
    pub command: Option<(f64, f64)>,
    /// Number of admissible samples.
    pub admissible: usize,
    /// Number of samples.
    pub samples: usize,
    /// Whether an admissible sample translates (`v ≥ min_trans_vel`).
    pub can_translate: bool,
}

/// One rolled-out trajectory.
struct Rollout {
    /// The last free pose.
    end: (f64, f64, f64),
    /// The highest cost passed.
    max_cost: u8,
    /// Arc length and angle driven before the first blocked cell, if one was hit.
    hit: Option<(f64, f64)>,
}

/// The local planner.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Dwa {
    /// Parameters.
    pub params: DwaParams,
    /// Kinematic limits of the base.
    pub limits: DiffDriveParams,
}

impl Dwa {
    /// Choose `(v, ω)` from pose `pose` with current velocity `(v, ω)`, following
    /// `path` (world points) towards `local_goal` in `costmap`.
    pub fn plan(
        &self,
        costmap: &Costmap,
        pose: (f64, f64, f64),
        vel: (f64, f64),
        path: &[(f64, f64)],
        local_goal: (f64, f64),
    ) -> DwaResult {
        let p = &self.params;
        let (vr, wr) = dynamic_window(&self.limits, p.min_vel_x, vel.0, vel.1, p.control_period);
        let mut best: Option<(f64, (f64, f64))> = None;
        let (mut n_adm, mut n, mut can_translate) = (0, 0, false);
        let steps = (p.sim_time / p.sim_dt).ceil() as usize;
        for i in 0..p.vx_samples {
            let v = vr[0] + (vr[1] - vr[0]) * i as f64 / (p.vx_samples - 1) as f64;
            for j in 0..p.vth_samples {
                let w = wr[0] + (wr[1] - wr[0]) * j as f64 / (p.vth_samples - 1) as f64;
                n += 1;
                let Rollout { end, max_cost, hit } = self.rollout(costmap, pose, (v, w), steps);
                if let Some((d, a)) = hit {
                    if !admissible(v, w, d, a, self.limits.a_v, self.limits.a_w) {
                        continue;
                    }
                }
                if v.abs() < 1e-9 && w.abs() < 1e-9 {
                    continue; // standing still is not a plan
                }
                n_adm += 1;
                if v >= p.min_trans_vel {
                    can_translate = true;
                }
                let cost = self.score(end, max_cost, path, local_goal);
                if best.is_none_or(|(b, _)| cost < b) {
                    best = Some((cost, (v, w)));
                }
            }
        }
        DwaResult {
            command: best.map(|(_, c)| c),
            admissible: n_adm,
            samples: n,
            can_translate,
        }
    }

    /// Roll `(v, ω)` out from `pose` over `steps` steps of `sim_dt`, stopping at
    /// the first blocked cell: the last free pose, the highest cost passed, and
    /// the arc length and angle driven before the blocked cell (if one was hit).
    fn rollout(
        &self,
        costmap: &Costmap,
        pose: (f64, f64, f64),
        (v, w): (f64, f64),
        steps: usize,
    ) -> Rollout {
        let mut end = pose;
        let mut max_cost = 0u8;
        for k in 0..=steps {
            let t = k as f64 * self.params.sim_dt;
            let q = integrate_pose(pose.0, pose.1, pose.2, v, w, t);
            let c = costmap.cost_at_world(q.0, q.1);
            if blocked(c) {
                return Rollout {
                    end,
                    max_cost,
                    hit: Some((v.abs() * t, w.abs() * t)),
                };
            }
            if let Some(c) = c.filter(|&c| c != NO_INFORMATION) {
                max_cost = max_cost.max(c);
            }
            end = q;
        }
        Rollout {
            end,
            max_cost,
            hit: None,
        }
    }

    /// `base_local_planner`'s trajectory cost of a rollout ending at `end`:
    /// distance to the path, to the local goal, heading and obstacle cost.
    fn score(
        &self,
        end: (f64, f64, f64),
        max_cost: u8,
        path: &[(f64, f64)],
        local_goal: (f64, f64),
    ) -> f64 {
        let p = &self.params;
        let pd = path
            .iter()
            .map(|q| (q.0 - end.0).hypot(q.1 - end.1))
            .fold(f64::INFINITY, f64::min);
        let pd = if pd.is_finite() { pd } else { 0.0 };
        let fx = end.0 + p.forward_point_distance * end.2.cos();
        let fy = end.1 + p.forward_point_distance * end.2.sin();
        let gd = (end.0 - local_goal.0).hypot(end.1 - local_goal.1);
        let fd = (fx - local_goal.0).hypot(fy - local_goal.1);
        // 0 when the end heading points at the local goal, 1 when away.
        let heading = if gd > p.forward_point_distance {
            (fd - gd + p.forward_point_distance) / (2.0 * p.forward_point_distance)
        } else {
            0.0
        };
        p.path_distance_bias * pd
            + p.goal_distance_bias * gd
            + p.heading_bias * heading
            + p.occdist_scale * max_cost as f64 / 252.0
    }
}
