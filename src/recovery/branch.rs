//! Branches learned from human demonstrations (IMP book §6.4): what the robot
//! keeps of a demonstrated recovery, on the robot's side of the anomaly
//! interface.
//!
//! A branch is a joint-space DMP learned from one demonstration that replaces
//! a behaviour `B_i` of the task for one fault. Its goal for a new execution
//! follows Eq. 6.5, `N_g^h = P · T`: `P` is the nominal goal pose of `B_i` in
//! this execution and `T = P_demo⁻¹ · E_demo` the transformation from the
//! nominal goal at the time of the demonstration to where the demonstration
//! ended. Each branch is an exploring node of the task graph, leaving the
//! behaviour before `B_i` and joining the one after it.

use crate::primitive::learn::fit_dmp;
use crate::primitive::{Demo, Dmp, DmpValidParams, PrimitiveError};
use crate::task::{TaskError, TaskGraph};
use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

/// Errors of branch learning and execution.
#[derive(Debug, thiserror::Error)]
pub enum BranchError {
    /// The demonstration cannot be learned from.
    #[error(
        "demonstration has {samples} samples of {joints} joints; need ≥ 3 samples of {expected}"
    )]
    BadDemonstration {
        /// Samples given.
        samples: usize,
        /// Joints in the first sample.
        joints: usize,
        /// Joints the arm has.
        expected: usize,
    },
    /// The demonstration does not make a DMP demonstration.
    #[error("demonstration: {0}")]
    Demo(String),
    /// No branch with this id.
    #[error("no branch {0}")]
    NoBranch(usize),
    /// The goal of Eq. 6.5 is out of the arm's reach (the IK's own words).
    #[error("{0}")]
    Unreachable(String),
    /// Fitting or rolling out the DMP failed.
    #[error(transparent)]
    Primitive(#[from] PrimitiveError),
    /// The task graph refused the exploring node.
    #[error(transparent)]
    Task(#[from] TaskError),
}

/// A demonstration as joint positions every `dt` (kinesthetic teaching).
#[derive(Debug, Clone, PartialEq)]
pub struct JointDemonstration {
    /// Sample period, s.
    pub dt: f64,
    /// Joint positions, one row per sample.
    pub joints: Vec<Vec<f64>>,
}

/// Where a behaviour of the current task execution starts and nominally ends.
#[derive(Debug, Clone, PartialEq)]
pub struct BehaviourSpan {
    /// Position of the behaviour in the task's sequence of behaviours (0-based).
    pub index: usize,
    /// Joint configuration at its start.
    pub start: Vec<f64>,
    /// Its nominal goal configuration in this execution.
    pub goal: Vec<f64>,
}

/// The arm's kinematics as Eq. 6.5 needs it: the tool pose of a joint
/// configuration, and a configuration that puts the tool at a pose.
pub trait ToolKinematics {
    /// Forward kinematics: the tool pose of `q`.
    fn tool_pose(&self, q: &[f64]) -> Isometry3<f64>;
    /// Inverse kinematics of `pose`, starting from `seed`
    /// ([`BranchError::Unreachable`] when it fails).
    fn reach(&self, pose: &Isometry3<f64>, seed: &[f64]) -> Result<Vec<f64>, BranchError>;
}

/// A branch learned from a human demonstration.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Branch {
    /// The fault it answers.
    pub fault: String,
    /// The behaviour it replaces.
    pub behaviour: String,
    /// Label of its samples (`behaviour~fault`).
    pub label: String,
    /// The learned DMP.
    pub dmp: Dmp,
    /// `T` of Eq. 6.5 (demonstration end relative to the nominal goal).
    pub goal_offset: Isometry3<f64>,
    /// Primitive id of the branch in the task graph.
    pub primitive: u32,
    /// Its exploring node.
    pub node: usize,
    /// Times it ran.
    pub runs: usize,
}

/// What the robot keeps of its task from one execution to the next: the
/// branches it learned and the task graph with their exploring nodes.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BranchLibrary {
    /// Learned branches.
    pub branches: Vec<Branch>,
    /// The task graph; behaviour `i` of the task is primitive `i`.
    pub graph: TaskGraph,
    /// Primitive id of the first branch (the task's own primitives come before).
    first_primitive: u32,
}

impl BranchLibrary {
    /// No branches yet, over the task graph of a task whose behaviours are the
    /// primitives `0..primitives`.
    pub fn new(graph: TaskGraph, primitives: u32) -> Self {
        Self {
            branches: Vec::new(),
            graph,
            first_primitive: primitives,
        }
    }

    /// The learned branch for `fault` in `behaviour`, if any.
    pub fn find(&self, fault: &str, behaviour: &str) -> Option<usize> {
        self.branches
            .iter()
            .position(|b| b.fault == fault && b.behaviour == behaviour)
    }

    /// Learn a branch for `fault` in the behaviour `span` describes from a
    /// demonstration given at its start: a DMP of the demonstration, the goal
    /// offset `T = P⁻¹ · E` of Eq. 6.5 and an exploring node. Returns its id.
    pub fn learn(
        &mut self,
        fault: &str,
        behaviour: &str,
        span: &BehaviourSpan,
        demo: &JointDemonstration,
        arm: &dyn ToolKinematics,
        params: &DmpValidParams,
    ) -> Result<usize, BranchError> {
        let n = demo.joints.len();
        let dim = span.start.len();
        if n < 3 || demo.joints.iter().any(|r| r.len() != dim) {
            return Err(BranchError::BadDemonstration {
                samples: n,
                joints: demo.joints.first().map_or(0, Vec::len),
                expected: dim,
            });
        }
        let time: Vec<f64> = (0..n).map(|k| k as f64 * demo.dt).collect();
        let flat: Vec<f64> = demo.joints.iter().flatten().copied().collect();
        let taught = Demo::new(time, dim, flat).map_err(|e| BranchError::Demo(e.to_string()))?;
        let dmp = fit_dmp(&[taught], params)?;
        let goal_offset = arm.tool_pose(&span.goal).inverse() * arm.tool_pose(&demo.joints[n - 1]);
        let primitive = self.first_primitive + self.branches.len() as u32;
        let (from, to) = self.neighbours(span.index);
        let node = self.graph.add_exploring_node(from, primitive, to)?;
        self.branches.push(Branch {
            fault: fault.to_string(),
            behaviour: behaviour.to_string(),
            label: format!("{behaviour}~{fault}"),
            dmp,
            goal_offset,
            primitive,
            node,
            runs: 0,
        });
        Ok(self.branches.len() - 1)
    }

    /// The joint set-points (every `dt`) of branch `id` for the behaviour
    /// `span` describes: the DMP from its start to the goal `N_g^h = P · T`
    /// (Eq. 6.5). Counts the run and the transition in the task graph.
    pub fn motion(
        &mut self,
        id: usize,
        span: &BehaviourSpan,
        arm: &dyn ToolKinematics,
        dt: f64,
    ) -> Result<Vec<Vec<f64>>, BranchError> {
        let b = self.branches.get(id).ok_or(BranchError::NoBranch(id))?;
        let goal_pose = arm.tool_pose(&span.goal) * b.goal_offset;
        let goal = arm.reach(&goal_pose, &span.goal)?;
        let roll = b.dmp.rollout(&span.start, &goal, b.dmp.tau, dt)?;
        let node = b.node;
        let path = (0..roll.time.len()).map(|k| roll.row(k).to_vec()).collect();
        self.branches[id].runs += 1;
        let (_, to) = self.neighbours(span.index);
        // The edge exists: it was created with the exploring node.
        let _ = self.graph.record_transition(node, to);
        Ok(path)
    }

    /// The behaviour nodes before and after behaviour `index` (start and goal
    /// at the ends of the task).
    fn neighbours(&self, index: usize) -> (usize, usize) {
        let g = &self.graph;
        let from = match index {
            0 => g.start(),
            i => g.behaviour((i - 1) as u32).unwrap_or(g.start()),
        };
        let to = g.behaviour((index + 1) as u32).unwrap_or(g.goal());
        (from, to)
    }
}
