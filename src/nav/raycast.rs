//! Ray casting in grids and the virtual laser scan of Del Duchetto et al. (RA-L
//! 2018).
//!
//! * [`cast_ray`]: exact grid traversal of Amanatides & Woo ("A fast voxel
//!   traversal algorithm for ray tracing", Eurographics 1987): the ray visits every
//!   cell it crosses, in order, and the distance returned is where it *enters* the
//!   first blocking cell (0 when it starts in one).
//! * [`VirtualLaser`]: `N` rays (default 30) cast from the robot centre in the
//!   local costmap, ray `i` at heading `θ + 2πi/N`, each returning the distance to
//!   the first obstacle or the maximum radius when none is within it.
//! * [`ScanWindow`]: the last `W` scans (default 10) stacked, oldest first, into
//!   one feature vector of length `N·W` — the GP's input.

use super::costmap::{Costmap, LETHAL, NO_INFORMATION};
use super::map::{Cell, GridGeometry, OccupancyGrid};
use super::NavError;
use std::collections::VecDeque;

/// A grid in which rays can be cast.
pub trait Blocking {
    /// Geometry of the grid.
    fn geometry(&self) -> &GridGeometry;
    /// Whether cell `(ix, iy)` (inside the grid) stops a ray.
    fn blocks(&self, ix: usize, iy: usize) -> bool;
}

impl Blocking for OccupancyGrid {
    fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }
    /// Occupied cells block; free and unknown cells do not.
    fn blocks(&self, ix: usize, iy: usize) -> bool {
        self.cell(ix, iy) == Cell::Occupied
    }
}

impl Blocking for Costmap {
    fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }
    /// Lethal cells (obstacles) block; inflated, free and unknown cells do not.
    fn blocks(&self, ix: usize, iy: usize) -> bool {
        self.cost(ix, iy) == Some(LETHAL)
    }
}

/// A costmap in which every cell of cost `≥ threshold` (except
/// [`NO_INFORMATION`]) blocks — e.g. `INSCRIBED` to measure clearance.
#[derive(Debug, Clone, Copy)]
pub struct CostThreshold<'a> {
    /// The costmap.
    pub costmap: &'a Costmap,
    /// Lowest blocking cost.
    pub threshold: u8,
}

impl Blocking for CostThreshold<'_> {
    fn geometry(&self) -> &GridGeometry {
        &self.costmap.geometry
    }
    fn blocks(&self, ix: usize, iy: usize) -> bool {
        matches!(self.costmap.cost(ix, iy), Some(c) if c >= self.threshold && c != NO_INFORMATION)
    }
}

/// Result of one ray.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    /// Distance travelled (m): to the blocking cell's boundary, or `max_range`.
    pub distance: f64,
    /// The blocking cell, if one was hit within range.
    pub cell: Option<(usize, usize)>,
}

/// Cast one ray from world point `(x, y)` at world heading `angle` up to
/// `max_range` metres (Amanatides–Woo). A ray that starts outside the grid, or
/// leaves it, hits nothing.
pub fn cast_ray<B: Blocking + ?Sized>(
    map: &B,
    x: f64,
    y: f64,
    angle: f64,
    max_range: f64,
) -> RayHit {
    let g = *map.geometry();
    let miss = RayHit {
        distance: max_range,
        cell: None,
    };
    let (gx, gy) = g.world_to_grid(x, y);
    let inside = |ix: isize, iy: isize| {
        ix >= 0 && iy >= 0 && (ix as usize) < g.width && (iy as usize) < g.height
    };
    let (mut ix, mut iy) = (gx.floor() as isize, gy.floor() as isize);
    if !inside(ix, iy) || max_range.is_nan() || max_range <= 0.0 {
        return miss;
    }
    let (dy, dx) = (angle - g.origin[2]).sin_cos();
    let range = max_range / g.resolution; // in cells
    let step_x: isize = if dx > 0.0 { 1 } else { -1 };
    let step_y: isize = if dy > 0.0 { 1 } else { -1 };
    let t_delta_x = if dx != 0.0 {
        1.0 / dx.abs()
    } else {
        f64::INFINITY
    };
    let t_delta_y = if dy != 0.0 {
        1.0 / dy.abs()
    } else {
        f64::INFINITY
    };
    let mut t_max_x = if dx > 0.0 {
        (ix as f64 + 1.0 - gx) / dx
    } else if dx < 0.0 {
        (gx - ix as f64) / -dx
    } else {
        f64::INFINITY
    };
    let mut t_max_y = if dy > 0.0 {
        (iy as f64 + 1.0 - gy) / dy
    } else if dy < 0.0 {
        (gy - iy as f64) / -dy
    } else {
        f64::INFINITY
    };
    let mut t = 0.0;
    loop {
        if map.blocks(ix as usize, iy as usize) {
            return RayHit {
                distance: t * g.resolution,
                cell: Some((ix as usize, iy as usize)),
            };
        }
        if t_max_x < t_max_y {
            t = t_max_x;
            t_max_x += t_delta_x;
            ix += step_x;
        } else {
            t = t_max_y;
            t_max_y += t_delta_y;
            iy += step_y;
        }
        if t > range || !inside(ix, iy) {
            return miss;
        }
    }
}

/// The virtual 360° laser of the paper.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VirtualLaser {
    /// Number of rays `N` (default 30).
    pub n_rays: usize,
    /// Radius of the scan (m). The paper casts within the local costmap; the
    /// default of 3 m (half of a 6 m rolling window) is this crate's choice.
    pub max_range: f64,
}

impl Default for VirtualLaser {
    fn default() -> Self {
        Self {
            n_rays: 30,
            max_range: 3.0,
        }
    }
}

impl VirtualLaser {
    /// A laser with `n_rays ≥ 1` rays and a positive finite radius.
    pub fn new(n_rays: usize, max_range: f64) -> Result<Self, NavError> {
        if n_rays == 0 {
            return Err(NavError::InvalidParam {
                name: "n_rays",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        if !(max_range.is_finite() && max_range > 0.0) {
            return Err(NavError::InvalidParam {
                name: "max_range",
                value: max_range,
                reason: "must be finite and > 0",
            });
        }
        Ok(Self { n_rays, max_range })
    }

    /// Distances of the `N` rays from the robot at `(x, y)` with heading `theta`;
    /// ray `i` points at `theta + 2πi/N`.
    pub fn scan<B: Blocking + ?Sized>(&self, map: &B, x: f64, y: f64, theta: f64) -> Vec<f64> {
        (0..self.n_rays)
            .map(|i| {
                let a = theta + std::f64::consts::TAU * i as f64 / self.n_rays as f64;
                cast_ray(map, x, y, a, self.max_range).distance
            })
            .collect()
    }
}

/// The last `W` scans stacked into one feature vector (oldest first).
#[derive(Debug, Clone, PartialEq)]
pub struct ScanWindow {
    n_rays: usize,
    window: usize,
    scans: VecDeque<Vec<f64>>,
}

impl ScanWindow {
    /// A window of `window ≥ 1` scans of `n_rays ≥ 1` rays (paper: 10 × 30).
    pub fn new(n_rays: usize, window: usize) -> Result<Self, NavError> {
        if n_rays == 0 || window == 0 {
            return Err(NavError::InvalidParam {
                name: if n_rays == 0 { "n_rays" } else { "window" },
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        Ok(Self {
            n_rays,
            window,
            scans: VecDeque::with_capacity(window),
        })
    }

    /// Add the newest scan, dropping the oldest when full.
    pub fn push(&mut self, scan: Vec<f64>) -> Result<(), NavError> {
        if scan.len() != self.n_rays {
            return Err(NavError::InvalidParam {
                name: "scan length",
                value: scan.len() as f64,
                reason: "must equal the window's n_rays",
            });
        }
        if self.scans.len() == self.window {
            self.scans.pop_front();
        }
        self.scans.push_back(scan);
        Ok(())
    }

    /// Whether `W` scans have been pushed.
    pub fn is_full(&self) -> bool {
        self.scans.len() == self.window
    }

    /// Scans held.
    pub fn len(&self) -> usize {
        self.scans.len()
    }

    /// Whether no scan is held.
    pub fn is_empty(&self) -> bool {
        self.scans.is_empty()
    }

    /// Length of the feature vector, `N·W`.
    pub fn feature_len(&self) -> usize {
        self.n_rays * self.window
    }

    /// The stacked feature vector (oldest scan first), once full.
    pub fn features(&self) -> Option<Vec<f64>> {
        self.is_full()
            .then(|| self.scans.iter().flatten().copied().collect())
    }

    /// The stacked feature vector, the oldest scan repeated in front while the
    /// window is not yet full; `None` when empty.
    pub fn features_padded(&self) -> Option<Vec<f64>> {
        let first = self.scans.front()?;
        let mut out = Vec::with_capacity(self.feature_len());
        for _ in self.scans.len()..self.window {
            out.extend_from_slice(first);
        }
        for s in &self.scans {
            out.extend_from_slice(s);
        }
        Some(out)
    }

    /// Forget all scans.
    pub fn clear(&mut self) {
        self.scans.clear();
    }
}
