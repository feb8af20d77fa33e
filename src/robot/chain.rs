//! Kinematic chains between any two links of a [`RobotModel`].
//!
//! The path from `from` to `to` goes up from `from` to the deepest common ancestor
//! and then down to `to`. Going down through joint `j` multiplies by
//! `T_origin(j) · M_j(q)`; going up multiplies by its inverse,
//! `M_j(−q) · T_origin(j)⁻¹`. Consecutive constant factors (fixed joints, origins)
//! are multiplied once when the chain is built, leaving
//! `T(q) = P · Π_i M_i(s_i q_i) · A_i` over the moving joints only.

use super::model::{JointKind, JointLimits, RobotModel};
use super::RobotError;
use nalgebra::{Isometry3, Unit, Vector3};
use rand::{Rng, RngExt};

/// How a chain joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MotionKind {
    /// Rotation about the axis (revolute or continuous).
    Rotation,
    /// Translation along the axis (prismatic).
    Translation,
}

/// A moving joint of a [`Chain`] with the constant transform that follows it.
#[derive(Debug, Clone)]
pub struct ChainJoint {
    /// Joint name in the model.
    pub name: String,
    /// Joint type in the model.
    pub kind: JointKind,
    /// Rotation or translation.
    pub motion: MotionKind,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// `+1` when the chain goes down through the joint (parent to child), `−1` when
    /// it goes up.
    pub sign: f64,
    /// Constant transform after the joint motion, up to the next moving joint (or
    /// the `to` link).
    pub after: Isometry3<f64>,
    /// Limits of the joint.
    pub limits: JointLimits,
}

/// The kinematic chain from link `from` to link `to`; joint vectors given to its
/// methods hold one value per moving joint, in [`Chain::joints`] order.
#[derive(Debug, Clone)]
pub struct Chain {
    pub(crate) from: String,
    pub(crate) to: String,
    pub(crate) prefix: Isometry3<f64>,
    pub(crate) joints: Vec<ChainJoint>,
}

impl RobotModel {
    /// The chain from link `from` to link `to` (either may be above the other or
    /// on another branch). Fails on unknown links and on floating, planar or
    /// spherical joints on the path.
    pub fn chain(&self, from: &str, to: &str) -> Result<Chain, RobotError> {
        let a = self.link_index(from)?;
        let b = self.link_index(to)?;
        let up_a = self.joints_to_root(a);
        let down_b = self.joints_to_root(b);
        let common = up_a
            .iter()
            .zip(down_b.iter())
            .take_while(|(x, y)| x == y)
            .count();
        let mut prefix = Isometry3::identity();
        let mut joints: Vec<ChainJoint> = Vec::new();
        let mut push_fixed =
            |joints: &mut Vec<ChainJoint>, t: Isometry3<f64>| match joints.last_mut() {
                Some(last) => last.after *= t,
                None => prefix *= t,
            };
        let steps = up_a[common..]
            .iter()
            .rev()
            .map(|&j| (j, -1.0))
            .chain(down_b[common..].iter().map(|&j| (j, 1.0)));
        for (ji, sign) in steps {
            let j = &self.joints()[ji];
            let motion = match j.kind {
                JointKind::Fixed => None,
                JointKind::Revolute | JointKind::Continuous => Some(MotionKind::Rotation),
                JointKind::Prismatic => Some(MotionKind::Translation),
                JointKind::Floating | JointKind::Planar | JointKind::Spherical => {
                    return Err(RobotError::UnsupportedJoint {
                        path: self.source().to_path_buf(),
                        joint: j.name.clone(),
                        kind: j.kind.as_str().into(),
                    })
                }
            };
            if sign < 0.0 {
                // Up through the joint: M(−q) · origin⁻¹.
                if let Some(motion) = motion {
                    joints.push(ChainJoint {
                        name: j.name.clone(),
                        kind: j.kind,
                        motion,
                        axis: j.axis,
                        sign,
                        after: Isometry3::identity(),
                        limits: j.limits,
                    });
                }
                push_fixed(&mut joints, j.origin.inverse());
            } else {
                // Down through the joint: origin · M(q).
                push_fixed(&mut joints, j.origin);
                if let Some(motion) = motion {
                    joints.push(ChainJoint {
                        name: j.name.clone(),
                        kind: j.kind,
                        motion,
                        axis: j.axis,
                        sign,
                        after: Isometry3::identity(),
                        limits: j.limits,
                    });
                }
            }
        }
        Ok(Chain {
            from: from.to_string(),
            to: to.to_string(),
            prefix,
            joints,
        })
    }
}

impl Chain {
    /// Number of moving joints (the length of a joint vector).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The moving joints, in joint-vector order.
    pub fn joints(&self) -> &[ChainJoint] {
        &self.joints
    }

    /// Names of the moving joints, in joint-vector order.
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints.iter().map(|j| j.name.as_str()).collect()
    }

    /// The base link (poses are expressed in its frame).
    pub fn from_link(&self) -> &str {
        &self.from
    }

    /// The tip link.
    pub fn to_link(&self) -> &str {
        &self.to
    }

    /// `"from → to"`, for messages.
    pub fn describe(&self) -> String {
        format!("{} → {}", self.from, self.to)
    }

    /// Check a joint vector's length and finiteness.
    pub fn check_joints(&self, q: &[f64]) -> Result<(), RobotError> {
        if q.len() != self.dof() {
            return Err(RobotError::JointCount {
                chain: self.describe(),
                expected: self.dof(),
                found: q.len(),
            });
        }
        if let Some(i) = q.iter().position(|v| !v.is_finite()) {
            return Err(RobotError::BadParameter {
                name: "joint value",
                problem: format!("`{}` = {} is not finite", self.joints[i].name, q[i]),
            });
        }
        Ok(())
    }

    /// A joint vector from `name=value` pairs; joints not named are 0. A name that
    /// is not a moving joint of this chain is an error.
    pub fn joints_from_named(&self, named: &[(String, f64)]) -> Result<Vec<f64>, RobotError> {
        let mut q = vec![0.0; self.dof()];
        for (name, v) in named {
            let i = self
                .joints
                .iter()
                .position(|j| &j.name == name)
                .ok_or_else(|| RobotError::UnknownJoint {
                    context: format!("chain {}", self.describe()),
                    joint: name.clone(),
                })?;
            q[i] = *v;
        }
        self.check_joints(&q)?;
        Ok(q)
    }

    /// Sampling range of each joint: its limits, `[−π, π]` for continuous joints.
    pub fn sampling_bounds(&self) -> Vec<(f64, f64)> {
        self.joints
            .iter()
            .map(|j| {
                if j.limits.lower.is_finite() && j.limits.upper.is_finite() {
                    (j.limits.lower, j.limits.upper)
                } else {
                    (-std::f64::consts::PI, std::f64::consts::PI)
                }
            })
            .collect()
    }

    /// A configuration drawn uniformly within the limits (see [`Chain::sampling_bounds`]).
    pub fn random_joints<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec<f64> {
        let mut q = vec![0.0; self.dof()];
        self.random_joints_into(rng, &mut q);
        q
    }

    /// [`Chain::random_joints`] into `q` (length [`Chain::dof`]).
    pub fn random_joints_into<R: Rng + ?Sized>(&self, rng: &mut R, q: &mut [f64]) {
        for (qi, j) in q.iter_mut().zip(self.joints.iter()) {
            let (lo, hi) = if j.limits.lower.is_finite() && j.limits.upper.is_finite() {
                (j.limits.lower, j.limits.upper)
            } else {
                (-std::f64::consts::PI, std::f64::consts::PI)
            };
            *qi = if hi > lo {
                rng.random_range(lo..=hi)
            } else {
                lo
            };
        }
    }

    /// Clamp `q` into the joint limits (continuous joints are left as they are).
    pub fn clamp_to_limits(&self, q: &mut [f64]) {
        for (qi, j) in q.iter_mut().zip(self.joints.iter()) {
            *qi = qi.clamp(j.limits.lower, j.limits.upper);
        }
    }

    /// True when every value is within its joint's limits (with slack `eps`).
    pub fn within_limits(&self, q: &[f64], eps: f64) -> bool {
        q.iter()
            .zip(self.joints.iter())
            .all(|(v, j)| *v >= j.limits.lower - eps && *v <= j.limits.upper + eps)
    }
}
