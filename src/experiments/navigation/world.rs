//! Stage 1: the world of the navigation experiments.

use super::NavExperimentError;
use crate::nav::{OccupancyGrid, TopoMap};
use crate::sim::scitos::{NavEnv, NavLimits, ScitosBase, ScitosConfig};
use std::path::Path;

/// The shared environment from a ROS map (`map_server` YAML), a topological
/// map (YAML) and the robot's URDF, with the default navigation limits and
/// stack configuration.
pub fn load_env(map: &Path, topo: &Path, urdf: &Path) -> Result<NavEnv, NavExperimentError> {
    let grid = OccupancyGrid::load(map)?;
    let topo = TopoMap::load(topo)?;
    let base = ScitosBase::from_urdf(urdf, NavLimits::default())?;
    Ok(NavEnv::new(grid, topo, base, ScitosConfig::default())?)
}
