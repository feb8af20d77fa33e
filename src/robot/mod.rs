//! Robot models and kinematics: URDF loading with validation, kinematic chains
//! between any two links, forward kinematics, the geometric Jacobian and inverse
//! kinematics that respects joint limits.
//!
//! # Pieces
//! - [`RobotModel`] ([`model`]): a URDF read through `urdf-rs` and checked as a
//!   tree (one root, no cycles, every joint's parent and child link present, finite
//!   numbers, known joint types). Every error names the file and the element.
//! - [`Chain`] ([`chain`]): the path between two links through their common
//!   ancestor. Going *up* the tree (child to parent) uses the inverse joint
//!   transform, so `from` need not be an ancestor of `to`. Fixed joints are folded
//!   into constant transforms when the chain is built, so the hot path only visits
//!   moving joints (revolute, continuous, prismatic).
//! - Forward kinematics ([`fk`]): `T_from_to(q) = P · Π_i M_i(s_i q_i) · A_i`, with
//!   `P` the constant prefix, `M_i` a rotation about (or translation along) the
//!   joint axis, `s_i = ±1` the direction of travel and `A_i` the constant transform
//!   after joint `i` (URDF joint spec: `T_parent_child = T_origin · M(q)`). It does
//!   not allocate.
//! - The geometric Jacobian ([`jacobian`]): 6×n, linear rows then angular rows, in
//!   the `from` frame; column `i` is `[z_i × (p_e − p_i); z_i]` for a revolute joint
//!   and `[z_i; 0]` for a prismatic one (Siciliano et al., *Robotics: Modelling,
//!   Planning and Control*, 2009, eq. 3.30).
//! - Inverse kinematics ([`ik`]): damped least squares with Levenberg–Marquardt
//!   damping control (Wampler 1986; Nakamura & Hanafusa 1986; Sugihara 2011),
//!   projection onto the joint limits after every step, and seeded random restarts
//!   within the limits (as TRAC-IK restarts KDL, Beeson & Ames 2015). Full 6-D pose
//!   targets and position-only targets.
//!
//! # Conventions
//! SI units (m, rad); quaternions are `[x, y, z, w]` as in ROS; poses are
//! `nalgebra::Isometry3<f64>` of the `to` link in the `from` frame.
//!
//! # Why not the `k` crate
//! OpenRR's `k` is the obvious Rust kinematics crate and reads URDF through the same
//! `urdf-rs` 0.9, but every `k` release depends on nalgebra 0.30 while spair (and
//! statrs, rapier3d) are on 0.35: its `Isometry3` and matrices would be a second,
//! incompatible nalgebra whose values must be copied element by element at every
//! boundary, and a second nalgebra build. Its IK is a single-start Jacobian
//! pseudo-inverse (clamped to the limits) without restarts, and its serial chains
//! only run from an ancestor down to a descendant, not up the tree from one hand to
//! the other. The kinematics here are small (a few hundred lines) and are tested
//! against finite differences and against the manufacturer's Baxter URDF. `k` is a
//! dev-dependency only, used in `benches/kinematics.rs` as the timing reference. On
//! the Baxter right arm (7 joints, release build, shared 2-core machine) that bench
//! measured FK 0.39 µs here vs 1.2 µs in `k`, the Jacobian 0.52 µs vs 4.1 µs, and
//! IK 0.077 ms vs 1.1 ms; on 1000 random reachable poses at a 1e-5 tolerance spair
//! solved all and `k`'s solver 40 % (`spair robot ik-eval`: 99.8 % of 10,000 poses
//! within a 5 ms budget, 0.077 ms mean; TRAC-IK reports 99.4 %, 0.56 ms).

pub mod chain;
pub mod fk;
pub mod ik;
pub mod jacobian;
pub mod model;
pub mod report;
mod scan;

pub use chain::{Chain, ChainJoint, MotionKind};
pub use ik::{IkParams, IkSolution, IkTarget};
pub use model::{JointInfo, JointKind, JointLimits, LinkInfo, Mimic, RobotModel};
pub use report::{IkEvalReport, IkReport, ModelReport, PoseReport};

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use std::path::PathBuf;

/// Errors from loading a robot model, building a chain or solving kinematics.
/// Model errors name the file and the URDF element (joint or link) concerned.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// The URDF file could not be read.
    #[error("{path}: {error}")]
    Io {
        /// File concerned.
        path: PathBuf,
        /// Underlying error (shown in the message, so not a `source()`).
        error: std::io::Error,
    },
    /// `urdf-rs` could not parse the file (malformed XML, missing attribute, ...).
    #[error("{path}: not a valid URDF: {error}")]
    Urdf {
        /// File concerned.
        path: PathBuf,
        /// What urdf-rs said (shown in the message, so not a `source()`).
        error: urdf_rs::UrdfError,
    },
    /// A numeric attribute does not parse, has the wrong number of values, or is
    /// NaN / infinite.
    #[error("{path}: {element}: {problem}")]
    BadNumber {
        /// File concerned.
        path: PathBuf,
        /// The element, e.g. ``joint `right_s0` <origin xyz> (line 12)``.
        element: String,
        /// What is wrong with the value.
        problem: String,
    },
    /// A joint's `type` is not a URDF joint type.
    #[error("{path}: joint `{joint}`: unknown joint type `{kind}` (URDF types: revolute, continuous, prismatic, fixed, floating, planar)")]
    UnknownJointType {
        /// File concerned.
        path: PathBuf,
        /// Joint name.
        joint: String,
        /// The type found.
        kind: String,
    },
    /// A joint type spair cannot put into a chain (floating, planar, spherical).
    #[error("{path}: joint `{joint}`: joint type `{kind}` is not supported in kinematic chains (supported: revolute, continuous, prismatic, fixed)")]
    UnsupportedJoint {
        /// File concerned.
        path: PathBuf,
        /// Joint name.
        joint: String,
        /// The joint type.
        kind: String,
    },
    /// A joint names a parent or child link that the file does not define.
    #[error("{path}: joint `{joint}`: {role} link `{link}` is not defined in the file")]
    MissingLink {
        /// File concerned.
        path: PathBuf,
        /// Joint name.
        joint: String,
        /// `"parent"` or `"child"`.
        role: &'static str,
        /// The missing link's name.
        link: String,
    },
    /// The joints form a cycle (a URDF must be a tree).
    #[error("{path}: the joints {joints} form a cycle (a URDF must be a tree)")]
    Cycle {
        /// File concerned.
        path: PathBuf,
        /// The joints of the cycle, in order, comma separated and quoted.
        joints: String,
    },
    /// More than one link has no parent joint.
    #[error(
        "{path}: several root links {roots} (a URDF has exactly one link without a parent joint)"
    )]
    MultipleRoots {
        /// File concerned.
        path: PathBuf,
        /// The root links, comma separated and quoted.
        roots: String,
    },
    /// Any other structural problem (duplicate names, a link with two parents,
    /// missing `<limit>`, inverted limits, zero axis, no links at all, ...).
    #[error("{path}: {element}: {problem}")]
    Invalid {
        /// File concerned.
        path: PathBuf,
        /// The element, e.g. ``joint `right_s0` ``.
        element: String,
        /// What is wrong.
        problem: String,
    },
    /// A link name asked for is not in the model.
    #[error("robot `{robot}` has no link `{link}`")]
    UnknownLink {
        /// Robot name.
        robot: String,
        /// The name asked for.
        link: String,
    },
    /// A joint name given is not a moving joint of the model or chain.
    #[error("{context} has no moving joint `{joint}`")]
    UnknownJoint {
        /// What was searched (robot or chain).
        context: String,
        /// The name given.
        joint: String,
    },
    /// A joint vector of the wrong length.
    #[error("chain {chain} has {expected} moving joints, got {found} values")]
    JointCount {
        /// Chain description (`from → to`).
        chain: String,
        /// Number of moving joints.
        expected: usize,
        /// Number of values given.
        found: usize,
    },
    /// A parameter or input value out of its domain.
    #[error("bad value for {name}: {problem}")]
    BadParameter {
        /// Parameter name.
        name: &'static str,
        /// Why it is rejected.
        problem: String,
    },
}

/// A pose as ROS writes it: position `[x, y, z]` in metres and orientation as a
/// unit quaternion `[x, y, z, w]` (sign chosen so that `w ≥ 0`).
pub fn pose_to_xyz_xyzw(pose: &Isometry3<f64>) -> ([f64; 3], [f64; 4]) {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion();
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    ([t.x, t.y, t.z], [s * q.i, s * q.j, s * q.k, s * q.w])
}

/// Build a pose from a position `[x, y, z]` and a quaternion `[x, y, z, w]`; the
/// quaternion is normalised and must not be zero; every value must be finite.
pub fn pose_from_xyz_xyzw(p: [f64; 3], q: [f64; 4]) -> Result<Isometry3<f64>, RobotError> {
    if p.iter().chain(q.iter()).any(|v| !v.is_finite()) {
        return Err(RobotError::BadParameter {
            name: "pose",
            problem: "position and quaternion must be finite".into(),
        });
    }
    let quat = Quaternion::new(q[3], q[0], q[1], q[2]);
    let norm = quat.norm();
    if norm < 1e-9 {
        return Err(RobotError::BadParameter {
            name: "pose",
            problem: "quaternion [x, y, z, w] is zero".into(),
        });
    }
    Ok(Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_quaternion(quat),
    ))
}

/// Angle in radians of the rotation taking `a` to `b` (the geodesic distance on
/// SO(3)), in `[0, π]`.
pub fn rotation_distance(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    a.angle_to(b)
}
