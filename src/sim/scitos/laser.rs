//! The front laser scanner (a SICK S300 on the Scitos G5: 270° field of view).
//!
//! Each beam is cast in the true occupancy grid ([`crate::nav::cast_ray`]). Two
//! effects of real scanners are modelled:
//! * Gaussian range noise (σ a few centimetres);
//! * **mixed pixels** at depth discontinuities: a beam has a finite width, and
//!   when its footprint straddles an edge the scanner returns a range between the
//!   foreground and the background (Hebert & Krotkov, "3-D measurements from
//!   imaging laser radars", IVC 1992; Tuley, Vandapel & Hebert, ICRA 2005). The
//!   beam is cast at both of its edges (±½ beam width); when the two ranges differ
//!   by more than `mixed_jump`, the return is drawn uniformly between them.
//!
//! Ranges beyond `max_range` are "no return" (`None`).

use super::ScitosError;
use crate::nav::{cast_ray, OccupancyGrid};
use rand::rngs::StdRng;
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Scanner parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LaserParams {
    /// Field of view, rad, centred on the robot's heading (default 270°).
    pub fov: f64,
    /// Number of beams over the field of view (default 271: 1° apart).
    pub n_beams: usize,
    /// Maximum range, m (default 8).
    pub max_range: f64,
    /// Range noise σ, m (default 0.03).
    pub range_noise: f64,
    /// Beam width, rad (default 0.5°).
    pub beam_width: f64,
    /// Range difference between the beam's edges above which it returns a mixed
    /// pixel, m (default 0.15).
    pub mixed_jump: f64,
}

impl Default for LaserParams {
    fn default() -> Self {
        Self {
            fov: 270f64.to_radians(),
            n_beams: 271,
            max_range: 8.0,
            range_noise: 0.03,
            beam_width: 0.5f64.to_radians(),
            mixed_jump: 0.15,
        }
    }
}

impl LaserParams {
    /// Validate.
    pub fn check(&self) -> Result<(), ScitosError> {
        if !(self.fov > 0.0 && self.fov <= std::f64::consts::TAU) {
            return Err(ScitosError::Config(format!(
                "laser fov {} must be in (0, 2π]",
                self.fov
            )));
        }
        if self.n_beams < 2 {
            return Err(ScitosError::Config("laser needs at least 2 beams".into()));
        }
        if !(self.max_range > 0.0 && self.range_noise >= 0.0 && self.beam_width >= 0.0) {
            return Err(ScitosError::Config(
                "laser max_range > 0, range_noise ≥ 0, beam_width ≥ 0".into(),
            ));
        }
        Ok(())
    }
}

/// A front laser mounted at `offset` (base frame) on the robot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FrontLaser {
    /// Parameters.
    pub params: LaserParams,
    /// Mount position in the base frame, m.
    pub offset: [f64; 2],
}

impl FrontLaser {
    /// Bearing of beam `i` relative to the robot heading.
    pub fn bearing(&self, i: usize) -> f64 {
        let p = &self.params;
        -0.5 * p.fov + p.fov * i as f64 / (p.n_beams - 1) as f64
    }

    /// One scan from the true pose `(x, y, θ)`: per beam, the measured range or
    /// `None` (no return within `max_range`).
    pub fn scan(
        &self,
        grid: &OccupancyGrid,
        x: f64,
        y: f64,
        theta: f64,
        rng: &mut StdRng,
    ) -> Vec<Option<f64>> {
        let p = &self.params;
        let (s, c) = theta.sin_cos();
        let lx = x + c * self.offset[0] - s * self.offset[1];
        let ly = y + s * self.offset[0] + c * self.offset[1];
        let reach = p.max_range + 1.0;
        (0..p.n_beams)
            .map(|i| {
                let a = theta + self.bearing(i);
                let r1 = cast_ray(grid, lx, ly, a - 0.5 * p.beam_width, reach).distance;
                let r2 = cast_ray(grid, lx, ly, a + 0.5 * p.beam_width, reach).distance;
                let r = if (r1 - r2).abs() > p.mixed_jump {
                    let u: f64 = rng.random_range(0.0..1.0);
                    r1.min(r2) + u * (r1 - r2).abs()
                } else {
                    0.5 * (r1 + r2)
                };
                let n: f64 = StandardNormal.sample(rng);
                let r = r + p.range_noise * n;
                (r > 0.0 && r < p.max_range).then_some(r)
            })
            .collect()
    }

    /// World points of a scan taken at the (believed) pose `(x, y, θ)`.
    pub fn points(&self, ranges: &[Option<f64>], x: f64, y: f64, theta: f64) -> Vec<(f64, f64)> {
        let (s, c) = theta.sin_cos();
        let lx = x + c * self.offset[0] - s * self.offset[1];
        let ly = y + s * self.offset[0] + c * self.offset[1];
        ranges
            .iter()
            .enumerate()
            .filter_map(|(i, r)| {
                let r = (*r)?;
                let a = theta + self.bearing(i);
                Some((lx + r * a.cos(), ly + r * a.sin()))
            })
            .collect()
    }
}
