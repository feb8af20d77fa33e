//! The Baxter arm's kinematics as the branch learner needs it (Eq. 6.5): the
//! tool frame of the URDF chain, goals reached with the tool pointing down (the
//! kitting task's top grasp).

use crate::recovery::{BranchError, ToolKinematics};
use crate::robot::Chain;
use crate::sim::baxter::task::{down_pose, ik};
use nalgebra::Isometry3;

/// The right arm (base → right_gripper), tool down.
#[derive(Debug, Clone)]
pub struct BaxterArm {
    /// The kinematic chain.
    pub chain: Chain,
}

impl ToolKinematics for BaxterArm {
    fn tool_pose(&self, q: &[f64]) -> Isometry3<f64> {
        self.chain.pose_unchecked(q)
    }

    /// IK of the pose's position with the tool pointing down.
    fn reach(&self, pose: &Isometry3<f64>, seed: &[f64]) -> Result<Vec<f64>, BranchError> {
        let p = pose.translation.vector;
        ik(&self.chain, "branch goal", down_pose(p.x, p.y, p.z), seed)
            .map_err(|e| BranchError::Unreachable(e.to_string()))
    }
}
