//! A `costmap_2d`-style costmap (ROS navigation) built from an occupancy grid, with
//! the inflation of its `InflationLayer`.
//!
//! Costs (`u8`), as in `costmap_2d/cost_values.h`:
//! * [`LETHAL`] = 254 on occupied cells;
//! * [`INSCRIBED`] = 253 within the robot's inscribed radius of an obstacle;
//! * `⌊252 · exp(−s (d − r_inscribed))⌋` at distance `d` up to the inflation radius
//!   (`s` = `cost_scaling_factor`), as `InflationLayer::computeCost`;
//! * [`FREE`] = 0 beyond the inflation radius;
//! * [`NO_INFORMATION`] = 255 on unknown cells (unless `unknown_is_lethal`).
//!
//! Distances are Euclidean between cell centres (in metres), exact within the
//! inflation radius.

use super::map::{Cell, GridGeometry, OccupancyGrid};
use super::NavError;
use serde::{Deserialize, Serialize};

/// Cost of a cell holding an obstacle.
pub const LETHAL: u8 = 254;
/// Cost of a cell within the inscribed radius of an obstacle.
pub const INSCRIBED: u8 = 253;
/// Cost of an unknown cell.
pub const NO_INFORMATION: u8 = 255;
/// Cost of a free cell far from obstacles.
pub const FREE: u8 = 0;

/// Inflation parameters (`costmap_2d` `inflation_layer` names).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InflationParams {
    /// Radius of the largest circle inside the footprint (m); default 0.3 (about a
    /// Scitos G5's half width).
    pub inscribed_radius: f64,
    /// Distance beyond which no cost is added (m); default 0.55 (ROS default).
    pub inflation_radius: f64,
    /// Exponential decay rate `s` (1/m); default 10 (ROS default).
    pub cost_scaling_factor: f64,
    /// Treat unknown cells as obstacles (default false: they get
    /// [`NO_INFORMATION`]).
    pub unknown_is_lethal: bool,
}

impl Default for InflationParams {
    fn default() -> Self {
        Self {
            inscribed_radius: 0.3,
            inflation_radius: 0.55,
            cost_scaling_factor: 10.0,
            unknown_is_lethal: false,
        }
    }
}

impl InflationParams {
    /// Validate (radii ≥ 0, inscribed ≤ inflation, scaling > 0).
    pub fn check(&self) -> Result<(), NavError> {
        let bad = |name, value, reason| {
            Err(NavError::InvalidParam {
                name,
                value,
                reason,
            })
        };
        if !(self.inscribed_radius.is_finite() && self.inscribed_radius >= 0.0) {
            return bad(
                "inscribed_radius",
                self.inscribed_radius,
                "must be finite and >= 0",
            );
        }
        if !(self.inflation_radius.is_finite() && self.inflation_radius >= self.inscribed_radius) {
            return bad(
                "inflation_radius",
                self.inflation_radius,
                "must be finite and >= inscribed_radius",
            );
        }
        if !(self.cost_scaling_factor.is_finite() && self.cost_scaling_factor > 0.0) {
            return bad(
                "cost_scaling_factor",
                self.cost_scaling_factor,
                "must be finite and > 0",
            );
        }
        Ok(())
    }

    /// Cost at distance `d` (m) from the nearest obstacle
    /// (`InflationLayer::computeCost`).
    pub fn cost_at(&self, d: f64) -> u8 {
        // Distances are multiples of the resolution: compare with a tolerance so
        // that 6 × 0.05 m counts as the 0.3 m radius.
        const EPS: f64 = 1e-9;
        if d <= 0.0 {
            LETHAL
        } else if d <= self.inscribed_radius + EPS {
            INSCRIBED
        } else if d > self.inflation_radius + EPS {
            FREE
        } else {
            let f = (-self.cost_scaling_factor * (d - self.inscribed_radius)).exp();
            ((INSCRIBED as f64 - 1.0) * f) as u8
        }
    }
}

/// A 2-D costmap (row-major, row 0 at the bottom, like the grid it came from).
#[derive(Debug, Clone, PartialEq)]
pub struct Costmap {
    /// Geometry (same as the source grid, or a window of it).
    pub geometry: GridGeometry,
    /// Cost per cell.
    pub costs: Vec<u8>,
    /// Inflation used.
    pub params: InflationParams,
}

impl Costmap {
    /// Build from a grid: obstacles lethal, inflated (see the module docs).
    pub fn from_grid(grid: &OccupancyGrid, params: InflationParams) -> Result<Self, NavError> {
        params.check()?;
        let g = grid.geometry;
        let (w, h) = (g.width, g.height);
        let mut dist = vec![f64::INFINITY; w * h];
        let r_cells = (params.inflation_radius / g.resolution).ceil() as isize;
        let mut obstacle = vec![false; w * h];
        for iy in 0..h {
            for ix in 0..w {
                let c = grid.cell(ix, iy);
                if c == Cell::Occupied || (params.unknown_is_lethal && c == Cell::Unknown) {
                    obstacle[g.index(ix, iy)] = true;
                }
            }
        }
        // Stamp a disc around every obstacle cell that borders a non-obstacle cell
        // (interior obstacle cells cannot be nearest to a free cell).
        for iy in 0..h {
            for ix in 0..w {
                let i = g.index(ix, iy);
                if !obstacle[i] {
                    continue;
                }
                dist[i] = 0.0;
                let border = [(-1isize, 0isize), (1, 0), (0, -1), (0, 1)]
                    .iter()
                    .any(|(dx, dy)| {
                        let (nx, ny) = (ix as isize + dx, iy as isize + dy);
                        nx >= 0
                            && ny >= 0
                            && (nx as usize) < w
                            && (ny as usize) < h
                            && !obstacle[g.index(nx as usize, ny as usize)]
                    });
                if !border {
                    continue;
                }
                for dy in -r_cells..=r_cells {
                    let ny = iy as isize + dy;
                    if ny < 0 || ny as usize >= h {
                        continue;
                    }
                    for dx in -r_cells..=r_cells {
                        let nx = ix as isize + dx;
                        if nx < 0 || nx as usize >= w {
                            continue;
                        }
                        let d = ((dx * dx + dy * dy) as f64).sqrt() * g.resolution;
                        let j = g.index(nx as usize, ny as usize);
                        if d < dist[j] {
                            dist[j] = d;
                        }
                    }
                }
            }
        }
        let costs = (0..w * h)
            .map(|i| {
                let (ix, iy) = (i % w, i / w);
                if obstacle[i] {
                    LETHAL
                } else if grid.cell(ix, iy) == Cell::Unknown {
                    NO_INFORMATION
                } else {
                    params.cost_at(dist[i])
                }
            })
            .collect();
        Ok(Self {
            geometry: g,
            costs,
            params,
        })
    }

    /// Cost at `(ix, iy)`; `None` outside.
    pub fn cost(&self, ix: usize, iy: usize) -> Option<u8> {
        (ix < self.geometry.width && iy < self.geometry.height)
            .then(|| self.costs[self.geometry.index(ix, iy)])
    }

    /// Cost at a world point; `None` outside the map.
    pub fn cost_at_world(&self, x: f64, y: f64) -> Option<u8> {
        let (ix, iy) = self.geometry.world_to_cell(x, y)?;
        self.cost(ix, iy)
    }

    /// World → cell (see [`GridGeometry::world_to_cell`]).
    pub fn world_to_cell(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        self.geometry.world_to_cell(x, y)
    }

    /// Cell centre → world (see [`GridGeometry::cell_to_world`]).
    pub fn cell_to_world(&self, ix: usize, iy: usize) -> (f64, f64) {
        self.geometry.cell_to_world(ix, iy)
    }

    /// A rolling-window local costmap (`costmap_2d` `rolling_window`): a
    /// `size × size` m square, axis-aligned with this map, whose cell grid is this
    /// map's, centred (to the nearest cell) on `(x, y)`. Cells outside the map are
    /// [`NO_INFORMATION`].
    pub fn local_window(&self, x: f64, y: f64, size: f64) -> Costmap {
        let g = self.geometry;
        let n = ((size / g.resolution).round() as usize).max(1);
        let (gx, gy) = g.world_to_grid(x, y);
        let x0 = (gx - n as f64 / 2.0).round() as isize;
        let y0 = (gy - n as f64 / 2.0).round() as isize;
        let mut costs = vec![NO_INFORMATION; n * n];
        for j in 0..n {
            for i in 0..n {
                let (sx, sy) = (x0 + i as isize, y0 + j as isize);
                if sx >= 0 && sy >= 0 {
                    if let Some(c) = self.cost(sx as usize, sy as usize) {
                        costs[j * n + i] = c;
                    }
                }
            }
        }
        let (s, c) = g.origin[2].sin_cos();
        let (ox, oy) = (x0 as f64 * g.resolution, y0 as f64 * g.resolution);
        Costmap {
            geometry: GridGeometry {
                width: n,
                height: n,
                resolution: g.resolution,
                origin: [
                    g.origin[0] + c * ox - s * oy,
                    g.origin[1] + s * ox + c * oy,
                    g.origin[2],
                ],
            },
            costs,
            params: self.params,
        }
    }
}
