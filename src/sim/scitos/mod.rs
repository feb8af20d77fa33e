//! A simulated MetraLabs Scitos G5 running a `move_base`-like navigation stack on
//! a ROS map, the robot of Del Duchetto, Kucukyilmaz, Iocchi & Hanheide ("Don't
//! make the same mistakes again and again: learning local recovery policies for
//! navigation from human demonstrations", RA-L 2018).
//!
//! * [`ScitosBase`] — the base read from `robots/scitos.urdf` (wheel radius and
//!   speed limit, wheel separation, footprint, laser mount) with the navigation
//!   limits (accelerations, rotational speed) that a URDF does not hold;
//! * [`laser`] — the front SICK S300-like scanner: field of view, range, Gaussian
//!   range noise and mixed pixels at depth discontinuities;
//! * [`planner`] — the global planner: A* on the inflated global costmap (navfn's
//!   cost model);
//! * [`dwa`] — the Dynamic Window Approach local planner (Fox, Burgard & Thrun,
//!   IEEE RAM 1997) with `base_local_planner`'s trajectory scoring;
//! * [`world`] — [`ScitosWorld`]: base + laser + local (rolling, laser-marked) and
//!   global (static) costmaps + planners + `move_base`'s recovery behaviours,
//!   driving a route of topological edges; it is an [`anomaly::World`](crate::anomaly::World)
//!   and the [`MobileBase`](crate::recovery::nav_gp::MobileBase) the GP recovery drives;
//! * [`operator`] — the simulated human operator ([`ScitosOperator`], an
//!   [`anomaly::Human`](crate::anomaly::Human)) and its privileged teleoperation
//!   controller.
//!
//! Nothing in the world scripts a failure: the door and corner failures of the
//! paper come out of the stack (see [`world`] for the mechanism).

pub mod config;
pub mod dwa;
pub mod laser;
pub mod operator;
pub mod planner;
pub mod world;

pub use dwa::{Dwa, DwaParams, DwaResult};
pub use laser::{FrontLaser, LaserParams};
pub use operator::{OperatorParams, ScitosOperator};
pub use planner::plan_path;
pub use world::{Driver, NavEnv, NavMode, ScitosConfig, ScitosWorld, TracePoint};

use super::diff_drive::DiffDriveParams;
use crate::robot::RobotModel;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Errors of the Scitos simulation.
#[derive(Debug, thiserror::Error)]
pub enum ScitosError {
    /// The URDF could not be loaded.
    #[error(transparent)]
    Robot(#[from] crate::robot::RobotError),
    /// The URDF lacks something the base needs.
    #[error("{path}: {problem}")]
    Urdf {
        /// URDF file.
        path: PathBuf,
        /// What is missing or wrong.
        problem: String,
    },
    /// A map or topological map problem.
    #[error(transparent)]
    Nav(#[from] crate::nav::NavError),
    /// Invalid base parameters.
    #[error(transparent)]
    DiffDrive(#[from] crate::sim::diff_drive::DiffDriveError),
    /// Invalid configuration.
    #[error("invalid configuration: {0}")]
    Config(String),
    /// No global path exists.
    #[error("no global path from ({0:.2}, {1:.2}) to ({2:.2}, {3:.2})")]
    NoPath(f64, f64, f64, f64),
}

/// Navigation limits that a URDF does not hold (ROS `move_base` parameters of
/// the STRANDS Scitos configuration: `max_vel_x` 0.55, `acc_lim_x` 1.0,
/// `max_rot_vel` 1.0, `acc_lim_th` 2.0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NavLimits {
    /// Translational speed cap, m/s (the URDF's wheel limit caps it further).
    pub max_vel_x: f64,
    /// Reverse speed cap (≤ 0), m/s.
    pub min_vel_x: f64,
    /// Rotational speed cap, rad/s.
    pub max_rot_vel: f64,
    /// Translational acceleration limit, m/s².
    pub acc_lim_x: f64,
    /// Rotational acceleration limit, rad/s².
    pub acc_lim_th: f64,
}

impl Default for NavLimits {
    fn default() -> Self {
        Self {
            max_vel_x: 0.55,
            min_vel_x: -0.1,
            max_rot_vel: 1.0,
            acc_lim_x: 1.0,
            acc_lim_th: 2.0,
        }
    }
}

/// The Scitos G5 base as read from its URDF.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScitosBase {
    /// Kinematic limits and footprint for [`super::diff_drive::DiffDrive`].
    pub drive: DiffDriveParams,
    /// Wheel radius, m (`left_wheel` collision cylinder).
    pub wheel_radius: f64,
    /// Distance between the wheel centres, m.
    pub wheel_separation: f64,
    /// Laser position in the base frame `(x, y)`, m (`base_laser_joint`).
    pub laser_offset: [f64; 2],
}

impl ScitosBase {
    /// Read the base from a URDF: wheel speed limit × wheel radius caps the
    /// translational speed, `2 v_wheel / separation` the rotational one, the
    /// footprint is the largest `base_link` collision cylinder.
    pub fn from_urdf(path: &Path, limits: NavLimits) -> Result<Self, ScitosError> {
        let model = RobotModel::load(path)?;
        Self::from_model(&model, limits)
    }

    /// As [`from_urdf`](Self::from_urdf), from a loaded model.
    pub fn from_model(model: &RobotModel, limits: NavLimits) -> Result<Self, ScitosError> {
        let path = model.source().to_path_buf();
        let problem = |p: String| ScitosError::Urdf {
            path: path.clone(),
            problem: p,
        };
        let joint = |name: &str| {
            model
                .joint(name)
                .ok_or_else(|| problem(format!("no joint `{name}`")))
        };
        let left = joint("left_wheel_joint")?;
        let right = joint("right_wheel_joint")?;
        let laser = joint("base_laser_joint")?;
        let cyl_radius = |link: &str| -> Option<f64> {
            let l = model.urdf().links.iter().find(|l| l.name == link)?;
            l.collision
                .iter()
                .filter_map(|c| match c.geometry {
                    urdf_rs::Geometry::Cylinder { radius, .. } => Some(radius),
                    _ => None,
                })
                .fold(None, |m: Option<f64>, r| Some(m.map_or(r, |m| m.max(r))))
        };
        let wheel_radius = cyl_radius("left_wheel")
            .ok_or_else(|| problem("link `left_wheel` has no collision cylinder".into()))?;
        let footprint = cyl_radius("base_link")
            .ok_or_else(|| problem("link `base_link` has no collision cylinder".into()))?;
        let sep = (left.origin.translation.y - right.origin.translation.y).abs();
        let wheel_speed = left.limits.velocity.min(right.limits.velocity);
        if !(wheel_speed > 0.0 && sep > 0.0 && wheel_radius > 0.0) {
            return Err(problem(format!(
                "wheel velocity limit {wheel_speed}, separation {sep} and radius {wheel_radius} must be positive"
            )));
        }
        let v_wheel = wheel_speed * wheel_radius;
        let drive = DiffDriveParams {
            v_range: [
                limits.min_vel_x.max(-v_wheel),
                limits.max_vel_x.min(v_wheel),
            ],
            w_max: limits.max_rot_vel.min(2.0 * v_wheel / sep),
            a_v: limits.acc_lim_x,
            a_w: limits.acc_lim_th,
            radius: footprint,
        };
        drive.check()?;
        Ok(Self {
            drive,
            wheel_radius,
            wheel_separation: sep,
            laser_offset: [laser.origin.translation.x, laser.origin.translation.y],
        })
    }
}
