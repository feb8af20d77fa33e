//! Loading and validating a URDF as a kinematic tree.
//!
//! The file is read by `urdf-rs` 0.9 (the version `k` and `rapier3d-urdf` accept)
//! after a pre-scan that names the element of an unknown joint type or a bad
//! number, then checked: unique link and joint names, every joint's parent and child
//! link defined, each link with at most one parent joint, exactly one root, no
//! cycle, finite numbers, a non-zero axis and `lower ≤ upper` for moving joints
//! (URDF XML specification, <http://wiki.ros.org/urdf/XML/joint>).

use super::scan::{scan, ScanProblem};
use super::RobotError;
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::Serialize;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// URDF joint types.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Rotation about the axis within `[lower, upper]`.
    Revolute,
    /// Unbounded rotation about the axis.
    Continuous,
    /// Translation along the axis within `[lower, upper]`.
    Prismatic,
    /// No motion.
    Fixed,
    /// Six degrees of freedom (not supported in chains).
    Floating,
    /// Motion in the plane normal to the axis (not supported in chains).
    Planar,
    /// Ball joint, a `urdf-rs` extension (not supported in chains).
    Spherical,
}

impl JointKind {
    /// The URDF spelling of the type.
    pub fn as_str(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
            JointKind::Fixed => "fixed",
            JointKind::Floating => "floating",
            JointKind::Planar => "planar",
            JointKind::Spherical => "spherical",
        }
    }

    /// True for the one-degree-of-freedom joints a chain can move.
    pub fn is_moving(self) -> bool {
        matches!(
            self,
            JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic
        )
    }

    /// The kind of a `urdf-rs` joint type.
    fn from_urdf(t: &urdf_rs::JointType) -> Self {
        match t {
            urdf_rs::JointType::Revolute => JointKind::Revolute,
            urdf_rs::JointType::Continuous => JointKind::Continuous,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            urdf_rs::JointType::Fixed => JointKind::Fixed,
            urdf_rs::JointType::Floating => JointKind::Floating,
            urdf_rs::JointType::Planar => JointKind::Planar,
            urdf_rs::JointType::Spherical => JointKind::Spherical,
        }
    }
}

/// Joint limits in SI units (rad or m; rad/s or m/s; N·m or N). A continuous joint
/// has `lower = -∞`, `upper = +∞`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JointLimits {
    /// Lower position limit.
    pub lower: f64,
    /// Upper position limit.
    pub upper: f64,
    /// Maximum speed (`velocity` attribute).
    pub velocity: f64,
    /// Maximum effort.
    pub effort: f64,
}

/// `<mimic>`: this joint follows `joint` as `q = multiplier · q_joint + offset`.
/// Chains treat mimic joints as independent joints; the relation is kept for
/// callers (e.g. to drive both fingers of a gripper).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mimic {
    /// The joint followed.
    pub joint: String,
    /// Gain (default 1).
    pub multiplier: f64,
    /// Offset (default 0).
    pub offset: f64,
}

/// One joint of the tree.
#[derive(Debug, Clone)]
pub struct JointInfo {
    /// Joint name.
    pub name: String,
    /// Joint type.
    pub kind: JointKind,
    /// Index of the parent link in [`RobotModel::links`].
    pub parent: usize,
    /// Index of the child link in [`RobotModel::links`].
    pub child: usize,
    /// `<origin>`: the child joint frame in the parent link frame at `q = 0`.
    pub origin: Isometry3<f64>,
    /// Unit joint axis in the joint frame (x for fixed joints without an axis).
    pub axis: Unit<Vector3<f64>>,
    /// Limits (see [`JointLimits`]).
    pub limits: JointLimits,
    /// Mimic relation, if any.
    pub mimic: Option<Mimic>,
}

/// One link of the tree.
#[derive(Debug, Clone)]
pub struct LinkInfo {
    /// Link name.
    pub name: String,
    /// Index of the joint whose child this link is (`None` for the root).
    pub parent_joint: Option<usize>,
    /// Indices of the joints whose parent this link is.
    pub child_joints: Vec<usize>,
    /// Mass in kg (0 without `<inertial>`).
    pub mass: f64,
}

/// A validated URDF: a tree of links joined by joints.
#[derive(Debug, Clone)]
pub struct RobotModel {
    name: String,
    source: PathBuf,
    links: Vec<LinkInfo>,
    joints: Vec<JointInfo>,
    root: usize,
    link_index: HashMap<String, usize>,
    joint_index: HashMap<String, usize>,
    urdf: urdf_rs::Robot,
}

/// The pose of a URDF `<origin xyz rpy>` (fixed-axis roll, pitch, yaw about x, y, z).
pub fn pose_from_urdf(p: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
        UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]),
    )
}

impl RobotModel {
    /// Read and validate the URDF file at `path`.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, RobotError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|error| RobotError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        Self::from_urdf_str(&text, path)
    }

    /// Parse and validate URDF `text`; `source` is only used in error messages.
    pub fn from_urdf_str(text: &str, source: impl AsRef<Path>) -> Result<Self, RobotError> {
        let path = source.as_ref().to_path_buf();
        if let Some(problem) = scan(text) {
            return Err(match problem {
                ScanProblem::UnknownJointType { joint, kind } => {
                    RobotError::UnknownJointType { path, joint, kind }
                }
                ScanProblem::BadNumber { element, problem } => RobotError::BadNumber {
                    path,
                    element,
                    problem,
                },
                ScanProblem::Invalid { element, problem } => RobotError::Invalid {
                    path,
                    element,
                    problem,
                },
            });
        }
        let urdf = urdf_rs::read_from_string(text).map_err(|error| RobotError::Urdf {
            path: path.clone(),
            error,
        })?;
        Self::from_urdf(urdf, path)
    }

    /// Validate an already parsed `urdf-rs` robot (`source` names it in errors).
    ///
    /// Checks, in this order (the first failure is returned): at least one link;
    /// each link (unique name, finite numbers); each joint (unique name, parent and
    /// child links defined, finite numbers, no link with two parents); every link
    /// reachable from a root (no cycle); a single root; mimicked joints defined.
    pub fn from_urdf(urdf: urdf_rs::Robot, source: PathBuf) -> Result<Self, RobotError> {
        let path = source;
        if urdf.links.is_empty() {
            return Err(invalid(
                &path,
                format!("robot `{}`", urdf.name),
                "no <link> element".into(),
            ));
        }
        let (mut links, link_index) = read_links(&urdf.links, &path)?;
        let (joints, joint_index) = read_joints(&urdf.joints, &mut links, &link_index, &path)?;
        let root = find_root(&links, &joints, &path)?;
        check_mimics(&joints, &joint_index, &path)?;
        Ok(Self {
            name: urdf.name.clone(),
            source: path,
            links,
            joints,
            root,
            link_index,
            joint_index,
            urdf,
        })
    }

    /// The robot's name (`<robot name>`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The file (or label) the model was read from.
    pub fn source(&self) -> &Path {
        &self.source
    }

    /// All links, in file order.
    pub fn links(&self) -> &[LinkInfo] {
        &self.links
    }

    /// All joints, in file order.
    pub fn joints(&self) -> &[JointInfo] {
        &self.joints
    }

    /// The root link (the one without a parent joint).
    pub fn root(&self) -> &LinkInfo {
        &self.links[self.root]
    }

    /// The parsed `urdf-rs` robot (geometry, inertia, materials), e.g. for a simulator.
    pub fn urdf(&self) -> &urdf_rs::Robot {
        &self.urdf
    }

    /// Index of the link called `name`.
    pub fn link_index(&self, name: &str) -> Result<usize, RobotError> {
        self.link_index
            .get(name)
            .copied()
            .ok_or_else(|| RobotError::UnknownLink {
                robot: self.name.clone(),
                link: name.to_string(),
            })
    }

    /// The joint called `name`, if any.
    pub fn joint(&self, name: &str) -> Option<&JointInfo> {
        self.joint_index.get(name).map(|&i| &self.joints[i])
    }

    /// The moving (revolute, continuous, prismatic) joints, in file order.
    pub fn moving_joints(&self) -> impl Iterator<Item = &JointInfo> {
        self.joints.iter().filter(|j| j.kind.is_moving())
    }

    /// Links without child joints (the ends of the tree's chains).
    pub fn leaf_links(&self) -> impl Iterator<Item = &LinkInfo> {
        self.links.iter().filter(|l| l.child_joints.is_empty())
    }

    /// Joint indices from the root down to link `link` (root first).
    pub fn joints_to_root(&self, link: usize) -> Vec<usize> {
        let mut out = Vec::new();
        let mut l = link;
        while let Some(j) = self.links[l].parent_joint {
            out.push(j);
            l = self.joints[j].parent;
        }
        out.reverse();
        out
    }
}

/// [`RobotError::Invalid`] for `element` of the file at `path`.
fn invalid(path: &Path, element: String, problem: String) -> RobotError {
    RobotError::Invalid {
        path: path.to_path_buf(),
        element,
        problem,
    }
}

/// The links of the file, in file order, and their indices by name; rejects a
/// name defined twice and non-finite or negative numbers (see [`check_link`]).
/// Parent and child joints are filled in by [`read_joints`].
fn read_links(
    urdf_links: &[urdf_rs::Link],
    path: &Path,
) -> Result<(Vec<LinkInfo>, HashMap<String, usize>), RobotError> {
    let mut link_index = HashMap::new();
    let mut links = Vec::with_capacity(urdf_links.len());
    for l in urdf_links {
        if link_index.insert(l.name.clone(), links.len()).is_some() {
            return Err(invalid(
                path,
                format!("link `{}`", l.name),
                "defined twice".into(),
            ));
        }
        check_link(l).map_err(|problem| RobotError::BadNumber {
            path: path.to_path_buf(),
            element: format!("link `{}`", l.name),
            problem,
        })?;
        links.push(LinkInfo {
            name: l.name.clone(),
            parent_joint: None,
            child_joints: Vec::new(),
            mass: l.inertial.mass.value,
        });
    }
    Ok((links, link_index))
}

/// The joints of the file, in file order, and their indices by name, each read by
/// [`read_joint`]; links get their parent and child joints.
fn read_joints(
    urdf_joints: &[urdf_rs::Joint],
    links: &mut [LinkInfo],
    link_index: &HashMap<String, usize>,
    path: &Path,
) -> Result<(Vec<JointInfo>, HashMap<String, usize>), RobotError> {
    let mut joint_index = HashMap::new();
    let mut joints = Vec::with_capacity(urdf_joints.len());
    for j in urdf_joints {
        let ji = joints.len();
        if joint_index.insert(j.name.clone(), ji).is_some() {
            return Err(invalid(
                path,
                format!("joint `{}`", j.name),
                "defined twice".into(),
            ));
        }
        let info = read_joint(j, links, &joints, link_index, path)?;
        links[info.child].parent_joint = Some(ji);
        links[info.parent].child_joints.push(ji);
        joints.push(info);
    }
    Ok((joints, joint_index))
}

/// One joint: its parent and child links must be defined (by name in
/// `link_index`) and distinct, its numbers valid (see [`joint_info`]), and its
/// child must not already be the child of one of the `joints` read before it.
fn read_joint(
    j: &urdf_rs::Joint,
    links: &[LinkInfo],
    joints: &[JointInfo],
    link_index: &HashMap<String, usize>,
    path: &Path,
) -> Result<JointInfo, RobotError> {
    let find = |role: &'static str, link: &str| {
        link_index
            .get(link)
            .copied()
            .ok_or_else(|| RobotError::MissingLink {
                path: path.to_path_buf(),
                joint: j.name.clone(),
                role,
                link: link.to_string(),
            })
    };
    let parent = find("parent", &j.parent.link)?;
    let child = find("child", &j.child.link)?;
    let info = joint_info(j, parent, child).map_err(|problem| RobotError::Invalid {
        path: path.to_path_buf(),
        element: format!("joint `{}`", j.name),
        problem,
    })?;
    if parent == child {
        return Err(RobotError::Cycle {
            path: path.to_path_buf(),
            joints: format!("`{}`", j.name),
        });
    }
    if let Some(other) = links[child].parent_joint {
        return Err(invalid(
            path,
            format!("link `{}`", j.child.link),
            format!(
                "child of two joints, `{}` and `{}` (a URDF must be a tree)",
                joints_name(joints, other),
                j.name
            ),
        ));
    }
    Ok(info)
}

/// The index of the single root link (the one without a parent joint), after
/// checking that every link is reachable from a root (else a cycle is named) and
/// that there is only one root.
fn find_root(links: &[LinkInfo], joints: &[JointInfo], path: &Path) -> Result<usize, RobotError> {
    let roots: Vec<usize> = (0..links.len())
        .filter(|&i| links[i].parent_joint.is_none())
        .collect();
    // Every link has at most one parent, so links not reachable from a root lie
    // on, or hang below, a cycle of parent pointers.
    let mut reached = vec![false; links.len()];
    let mut stack = roots.clone();
    while let Some(l) = stack.pop() {
        reached[l] = true;
        stack.extend(links[l].child_joints.iter().map(|&j| joints[j].child));
    }
    if let Some(start) = reached.iter().position(|r| !r) {
        return Err(RobotError::Cycle {
            path: path.to_path_buf(),
            joints: cycle_from(links, joints, start),
        });
    }
    if roots.len() > 1 {
        let names: Vec<String> = roots
            .iter()
            .map(|&r| format!("`{}`", links[r].name))
            .collect();
        return Err(RobotError::MultipleRoots {
            path: path.to_path_buf(),
            roots: names.join(", "),
        });
    }
    // `roots` is non-empty here: links exist and all are reachable from a root.
    Ok(roots.first().copied().unwrap_or(0))
}

/// Reject the first `<mimic>` whose followed joint is not in `joint_index`.
fn check_mimics(
    joints: &[JointInfo],
    joint_index: &HashMap<String, usize>,
    path: &Path,
) -> Result<(), RobotError> {
    if let Some((j, m)) = joints.iter().find_map(|j| {
        j.mimic
            .as_ref()
            .filter(|m| !joint_index.contains_key(&m.joint))
            .map(|m| (j, m))
    }) {
        return Err(invalid(
            path,
            format!("joint `{}` <mimic>", j.name),
            format!(
                "mimics joint `{}`, which is not defined in the file",
                m.joint
            ),
        ));
    }
    Ok(())
}

/// The name of joint `i` (`?` if out of range).
fn joints_name(joints: &[JointInfo], i: usize) -> &str {
    joints.get(i).map(|j| j.name.as_str()).unwrap_or("?")
}

/// Follow parent pointers from `start` until a link repeats; name the cycle's joints.
fn cycle_from(links: &[LinkInfo], joints: &[JointInfo], start: usize) -> String {
    let mut seen = vec![usize::MAX; links.len()];
    let mut order = Vec::new();
    let mut l = start;
    while seen[l] == usize::MAX {
        seen[l] = order.len();
        match links[l].parent_joint {
            Some(j) => {
                order.push(j);
                l = joints[j].parent;
            }
            None => break,
        }
    }
    let first = if seen[l] == usize::MAX { 0 } else { seen[l] };
    let mut names: Vec<String> = order[first..]
        .iter()
        .map(|&j| format!("`{}`", joints[j].name))
        .collect();
    names.reverse();
    names.join(", ")
}

/// Reject `values` (of `what`) with a non-finite entry.
fn finite(what: &str, values: &[f64]) -> Result<(), String> {
    if values.iter().any(|v| !v.is_finite()) {
        return Err(format!("{what} {values:?} is not finite"));
    }
    Ok(())
}

/// Check a link's numbers: finite inertial origin and inertia, mass finite and
/// ≥ 0, visual and collision origins finite and geometry sizes finite and ≥ 0.
fn check_link(l: &urdf_rs::Link) -> Result<(), String> {
    let i = &l.inertial;
    finite("<inertial><origin xyz>", &i.origin.xyz.0)?;
    finite("<inertial><origin rpy>", &i.origin.rpy.0)?;
    let m = i.mass.value;
    if !m.is_finite() || m < 0.0 {
        return Err(format!("<mass value=\"{m}\"> must be finite and ≥ 0"));
    }
    let t = &i.inertia;
    finite("<inertia>", &[t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz])?;
    let geoms = l
        .visual
        .iter()
        .map(|v| (&v.origin, &v.geometry, "<visual>"))
        .chain(
            l.collision
                .iter()
                .map(|c| (&c.origin, &c.geometry, "<collision>")),
        );
    for (origin, g, what) in geoms {
        finite(&format!("{what}<origin xyz>"), &origin.xyz.0)?;
        finite(&format!("{what}<origin rpy>"), &origin.rpy.0)?;
        let dims: Vec<f64> = match g {
            urdf_rs::Geometry::Box { size } => size.0.to_vec(),
            urdf_rs::Geometry::Cylinder { radius, length }
            | urdf_rs::Geometry::Capsule { radius, length } => vec![*radius, *length],
            urdf_rs::Geometry::Sphere { radius } => vec![*radius],
            urdf_rs::Geometry::Mesh { scale, .. } => {
                scale.map(|s| s.0.to_vec()).unwrap_or_default()
            }
        };
        if dims.iter().any(|d| !d.is_finite() || *d < 0.0) {
            return Err(format!(
                "{what} geometry size {dims:?} must be finite and ≥ 0"
            ));
        }
    }
    Ok(())
}

/// The [`JointInfo`] of `j` (links `parent`, `child`): finite origin, axis,
/// limits and mimic, a non-zero axis for moving joints, velocity and effort ≥ 0
/// and `lower ≤ upper` for revolute and prismatic joints.
fn joint_info(j: &urdf_rs::Joint, parent: usize, child: usize) -> Result<JointInfo, String> {
    let kind = JointKind::from_urdf(&j.joint_type);
    finite("<origin xyz>", &j.origin.xyz.0)?;
    finite("<origin rpy>", &j.origin.rpy.0)?;
    finite("<axis xyz>", &j.axis.xyz.0)?;
    let a = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
    let axis = match Unit::try_new(a, 1e-12) {
        Some(u) => u,
        None if kind.is_moving() => {
            return Err(format!("<axis xyz=\"{} {} {}\"> is zero", a.x, a.y, a.z))
        }
        None => Vector3::x_axis(),
    };
    let l = &j.limit;
    finite("<limit>", &[l.lower, l.upper, l.velocity, l.effort])?;
    if l.velocity < 0.0 || l.effort < 0.0 {
        return Err(format!(
            "<limit velocity=\"{}\" effort=\"{}\"> must be ≥ 0",
            l.velocity, l.effort
        ));
    }
    let (lower, upper) = match kind {
        JointKind::Revolute | JointKind::Prismatic => {
            if l.lower > l.upper {
                return Err(format!(
                    "<limit lower=\"{}\" upper=\"{}\">: lower is above upper",
                    l.lower, l.upper
                ));
            }
            (l.lower, l.upper)
        }
        JointKind::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
        _ => (0.0, 0.0),
    };
    let mimic = match &j.mimic {
        Some(m) => {
            let multiplier = m.multiplier.unwrap_or(1.0);
            let offset = m.offset.unwrap_or(0.0);
            finite("<mimic>", &[multiplier, offset])?;
            Some(Mimic {
                joint: m.joint.clone(),
                multiplier,
                offset,
            })
        }
        None => None,
    };
    Ok(JointInfo {
        name: j.name.clone(),
        kind,
        parent,
        child,
        origin: pose_from_urdf(&j.origin),
        axis,
        limits: JointLimits {
            lower,
            upper,
            velocity: l.velocity,
            effort: l.effort,
        },
        mimic,
    })
}
