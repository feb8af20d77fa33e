//! A differential-drive base on an occupancy grid: the kinematics both mobile
//! worlds share (the Scitos G5 of the navigation recovery, the iRobot-Create-like
//! robot of MS2L).
//!
//! The state is the pose `(x, y, θ)` and the body velocities `(v, ω)`. A command
//! `(v*, ω*)` is first limited to the velocity box and then approached at the
//! acceleration limits (`|Δv| ≤ a_v·dt`, `|Δω| ≤ a_ω·dt`), as a motor controller
//! does; the pose is integrated exactly for constant `(v, ω)` over the step
//! (arc of radius `v/ω`; a straight line when `ω = 0`). A circular footprint
//! collides when any occupied cell lies within the radius of the centre.
//! Odometry accumulates the commanded motion with multiplicative Gaussian noise
//! on each step's translation and rotation (the usual odometry motion model,
//! Thrun, Burgard & Fox, *Probabilistic Robotics*, §5.4).

use crate::nav::{Cell, OccupancyGrid};
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Invalid parameters of a differential-drive base.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DiffDriveError {
    /// A limit or the radius is NaN or infinite.
    #[error("diff-drive parameters must be finite")]
    NonFinite,
    /// The velocity range does not contain 0.
    #[error("v_range must satisfy min ≤ 0 < max, got {0:?}")]
    VelocityRange([f64; 2]),
    /// A limit or the radius is not positive.
    #[error("w_max, a_v, a_w and radius must be positive")]
    NonPositive,
}

/// Limits and size of a differential-drive base.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DiffDriveParams {
    /// Translational speed limits `[min, max]`, m/s (min may be negative: reverse).
    pub v_range: [f64; 2],
    /// Rotational speed limit `|ω| ≤ w_max`, rad/s.
    pub w_max: f64,
    /// Translational acceleration limit, m/s².
    pub a_v: f64,
    /// Rotational acceleration limit, rad/s².
    pub a_w: f64,
    /// Radius of the circular footprint, m.
    pub radius: f64,
}

impl DiffDriveParams {
    /// Check the values: finite, `v_range[0] ≤ 0 ≤ v_range[1]`, positive limits and radius.
    pub fn check(&self) -> Result<(), DiffDriveError> {
        let all = [
            self.v_range[0],
            self.v_range[1],
            self.w_max,
            self.a_v,
            self.a_w,
            self.radius,
        ];
        if all.iter().any(|v| !v.is_finite()) {
            return Err(DiffDriveError::NonFinite);
        }
        if !(self.v_range[0] <= 0.0 && self.v_range[1] > 0.0) {
            return Err(DiffDriveError::VelocityRange(self.v_range));
        }
        if self.w_max <= 0.0 || self.a_v <= 0.0 || self.a_w <= 0.0 || self.radius <= 0.0 {
            return Err(DiffDriveError::NonPositive);
        }
        Ok(())
    }
}

/// Pose and body velocity of the base.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct BaseState {
    /// Position, m.
    pub x: f64,
    /// Position, m.
    pub y: f64,
    /// Heading, rad, in (−π, π].
    pub theta: f64,
    /// Translational velocity, m/s.
    pub v: f64,
    /// Rotational velocity, rad/s.
    pub w: f64,
}

/// Wrap an angle to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut r = a % two_pi;
    if r <= -std::f64::consts::PI {
        r += two_pi;
    } else if r > std::f64::consts::PI {
        r -= two_pi;
    }
    r
}

/// Pose after driving at constant `(v, w)` for `dt` from `(x, y, θ)` (exact arc).
pub fn integrate_pose(x: f64, y: f64, theta: f64, v: f64, w: f64, dt: f64) -> (f64, f64, f64) {
    if w.abs() < 1e-9 {
        (
            x + v * dt * theta.cos(),
            y + v * dt * theta.sin(),
            wrap_angle(theta + w * dt),
        )
    } else {
        let r = v / w;
        let th1 = theta + w * dt;
        (
            x + r * (th1.sin() - theta.sin()),
            y - r * (th1.cos() - theta.cos()),
            wrap_angle(th1),
        )
    }
}

/// The velocity reachable in one step from `(v, w)` towards the command.
pub fn limit_command(
    p: &DiffDriveParams,
    v: f64,
    w: f64,
    cmd_v: f64,
    cmd_w: f64,
    dt: f64,
) -> (f64, f64) {
    let tv = cmd_v.clamp(p.v_range[0], p.v_range[1]);
    let tw = cmd_w.clamp(-p.w_max, p.w_max);
    let nv = v + (tv - v).clamp(-p.a_v * dt, p.a_v * dt);
    let nw = w + (tw - w).clamp(-p.a_w * dt, p.a_w * dt);
    (nv, nw)
}

/// Whether a disc of `radius` at `(x, y)` overlaps an occupied cell (cells
/// outside the grid count as occupied: the robot may not leave the map).
pub fn disc_collides(grid: &OccupancyGrid, x: f64, y: f64, radius: f64) -> bool {
    let g = &grid.geometry;
    let res = g.resolution;
    let (gx, gy) = g.world_to_grid(x, y);
    let r_cells = radius / res;
    let (x0, x1) = ((gx - r_cells).floor() as i64, (gx + r_cells).floor() as i64);
    let (y0, y1) = ((gy - r_cells).floor() as i64, (gy + r_cells).floor() as i64);
    for iy in y0..=y1 {
        for ix in x0..=x1 {
            // Distance from the centre to the nearest point of the cell.
            let dx = (gx - gx.clamp(ix as f64, ix as f64 + 1.0)) * res;
            let dy = (gy - gy.clamp(iy as f64, iy as f64 + 1.0)) * res;
            if dx * dx + dy * dy > radius * radius {
                continue;
            }
            if ix < 0 || iy < 0 || ix as usize >= g.width || iy as usize >= g.height {
                return true;
            }
            if grid.cell(ix as usize, iy as usize) == Cell::Occupied {
                return true;
            }
        }
    }
    false
}

/// Odometry noise: standard deviations relative to each step's motion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OdometryNoise {
    /// Relative σ of the translation per step.
    pub translation: f64,
    /// Relative σ of the rotation per step.
    pub rotation: f64,
}

impl Default for OdometryNoise {
    /// 2 % translation, 2 % rotation.
    fn default() -> Self {
        Self {
            translation: 0.02,
            rotation: 0.02,
        }
    }
}

/// Result of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepResult {
    /// Whether the motion was stopped by a collision (the base did not move).
    pub collided: bool,
}

/// A differential-drive base in a grid world, with noisy odometry.
#[derive(Debug, Clone)]
pub struct DiffDrive {
    /// Limits and footprint.
    pub params: DiffDriveParams,
    /// True state.
    pub state: BaseState,
    /// Odometry estimate of the pose `(x, y, θ)`.
    pub odometry: (f64, f64, f64),
    /// Odometry noise.
    pub noise: OdometryNoise,
    /// Distance driven (true), m.
    pub distance: f64,
}

impl DiffDrive {
    /// A base at rest at `(x, y, θ)`.
    pub fn new(
        params: DiffDriveParams,
        x: f64,
        y: f64,
        theta: f64,
    ) -> Result<Self, DiffDriveError> {
        params.check()?;
        Ok(Self {
            params,
            state: BaseState {
                x,
                y,
                theta: wrap_angle(theta),
                v: 0.0,
                w: 0.0,
            },
            odometry: (x, y, wrap_angle(theta)),
            noise: OdometryNoise::default(),
            distance: 0.0,
        })
    }

    /// Apply command `(v*, ω*)` for `dt` s. On collision the base stays where it
    /// was and its velocity drops to zero (a bumper stop).
    pub fn step(
        &mut self,
        grid: &OccupancyGrid,
        cmd_v: f64,
        cmd_w: f64,
        dt: f64,
        rng: &mut StdRng,
    ) -> StepResult {
        let s = self.state;
        let (v, w) = limit_command(&self.params, s.v, s.w, cmd_v, cmd_w, dt);
        let (x, y, th) = integrate_pose(s.x, s.y, s.theta, v, w, dt);
        if disc_collides(grid, x, y, self.params.radius) {
            self.state.v = 0.0;
            self.state.w = 0.0;
            return StepResult { collided: true };
        }
        self.distance += (x - s.x).hypot(y - s.y);
        self.state = BaseState {
            x,
            y,
            theta: th,
            v,
            w,
        };
        let nt: f64 = StandardNormal.sample(rng);
        let nr: f64 = StandardNormal.sample(rng);
        let dv = v * (1.0 + self.noise.translation * nt);
        let dw = w * (1.0 + self.noise.rotation * nr);
        let (ox, oy, ot) = self.odometry;
        self.odometry = integrate_pose(ox, oy, ot, dv, dw, dt);
        StepResult { collided: false }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn params() -> DiffDriveParams {
        DiffDriveParams {
            v_range: [-0.2, 0.55],
            w_max: 1.0,
            a_v: 1.0,
            a_w: 2.0,
            radius: 0.3,
        }
    }

    #[test]
    fn arc_integration_matches_small_steps() {
        let (mut x, mut y, mut th) = (0.0, 0.0, 0.3);
        for _ in 0..10_000 {
            (x, y, th) = integrate_pose(x, y, th, 0.5, 0.7, 1e-4);
        }
        let (ex, ey, et) = integrate_pose(0.0, 0.0, 0.3, 0.5, 0.7, 1.0);
        assert!((x - ex).abs() < 1e-9 && (y - ey).abs() < 1e-9 && (th - et).abs() < 1e-9);
        // Full circle returns home.
        let w = 1.0;
        let (cx, cy, _) = integrate_pose(1.0, 2.0, 0.0, 0.5, w, std::f64::consts::TAU / w);
        assert!((cx - 1.0).abs() < 1e-9 && (cy - 2.0).abs() < 1e-9);
    }

    #[test]
    fn acceleration_and_speed_limits() {
        let p = params();
        let (v, w) = limit_command(&p, 0.0, 0.0, 5.0, -5.0, 0.1);
        assert!((v - 0.1).abs() < 1e-12 && (w + 0.2).abs() < 1e-12);
        let (v, _) = limit_command(&p, 0.5, 0.0, 5.0, 0.0, 1.0);
        assert_eq!(v, 0.55);
        let (v, _) = limit_command(&p, 0.0, 0.0, -5.0, 0.0, 1.0);
        assert_eq!(v, -0.2);
        assert!(DiffDriveParams { radius: 0.0, ..p }.check().is_err());
    }

    #[test]
    fn collides_with_walls_and_map_edge() {
        let mut g = OccupancyGrid::new(100, 100, 0.05, [0.0, 0.0, 0.0], 0);
        for iy in 0..100 {
            g.set(60, iy, 100); // wall at x ∈ [3.0, 3.05)
        }
        assert!(!disc_collides(&g, 2.0, 2.5, 0.3));
        assert!(!disc_collides(&g, 2.69, 2.5, 0.3));
        assert!(disc_collides(&g, 2.71, 2.5, 0.3));
        assert!(disc_collides(&g, 0.1, 2.5, 0.3)); // leaves the map
        let mut rng = StdRng::seed_from_u64(1);
        let mut b = DiffDrive::new(params(), 2.0, 2.5, 0.0).unwrap();
        let mut hit = false;
        for _ in 0..200 {
            hit |= b.step(&g, 0.5, 0.0, 0.1, &mut rng).collided;
        }
        assert!(hit);
        assert!(b.state.x < 2.7 && b.state.x > 2.6, "{}", b.state.x);
    }
}
