//! The sensor policy π_sensor: Algorithm 1 of MS2L, a deterministic rule on the
//! stereo depth image with the side ultrasonic sensors as fall-back.
//!
//! The paper describes it as: split the depth image into left, middle and right
//! parts; count the valid points beyond a distance `D`; compute the confidence
//! ratio `r` of the image; if `r > R` (stereo threshold) decide from the image
//! with occupancy threshold `T`, otherwise fall back to the ultrasonic sensors.
//! Where the text leaves details open, spair does what follows (documented
//! choices, not the paper's words):
//!
//! ```text
//! r   = |valid pixels| / |pixels|                       (valid: depth > 0)
//! if r > R:                                              — stereo branch
//!     f_k = |{valid p in part k : depth(p) > D}| / |part k|,  k ∈ {L, M, R}
//!     if f_M > T:              (v_fwd, 0)                — middle free: forward
//!     elif max(f_L, f_R) > T:  (v_turn, ±ω_turn)         — turn to the freer side
//!     else:                    (0, ±ω_turn)              — all blocked: rotate in place
//!                                                          towards the freer side
//! else:                                                  — ultrasonic branch
//!     if min(u_L, u_R) > U:    (v_fwd, 0)
//!     else:                    (v_turn, ±ω_turn) away from the nearer side
//! ```
//!
//! `+ω` turns left (anticlockwise). Ties turn left. The policy is high-bias on
//! purpose: the ultrasonic branch cannot see what is ahead, so a plain
//! (untextured) wall faced head-on ends in a collision.

use super::{invalid, Command, Ms2lError};
use crate::sim::ms2l::Observation;
use serde::{Deserialize, Serialize};

/// Thresholds and speeds of Algorithm 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorPolicyParams {
    /// Distance `D` beyond which a valid point is free space, m.
    pub d: f64,
    /// Stereo threshold `R` on the confidence ratio.
    pub r: f64,
    /// Occupancy threshold `T` on a part's fraction of far points.
    pub t: f64,
    /// Side clearance `U` of the ultrasonic branch, m.
    pub u: f64,
    /// Forward speed, m/s.
    pub v_fwd: f64,
    /// Speed while turning, m/s.
    pub v_turn: f64,
    /// Turning rate, rad/s.
    pub w_turn: f64,
}

impl Default for SensorPolicyParams {
    fn default() -> Self {
        Self {
            d: 1.2,
            r: 0.5,
            t: 0.5,
            u: 0.35,
            v_fwd: 0.5,
            v_turn: 0.15,
            w_turn: 1.5,
        }
    }
}

impl SensorPolicyParams {
    /// Check the values.
    pub fn check(&self) -> Result<(), Ms2lError> {
        if !(self.d > 0.0 && self.d.is_finite()) {
            return Err(invalid("sensor.d", self.d, "a positive distance"));
        }
        for (n, v) in [("sensor.r", self.r), ("sensor.t", self.t)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(invalid(n, v, "a fraction in [0, 1]"));
            }
        }
        if !(self.u > 0.0 && self.u.is_finite()) {
            return Err(invalid("sensor.u", self.u, "a positive distance"));
        }
        for (n, v) in [
            ("sensor.v_fwd", self.v_fwd),
            ("sensor.v_turn", self.v_turn),
            ("sensor.w_turn", self.w_turn),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(invalid(n, v, "a non-negative speed"));
            }
        }
        Ok(())
    }
}

/// Which branch of Algorithm 1 produced a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Branch {
    /// Stereo: middle part free.
    StereoForward,
    /// Stereo: turn towards the freer side part.
    StereoTurn,
    /// Stereo: every part blocked, rotate in place.
    StereoRotate,
    /// Ultrasonic: both sides clear.
    SonarForward,
    /// Ultrasonic: turn away from the nearer side.
    SonarTurn,
}

/// The quantities Algorithm 1 computes, for inspection and tests.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    /// The command.
    pub command: Command,
    /// The branch taken.
    pub branch: Branch,
    /// Confidence ratio `r`.
    pub ratio: f64,
    /// Far fractions `[f_L, f_M, f_R]`.
    pub far: [f64; 3],
}

/// Algorithm 1 (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorPolicy {
    /// Its parameters.
    pub params: SensorPolicyParams,
}

impl SensorPolicy {
    /// A policy with checked parameters.
    pub fn new(params: SensorPolicyParams) -> Result<Self, Ms2lError> {
        params.check()?;
        Ok(Self { params })
    }

    /// The command for one observation.
    pub fn act(&self, obs: &Observation) -> Command {
        self.decide(obs).command
    }

    /// The command and the intermediate quantities.
    pub fn decide(&self, obs: &Observation) -> Decision {
        let p = &self.params;
        let img = &obs.image;
        let (w, h) = (img.width, img.height);
        let n = (w * h).max(1);
        let valid = img.depth.iter().filter(|&&d| d > 0.0).count();
        let ratio = valid as f64 / n as f64;
        // Parts: columns [0, w/3), [w/3, 2w/3), [2w/3, w).
        let bounds = [0, w / 3, (2 * w) / 3, w];
        let mut far = [0.0; 3];
        for k in 0..3 {
            let (c0, c1) = (bounds[k], bounds[k + 1]);
            let size = ((c1 - c0) * h).max(1);
            let mut count = 0usize;
            for r in 0..h {
                for c in c0..c1 {
                    let d = img.at(r, c) as f64;
                    if d > 0.0 && d > p.d {
                        count += 1;
                    }
                }
            }
            far[k] = count as f64 / size as f64;
        }
        let left_freer = far[0] >= far[2];
        let turn = |v: f64, left: bool| Command::new(v, if left { p.w_turn } else { -p.w_turn });
        let (command, branch) = if ratio > p.r {
            if far[1] > p.t {
                (Command::new(p.v_fwd, 0.0), Branch::StereoForward)
            } else if far[0].max(far[2]) > p.t {
                (turn(p.v_turn, left_freer), Branch::StereoTurn)
            } else {
                (turn(0.0, left_freer), Branch::StereoRotate)
            }
        } else {
            let [ul, ur] = obs.sonar;
            if ul.min(ur) > p.u {
                (Command::new(p.v_fwd, 0.0), Branch::SonarForward)
            } else {
                // Away from the nearer side: turn left when the right is nearer.
                (turn(p.v_turn, ul >= ur), Branch::SonarTurn)
            }
        };
        Decision {
            command,
            branch,
            ratio,
            far,
        }
    }
}
