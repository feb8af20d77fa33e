//! Forward kinematics of a [`Chain`]: the pose of the `to` link in the `from`
//! frame, `T(q) = P · Π_i M_i(s_i q_i) · A_i` (see [`super::chain`]). The hot path
//! ([`Chain::pose_unchecked`]) does not allocate.

use super::chain::{Chain, ChainJoint, MotionKind};
use super::RobotError;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};

/// The motion `M(s·q)` of one joint: a rotation about, or translation along, its axis.
#[inline]
pub(crate) fn joint_motion(j: &ChainJoint, q: f64) -> Isometry3<f64> {
    let v = j.sign * q;
    match j.motion {
        MotionKind::Rotation => Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&j.axis, v),
        ),
        MotionKind::Translation => Isometry3::from_parts(
            Translation3::from(j.axis.into_inner() * v),
            UnitQuaternion::identity(),
        ),
    }
}

impl Chain {
    /// Pose of the `to` link in the `from` frame at joint values `q` (one per
    /// moving joint, in [`Chain::joints`] order). Fails on a wrong length or a
    /// non-finite value.
    pub fn pose(&self, q: &[f64]) -> Result<Isometry3<f64>, RobotError> {
        self.check_joints(q)?;
        Ok(self.pose_unchecked(q))
    }

    /// [`Chain::pose`] without the checks: `q` must have [`Chain::dof`] values
    /// (extra values are ignored, missing ones count as 0). Allocation-free.
    #[inline]
    pub fn pose_unchecked(&self, q: &[f64]) -> Isometry3<f64> {
        let mut t = self.prefix;
        for (i, j) in self.joints.iter().enumerate() {
            let qi = q.get(i).copied().unwrap_or(0.0);
            t = t * joint_motion(j, qi) * j.after;
        }
        t
    }

    /// Poses of every moving joint's frame (before its motion) and of the tip, in
    /// the `from` frame: `dof + 1` poses. Used by the Jacobian and for drawing.
    pub fn joint_frames(&self, q: &[f64]) -> Result<Vec<Isometry3<f64>>, RobotError> {
        self.check_joints(q)?;
        let mut out = Vec::with_capacity(self.dof() + 1);
        let mut t = self.prefix;
        for (j, &qi) in self.joints.iter().zip(q) {
            out.push(t);
            t = t * joint_motion(j, qi) * j.after;
        }
        out.push(t);
        Ok(out)
    }
}
