//! Typed JSON reports of a robot model and of inverse-kinematics solves, as
//! `spair robot info --json`, `fk`, `ik` and `ik-eval` print them.
//!
//! Fields are declared in alphabetical order, so the JSON keys come out sorted
//! (the order `serde_json` maps use); nested parameter structs are written
//! through [`sorted_keys`] for the same reason.

use super::ik::{IkParams, IkSolution};
use super::model::{JointKind, Mimic, RobotModel};
use super::{pose_to_xyz_xyzw, Chain};
use nalgebra::Isometry3;
use serde::{Serialize, Serializer};
use std::collections::BTreeMap;

/// The crate version written into reports.
pub const SPAIR_VERSION: &str = env!("CARGO_PKG_VERSION");

/// A pose as position (m) and unit quaternion `[x, y, z, w]` with `w ≥ 0`
/// (see [`pose_to_xyz_xyzw`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoseReport {
    /// Quaternion `[x, y, z, w]`.
    pub orientation_xyzw: [f64; 4],
    /// Position, m.
    pub position: [f64; 3],
}

impl PoseReport {
    /// The report of `pose`.
    pub fn new(pose: &Isometry3<f64>) -> Self {
        let (position, orientation_xyzw) = pose_to_xyz_xyzw(pose);
        Self {
            orientation_xyzw,
            position,
        }
    }
}

/// One link of a [`ModelReport`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinkReport {
    /// Mass, kg.
    pub mass: f64,
    /// Link name.
    pub name: String,
    /// Name of the joint whose child the link is (`None` for the root).
    pub parent_joint: Option<String>,
}

/// One joint of a [`ModelReport`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointReport {
    /// Unit axis in the joint frame.
    pub axis: [f64; 3],
    /// Child link name.
    pub child: String,
    /// Effort limit.
    pub effort: f64,
    /// Lower position limit (`None` when unbounded).
    pub lower: Option<f64>,
    /// Mimic relation, if any.
    pub mimic: Option<Mimic>,
    /// Joint name.
    pub name: String,
    /// Parent link name.
    pub parent: String,
    /// Joint type.
    #[serde(rename = "type")]
    pub kind: JointKind,
    /// Upper position limit (`None` when unbounded).
    pub upper: Option<f64>,
    /// Velocity limit.
    pub velocity: f64,
}

/// The chain from the root to one leaf link.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainReport {
    /// The root link.
    pub from: String,
    /// Names of the moving joints on the chain, root first.
    pub moving_joints: Vec<String>,
    /// The leaf link.
    pub to: String,
}

/// Links, joints, limits and root-to-leaf chains of a model (`spair robot info`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelReport {
    /// One chain per leaf link, in file order.
    pub chains: Vec<ChainReport>,
    /// All joints, in file order.
    pub joints: Vec<JointReport>,
    /// All links, in file order.
    pub links: Vec<LinkReport>,
    /// Robot name.
    pub name: String,
    /// Root link name.
    pub root: String,
}

impl ModelReport {
    /// The report of `model`.
    pub fn new(model: &RobotModel) -> Self {
        let links = model
            .links()
            .iter()
            .map(|l| LinkReport {
                mass: l.mass,
                name: l.name.clone(),
                parent_joint: l.parent_joint.map(|j| model.joints()[j].name.clone()),
            })
            .collect();
        Self {
            chains: leaf_chains(model),
            joints: model
                .joints()
                .iter()
                .map(|j| joint_report(model, j))
                .collect(),
            links,
            name: model.name().to_string(),
            root: model.root().name.clone(),
        }
    }
}

/// The report of joint `j` of `model`.
fn joint_report(model: &RobotModel, j: &super::JointInfo) -> JointReport {
    let bounded = |v: f64| v.is_finite().then_some(v);
    JointReport {
        axis: [j.axis.x, j.axis.y, j.axis.z],
        child: model.links()[j.child].name.clone(),
        effort: j.limits.effort,
        lower: bounded(j.limits.lower),
        mimic: j.mimic.clone(),
        name: j.name.clone(),
        parent: model.links()[j.parent].name.clone(),
        kind: j.kind,
        upper: bounded(j.limits.upper),
        velocity: j.limits.velocity,
    }
}

/// The chain from the root to each leaf link of `model`, with its moving joints.
pub fn leaf_chains(model: &RobotModel) -> Vec<ChainReport> {
    let root = &model.root().name;
    model
        .leaf_links()
        .map(|l| {
            let idx = model.link_index(&l.name).unwrap_or(0);
            let moving_joints = model
                .joints_to_root(idx)
                .into_iter()
                .map(|j| &model.joints()[j])
                .filter(|j| j.kind.is_moving())
                .map(|j| j.name.clone())
                .collect();
            ChainReport {
                from: root.clone(),
                moving_joints,
                to: l.name.clone(),
            }
        })
        .collect()
}

/// One IK solve (`spair robot ik`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IkReport {
    /// Attempts made.
    pub attempts: usize,
    /// True when the tolerances were met.
    pub converged: bool,
    /// Base link.
    pub from: String,
    /// Iterations over all attempts.
    pub iterations: usize,
    /// The chain's joint names, base first.
    pub joint_order: Vec<String>,
    /// The solution, by joint name.
    pub joints: BTreeMap<String, f64>,
    /// Orientation error, rad (`None` for a position target).
    pub orientation_error: Option<f64>,
    /// The solver parameters.
    #[serde(serialize_with = "sorted_keys")]
    pub params: IkParams,
    /// Pose of the tip at the solution.
    pub pose: PoseReport,
    /// Position error, m.
    pub position_error: f64,
    /// [`SPAIR_VERSION`].
    pub spair_version: &'static str,
    /// Tip link.
    pub to: String,
}

impl IkReport {
    /// The report of `sol`, solved on `chain` with `params`.
    pub fn new(
        chain: &Chain,
        params: &IkParams,
        sol: &IkSolution,
    ) -> Result<Self, super::RobotError> {
        let names = chain.joint_names();
        Ok(Self {
            attempts: sol.attempts,
            converged: sol.converged,
            from: chain.from_link().to_string(),
            iterations: sol.iterations,
            joint_order: names.iter().map(|n| n.to_string()).collect(),
            joints: names
                .iter()
                .map(|n| n.to_string())
                .zip(sol.joints.iter().copied())
                .collect(),
            orientation_error: sol.orientation_error,
            params: params.clone(),
            pose: PoseReport::new(&chain.pose(&sol.joints)?),
            position_error: sol.position_error,
            spair_version: SPAIR_VERSION,
            to: chain.to_link().to_string(),
        })
    }
}

/// IK success rate and timing on random reachable targets (`spair robot ik-eval`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IkEvalReport {
    /// Time budget per solve, ms.
    pub budget_ms: f64,
    /// Degrees of freedom of the chain.
    pub dof: usize,
    /// Base link.
    pub from: String,
    /// Longest solve, ms.
    pub max_ms: f64,
    /// Mean attempts per solve.
    pub mean_attempts: f64,
    /// Mean solve time, ms.
    pub mean_ms: f64,
    /// Median solve time, ms.
    pub median_ms: f64,
    /// 99th-percentile solve time, ms.
    pub p99_ms: f64,
    /// The solver parameters.
    #[serde(serialize_with = "sorted_keys")]
    pub params: IkParams,
    /// Number of targets.
    pub poses: usize,
    /// Seed of targets, start configurations and restarts.
    pub seed: u64,
    /// True when every converged solution is within the joint limits.
    pub solutions_within_limits: bool,
    /// `solved / poses`.
    pub solve_rate: f64,
    /// Targets solved within the tolerances.
    pub solved: usize,
    /// [`SPAIR_VERSION`].
    pub spair_version: &'static str,
    /// `"pose"` or `"position"`.
    pub target: &'static str,
    /// Tip link.
    pub to: String,
    /// Position (m) and orientation (rad) tolerance.
    pub tolerance: f64,
    /// The URDF file.
    pub urdf: String,
}

/// Serialise `value` with its keys in sorted order (through a `serde_json` map).
pub fn sorted_keys<T: Serialize, S: Serializer>(value: &T, s: S) -> Result<S::Ok, S::Error> {
    serde_json::to_value(value)
        .map_err(serde::ser::Error::custom)?
        .serialize(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{IkParams, IkTarget};

    const URDF: &str = r#"<robot name="r">
        <link name="a"/><link name="b"/><link name="c"/>
        <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
          <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="2" velocity="3"/></joint>
        <joint name="j2" type="continuous"><parent link="b"/><child link="c"/>
          <origin xyz="0.5 0 0"/><mimic joint="j1" multiplier="2"/></joint>
        </robot>"#;

    /// The JSON of `v` equals that of its `serde_json::Value` (whose maps sort keys).
    fn keys_sorted<T: Serialize>(v: &T) {
        let direct = serde_json::to_string(v).unwrap();
        let via_map = serde_json::to_string(&serde_json::to_value(v).unwrap()).unwrap();
        assert_eq!(direct, via_map);
    }

    #[test]
    fn reports_have_sorted_keys() {
        let model = RobotModel::from_urdf_str(URDF, "test").unwrap();
        let report = ModelReport::new(&model);
        keys_sorted(&report);
        assert_eq!(report.chains[0].moving_joints, ["j1", "j2"]);
        assert_eq!(report.joints[1].lower, None);
        let chain = model.chain("a", "c").unwrap();
        let params = IkParams::default();
        // Reachable: j1 = 0.5 rad puts c at 0.5 m from the axis.
        let target = IkTarget::Position(nalgebra::Vector3::new(
            0.5 * 0.5f64.cos(),
            0.5 * 0.5f64.sin(),
            0.0,
        ));
        let sol = chain.solve_ik(&target, None, &params).unwrap();
        let ik = IkReport::new(&chain, &params, &sol).unwrap();
        keys_sorted(&ik);
        assert!(ik.converged);
        let json = serde_json::to_string(&ik.params).unwrap();
        assert!(json.starts_with("{\"position_tolerance\""), "{json}");
    }
}
