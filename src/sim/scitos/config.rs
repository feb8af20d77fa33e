//! Configuration, shared environment and the small value types of the
//! simulated Scitos world (see [`super::world`]).

use super::dwa::DwaParams;
use super::laser::LaserParams;
use super::{ScitosBase, ScitosError};
use crate::nav::costmap::Costmap;
use crate::nav::map::OccupancyGrid;
use crate::nav::{InflationParams, TopoMap, VirtualLaser};
use crate::sim::diff_drive::OdometryNoise;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Configuration of the simulated navigation stack.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScitosConfig {
    /// Front laser.
    pub laser: LaserParams,
    /// Global costmap inflation (inscribed radius = footprint radius).
    pub global_inflation: InflationParams,
    /// Padding added to the footprint radius in the local costmap, m (default 0.05).
    pub footprint_padding: f64,
    /// Local costmap inflation radius, m (default 0.6).
    pub local_inflation_radius: f64,
    /// Local costmap cost scaling factor (default 10).
    pub local_cost_scaling: f64,
    /// Side of the rolling local costmap, m (default 6).
    pub local_window: f64,
    /// Laser scans kept in the local obstacle layer (default 5).
    pub persistence: usize,
    /// Local planner.
    pub dwa: DwaParams,
    /// Control period, s (default 0.1: 10 Hz).
    pub dt: f64,
    /// Goal position tolerance, m (default 0.1, `base_local_planner`'s).
    pub xy_goal_tolerance: f64,
    /// Goal yaw tolerance, rad (default 0.15).
    pub yaw_goal_tolerance: f64,
    /// Distance along the global path to the local goal, m (default 1.5).
    pub lookahead: f64,
    /// Seconds without an admissible command before recovery (default 3).
    pub controller_patience: f64,
    /// Seconds without translating `oscillation_distance` before recovery (default 8).
    pub oscillation_timeout: f64,
    /// See `oscillation_timeout`, m (default 0.2).
    pub oscillation_distance: f64,
    /// Rotate-recovery speed, rad/s (default 0.6).
    pub rotate_recovery_speed: f64,
    /// Virtual 360° laser of the features (30 rays, 3 m).
    pub virtual_laser: VirtualLaser,
    /// Virtual scans kept for feature windows (default 20).
    pub feature_history: usize,
    /// Odometry noise of the base.
    pub odometry_noise: OdometryNoise,
    /// Time limit per edge, s (default 60).
    pub leg_timeout: f64,
    /// Start pose noise σ (m, rad) around the first waypoint (default 0.05, 0.05).
    pub start_noise: (f64, f64),
}

impl Default for ScitosConfig {
    fn default() -> Self {
        Self {
            laser: LaserParams::default(),
            global_inflation: InflationParams::default(),
            footprint_padding: 0.05,
            local_inflation_radius: 0.6,
            local_cost_scaling: 10.0,
            local_window: 6.0,
            persistence: 5,
            dwa: DwaParams::default(),
            dt: 0.1,
            xy_goal_tolerance: 0.1,
            yaw_goal_tolerance: 0.15,
            lookahead: 1.5,
            controller_patience: 3.0,
            oscillation_timeout: 8.0,
            oscillation_distance: 0.2,
            rotate_recovery_speed: 0.6,
            virtual_laser: VirtualLaser::default(),
            feature_history: 20,
            odometry_noise: OdometryNoise::default(),
            leg_timeout: 60.0,
            start_noise: (0.05, 0.05),
        }
    }
}

/// The map, costmaps and robot shared by many worlds (cheap to clone).
#[derive(Debug, Clone)]
pub struct NavEnv {
    /// True occupancy grid.
    pub grid: Arc<OccupancyGrid>,
    /// Global costmap.
    pub global: Arc<Costmap>,
    /// Topological map.
    pub topo: Arc<TopoMap>,
    /// The base.
    pub base: ScitosBase,
    /// Stack configuration.
    pub cfg: ScitosConfig,
}

impl NavEnv {
    /// Build the global costmap; the global inflation's inscribed radius is set
    /// to the footprint radius.
    pub fn new(
        grid: OccupancyGrid,
        topo: TopoMap,
        base: ScitosBase,
        mut cfg: ScitosConfig,
    ) -> Result<Self, ScitosError> {
        cfg.laser.check()?;
        cfg.dwa.check()?;
        if !(cfg.dt > 0.0 && cfg.persistence >= 1 && cfg.feature_history >= 1) {
            return Err(ScitosError::Config(
                "dt > 0, persistence ≥ 1 and feature_history ≥ 1 required".into(),
            ));
        }
        cfg.global_inflation.inscribed_radius = base.drive.radius;
        cfg.global_inflation.inflation_radius =
            cfg.global_inflation.inflation_radius.max(base.drive.radius);
        let global = Costmap::from_grid(&grid, cfg.global_inflation)?;
        Ok(Self {
            grid: Arc::new(grid),
            global: Arc::new(global),
            topo: Arc::new(topo),
            base,
            cfg,
        })
    }

    /// The local costmap's inflation.
    pub fn local_inflation(&self) -> InflationParams {
        let r = self.base.drive.radius + self.cfg.footprint_padding;
        InflationParams {
            inscribed_radius: r,
            inflation_radius: self.cfg.local_inflation_radius.max(r),
            cost_scaling_factor: self.cfg.local_cost_scaling,
            unknown_is_lethal: false,
        }
    }
}

/// Who commanded a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Driver {
    /// The navigation stack.
    Nominal,
    /// A learned recovery policy.
    Recovery,
    /// The human operator (teleoperation).
    Teleop,
}

/// One step of the true trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TracePoint {
    /// Time, s.
    pub t: f64,
    /// True pose.
    pub x: f64,
    /// True pose.
    pub y: f64,
    /// True heading.
    pub theta: f64,
    /// Who drove.
    pub driver: Driver,
    /// Edge index in the route.
    pub leg: usize,
}

/// State of the navigation stack.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum NavMode {
    /// Following the global path with the DWA.
    Following,
    /// Within the goal tolerance: turning to the goal's yaw.
    RotateToGoal,
    /// `move_base`'s rotate recovery; angle left to turn (rad).
    RotateRecovery(f64),
    /// Another controller drives (recovery policy, teleoperation).
    External,
    /// Route finished or timed out.
    Done,
}
