//! A physics-backed Baxter kitting world (rapier3d): the right arm picks six
//! household-sized objects that a simulated co-worker places one at a time in a pick
//! region on a table (objects may queue beside it) and puts them into a container on the robot's right, while
//! the wrist F/T sensor, two 4×7 tactile pads, the end-effector twist and the joint
//! states are recorded at a fixed rate; anomalies are injected on demand and logged
//! as ground truth.
//!
//! # Pieces
//! - [`world`]: the scene and the physics. `robots/baxter.urdf` is loaded with
//!   `rapier3d-urdf` as one reduced-coordinate multibody with a fixed root; the left
//!   arm, the head and the sensor/visual-only links are stripped before loading (they
//!   never move in this task and would only cost time). Self-contacts inside the
//!   robot are disabled. Each right-arm joint is a PD motor (force-based, gains in
//!   N·m/rad, the force capped at the URDF effort limit) with a slow integral term
//!   on the set-point that removes the steady gravity sag.
//! - **Grasp model**: the prismatic fingers close by motor (capped at the URDF
//!   effort, 20 N); when both pads touch the same object a fixed joint between the
//!   gripper body and the object is created ("grasp constraint on contact") — rapier
//!   cannot hold a heavy object by friction alone at this step size without jitter.
//!   Opening the gripper removes it. A slip removes it mid-transport and drops the
//!   finger force to 0.5 N, so the object slides out of the fingers and falls.
//! - [`sensors`]: the F/T sensor measures the wrench exerted on everything distal
//!   of the wrist (hand, gripper, fingers, pads and the held object) by the rest of
//!   the world, in the `right_hand` frame, about its origin: contact forces on the
//!   gripper's colliders (from the solver's contact impulses / dt), pushes applied
//!   there, and, for a held object, its weight and inertia `m (g − a)` plus the
//!   contacts it makes with the world. Inertia of the gripper itself and the held
//!   object's rotational inertia are neglected. A constant bias (drawn per run)
//!   and Gaussian noise are added. The tactile pads spread each contact point's
//!   normal force over the 4×7 taxels (4 mm pitch) with a Gaussian kernel
//!   (σ = 3 mm), plus Gaussian noise, clamped at zero.
//! - The camera is replaced by the ground-truth object pose plus Gaussian noise
//!   (σ = 2 mm in position).
//! - [`task`]: the scripted demonstrator: Cartesian waypoints → IK
//!   ([`crate::robot`]) → minimum-jerk joint trajectories, per object Home →
//!   Pre-pick → Pick → Lift (pre-pick pose) → Pre-place → Place (open) → Reset.
//! - [`anomaly`]: injected anomalies (human collision, object slip, tool
//!   collision, wall collision, missed grasp).
//! - [`coworker`]: the co-worker brings the objects at their own pace; objects
//!   wait in line on two spots beside the pick region and are slid onto the pick
//!   spot when the robot starts the next cycle.
//! - [`record`]: one run to CSV rows, the manifest and the feature plot.

pub mod anomaly;
pub mod coworker;
pub mod kitting;
pub mod record;
pub mod sensors;
pub mod task;
pub mod teacher;
pub mod world;

pub use anomaly::{AnomalyEvent, AnomalyKind, AnomalyRates};
pub use record::{record_run, RunOutput, RunParams};

/// Errors of the kitting world.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The robot model could not be loaded or a chain could not be built.
    #[error("robot model: {0}")]
    Robot(#[from] crate::robot::RobotError),
    /// The URDF could not be given to the physics engine.
    #[error("physics: {0}")]
    Physics(String),
    /// The demonstrator found no IK solution for a waypoint.
    #[error("no IK solution for waypoint `{waypoint}` (position error {error:.4} m)")]
    Ik {
        /// Waypoint name.
        waypoint: String,
        /// Remaining position error, m.
        error: f64,
    },
    /// A parameter out of its domain.
    #[error("bad value for {name}: {problem}")]
    BadParameter {
        /// Parameter name.
        name: &'static str,
        /// Why it is rejected.
        problem: String,
    },
    /// Writing an output failed.
    #[error("{path}: {error}")]
    Io {
        /// File concerned.
        path: std::path::PathBuf,
        /// What went wrong.
        error: String,
    },
}

/// The skills of one kitting cycle, in order, with their integer ids (the
/// `skill_id` CSV column).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Skill {
    /// Move to / hold the home pose (id 0).
    Home,
    /// Move above the object (id 1).
    PrePick,
    /// Descend and close the gripper (id 2).
    Pick,
    /// Lift back to the pre-pick pose (id 3).
    Lift,
    /// Transport above the container (id 4).
    PrePlace,
    /// Descend into the container and open (id 5).
    Place,
    /// Return to home (id 6).
    Reset,
}

impl Skill {
    /// All skills in cycle order.
    pub const ALL: [Skill; 7] = [
        Skill::Home,
        Skill::PrePick,
        Skill::Pick,
        Skill::Lift,
        Skill::PrePlace,
        Skill::Place,
        Skill::Reset,
    ];

    /// Integer id (the cycle position).
    pub fn id(self) -> usize {
        Skill::ALL.iter().position(|s| *s == self).unwrap_or(0)
    }

    /// Name written in the CSV `skill` column.
    pub fn name(self) -> &'static str {
        match self {
            Skill::Home => "home",
            Skill::PrePick => "pre_pick",
            Skill::Pick => "pick",
            Skill::Lift => "lift",
            Skill::PrePlace => "pre_place",
            Skill::Place => "place",
            Skill::Reset => "reset",
        }
    }
}
