//! Movement primitives: discrete dynamic movement primitives (DMPs).
//!
//! The formulation is the one of Ijspeert, Nakanishi, Hoffmann, Pastor and Schaal,
//! "Dynamical movement primitives: learning attractor models for motor behaviors",
//! *Neural Computation* 25(2), 2013 (cited below as "Ijspeert 2013"), with the
//! orientation extension of Ude, Nemec, Petrič and Morimoto, "Orientation in
//! Cartesian space dynamic movement primitives", ICRA 2014 ("Ude 2014").
//!
//! One concept per file:
//! - [`canonical`]: the phase `x`, `τẋ = −α_x x` (Ijspeert 2013 eq. 2.2);
//! - [`basis`]: the Gaussian basis functions `ψ_i(x)` (eq. 2.3);
//! - [`dmp`]: the joint-space transformation system and its exact integrator (eq. 2.1);
//! - [`cartesian`]: position plus unit-quaternion orientation (Ude 2014 eq. 16–19);
//! - [`learn`]: fitting the forcing term from one or several demonstrations;
//! - [`movement`]: a primitive over named columns (joint part, Cartesian part or
//!   both) rolled out on one shared phase.

pub mod basis;
pub mod canonical;
pub mod cartesian;
pub mod dmp;
pub mod learn;
pub mod movement;

pub use basis::GaussianBasis;
pub use canonical::CanonicalSystem;
pub use cartesian::{CartesianDmp, CartesianTrajectory, PoseDemo};
pub use dmp::{Dmp, JointTrajectory};
pub use learn::{Demo, SegmentStats};
pub use movement::{MovementPrimitive, RolloutSpec, Trajectory};

/// A robot's learned primitives as its controller runs them: the joint
/// set-points of primitive `id` of the task, generalised to this execution's
/// start and goal. A world that executes learned primitives calls this; what
/// the primitives are (joint or Cartesian DMPs, the IK behind them) stays on
/// the robot's side.
pub trait PrimitiveExecutor: Send + Sync {
    /// Set-points every `dt` s of primitive `id` from the configuration `from`
    /// to `goal`, over `tau` s.
    fn rollout(
        &self,
        id: usize,
        from: &[f64],
        goal: &[f64],
        tau: f64,
        dt: f64,
    ) -> Result<Vec<Vec<f64>>, PrimitiveError>;
}

use serde::{Deserialize, Serialize};

/// Errors from building, fitting or rolling out movement primitives.
#[derive(Debug, thiserror::Error)]
pub enum PrimitiveError {
    /// A hyper-parameter is out of its valid range.
    #[error("invalid parameter `{name}`: {problem}")]
    BadParameter {
        /// Parameter name.
        name: &'static str,
        /// What is wrong with it.
        problem: String,
    },
    /// A demonstration cannot be learned from (too short, wrong shape, ...).
    #[error("demonstration {index}: {problem}")]
    BadDemo {
        /// 0-based index of the demonstration among those given.
        index: usize,
        /// What is wrong with it.
        problem: String,
    },
    /// A demonstration is unusable (shape, time axis, orientations).
    #[error("demonstration {index}: {source}")]
    Demo {
        /// 0-based index of the demonstration among those given.
        index: usize,
        /// What is wrong with it.
        source: DemoError,
    },
    /// No demonstration was given.
    #[error("no demonstration to learn from")]
    NoDemo,
    /// A rollout request does not fit the primitive (dimension, duration, dt, ...).
    #[error("rollout: {0}")]
    BadRollout(String),
}

/// Errors of building a demonstration ([`Demo::new`], [`PoseDemo::new`]) and of
/// reading a quaternion.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DemoError {
    /// No degree of freedom.
    #[error("a demonstration needs at least one degree of freedom")]
    NoDof,
    /// The positions do not fill `samples x dim`.
    #[error("{values} position values for {samples} samples x {dim} degrees of freedom")]
    Shape {
        /// Values given.
        values: usize,
        /// Samples.
        samples: usize,
        /// Degrees of freedom.
        dim: usize,
    },
    /// Time stamps, positions and orientations differ in number.
    #[error("{times} time stamps, {positions} positions, {orientations} orientations")]
    PoseShape {
        /// Time stamps.
        times: usize,
        /// Positions.
        positions: usize,
        /// Orientations.
        orientations: usize,
    },
    /// A NaN or infinite position.
    #[error("non-finite position")]
    NonFinitePosition,
    /// Fewer than 3 samples.
    #[error("{0} samples; at least 3 are needed for velocities and accelerations")]
    TooFewSamples(usize),
    /// A NaN or infinite time stamp.
    #[error("non-finite time stamp")]
    NonFiniteTime,
    /// The time axis does not strictly increase.
    #[error("time stamps not strictly increasing: {prev} then {next}")]
    TimeOrder {
        /// The earlier stamp.
        prev: f64,
        /// The stamp that does not exceed it.
        next: f64,
    },
    /// A quaternion without 4 values.
    #[error("a quaternion needs 4 values, got {0}")]
    QuaternionLength(usize),
    /// A quaternion that cannot be normalised.
    #[error("quaternion {q:?} has norm {norm}, cannot normalise")]
    QuaternionNorm {
        /// The values `[x, y, z, w]`.
        q: Vec<f64>,
        /// Their norm.
        norm: f64,
    },
    /// A sample's orientation is unusable.
    #[error("sample {sample}: {source}")]
    Sample {
        /// 0-based sample.
        sample: usize,
        /// Why.
        source: Box<DemoError>,
    },
}

// Lets `?` pass a demonstration error on in code whose errors are still strings.

/// How the forcing-term weights are fitted to the demonstrations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum FitMethod {
    /// Locally weighted regression: every weight is fitted on its own, weighted by
    /// its basis function (Ijspeert 2013 eq. 2.14). Local, no linear solve, but the
    /// normalised mixture only approximates the least-squares fit.
    Lwr,
    /// Ridge regression of the normalised mixture `Σψ_i w_i / Σψ_i · x` on the
    /// targets: one `N×N` Cholesky solve shared by every degree of freedom.
    /// `lambda` is relative to the mean diagonal of the Gram matrix.
    Ridge {
        /// Relative Tikhonov regulariser (> 0).
        lambda: f64,
    },
}

crate::checked_params! {
    /// Hyper-parameters of a DMP (Ijspeert 2013 section 2.1), unchecked: set
    /// values, then [`DmpParams::check`].
    ///
    /// Defaults: `N = 50` basis functions, `α_z = 25`, `β_z = α_z / 4` (critical
    /// damping), `α_x = ln 100` so that the phase has decayed to 1 % at `t = τ`, and
    /// ridge fitting with `λ = 1e-6` (reproduces the demonstration more closely than
    /// LWR at the same `N`; see the test `ridge_fits_better_than_lwr`).
    pub struct DmpParams;
    /// Validated DMP hyper-parameters (from [`DmpParams::check`]; a model file
    /// is checked when read).
    pub struct DmpValidParams;
    values DmpValues, error PrimitiveError;
    n_basis: usize = "number of Gaussian basis functions `N` (≥ 2).",
    alpha_z: f64 = "spring-damper gain `α_z` (> 0).",
    beta_z: f64 = "spring gain `β_z` (> 0); `α_z / 4` is critically damped.",
    alpha_x: f64 = "canonical-system gain `α_x` (> 0).",
    fit: FitMethod = "how the weights are fitted.",
}

impl Default for DmpValues {
    fn default() -> Self {
        Self {
            n_basis: 50,
            alpha_z: 25.0,
            beta_z: 25.0 / 4.0,
            alpha_x: 100f64.ln(),
            fit: FitMethod::Ridge { lambda: 1e-6 },
        }
    }
}

impl DmpValues {
    /// Check every value; the error names the first bad parameter.
    fn validate(&self) -> Result<(), PrimitiveError> {
        let bad = |name, problem: String| Err(PrimitiveError::BadParameter { name, problem });
        if self.n_basis < 2 {
            return bad("n_basis", format!("{} < 2", self.n_basis));
        }
        for (name, v) in [
            ("alpha_z", self.alpha_z),
            ("beta_z", self.beta_z),
            ("alpha_x", self.alpha_x),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(name, format!("{v} is not a finite positive number"));
            }
        }
        if let FitMethod::Ridge { lambda } = self.fit {
            if !(lambda.is_finite() && lambda > 0.0) {
                return bad(
                    "lambda",
                    format!("{lambda} is not a finite positive number"),
                );
            }
        }
        Ok(())
    }
}
