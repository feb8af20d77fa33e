//! `spair.Robot`, `spair.Chain` and `spair.IkSolution`: URDF models, forward
//! kinematics, the geometric Jacobian and damped-least-squares IK with joint
//! limits (`spair::robot`). Positions in m, quaternions `[x, y, z, w]`.

use crate::convert;
use crate::errors::OrRaise;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use spair::robot::{
    pose_from_xyz_xyzw, pose_to_xyz_xyzw, IkParams, IkTarget, RobotError, RobotModel,
};
use std::path::PathBuf;

/// A robot model read from a URDF file and checked as a tree.
#[pyclass(module = "spair", frozen)]
pub struct Robot {
    model: RobotModel,
}

#[pymethods]
impl Robot {
    /// Read and check a URDF file.
    #[new]
    fn new(path: PathBuf) -> PyResult<Self> {
        Ok(Self {
            model: RobotModel::load(&path).or_raise()?,
        })
    }

    /// The robot's name.
    #[getter]
    fn name(&self) -> String {
        self.model.name().to_string()
    }

    /// Link names.
    #[getter]
    fn links(&self) -> Vec<String> {
        self.model.links().iter().map(|l| l.name.clone()).collect()
    }

    /// Names of the moving joints (revolute, continuous, prismatic).
    #[getter]
    fn joints(&self) -> Vec<String> {
        self.model.moving_joints().map(|j| j.name.clone()).collect()
    }

    /// The kinematic chain from link `base` to link `tip`.
    fn chain(&self, base: &str, tip: &str) -> PyResult<Chain> {
        Ok(Chain {
            chain: self.model.chain(base, tip).or_raise()?,
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(name={:?}, links={}, moving joints={})",
            self.model.name(),
            self.model.links().len(),
            self.model.moving_joints().count()
        )
    }
}

/// The result of an IK solve.
#[pyclass(module = "spair", frozen)]
pub struct IkSolution {
    joints: Vec<f64>,
    /// Distance from the target position (m).
    #[pyo3(get)]
    position_error: f64,
    /// Rotation angle to the target orientation (rad; `None` for a position target).
    #[pyo3(get)]
    orientation_error: Option<f64>,
    /// Both residuals within the tolerances.
    #[pyo3(get)]
    converged: bool,
    /// Attempts made (1 = converged from the seed).
    #[pyo3(get)]
    attempts: usize,
    /// Iterations over all attempts.
    #[pyo3(get)]
    iterations: usize,
}

#[pymethods]
impl IkSolution {
    /// Joint values in chain order, within the limits.
    #[getter]
    fn joints<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.joints.clone().into_pyarray(py)
    }

    fn __repr__(&self) -> String {
        format!(
            "IkSolution(converged={}, position_error={:.2e}, orientation_error={:?}, attempts={})",
            self.converged, self.position_error, self.orientation_error, self.attempts
        )
    }
}

/// A kinematic chain between two links; joint vectors hold one value per
/// moving joint, in `joint_names` order.
#[pyclass(module = "spair", frozen)]
pub struct Chain {
    chain: spair::robot::Chain,
}

/// A position and a quaternion as numpy arrays.
type PoseArrays<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

fn fixed<const N: usize>(v: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; N]> {
    let v = convert::values(v, what)?;
    v.try_into().map_err(|v: Vec<f64>| {
        PyValueError::new_err(format!("{what}: {N} values expected, got {}", v.len()))
    })
}

#[pymethods]
impl Chain {
    /// Moving joints, in order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.chain
            .joint_names()
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    /// Number of moving joints.
    #[getter]
    fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// Position limits per joint (`dof × 2`: lower, upper; ±inf for continuous joints).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let v: Vec<f64> = self
            .chain
            .joints()
            .iter()
            .flat_map(|j| [j.limits.lower, j.limits.upper])
            .collect();
        v.into_pyarray(py).reshape([self.chain.dof(), 2])
    }

    /// Forward kinematics: the tip's pose in the base frame as
    /// `(position [x, y, z], quaternion [x, y, z, w])`.
    fn fk<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<PoseArrays<'py>> {
        let q = convert::values(q, "q")?;
        let (p, r) = pose_to_xyz_xyzw(&self.chain.pose(&q).or_raise()?);
        Ok((p.to_vec().into_pyarray(py), r.to_vec().into_pyarray(py)))
    }

    /// Forward kinematics as a 4 × 4 homogeneous transform.
    fn fk_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = convert::values(q, "q")?;
        let m = self.chain.pose(&q).or_raise()?.to_homogeneous();
        let m = &m;
        let rows: Vec<f64> = (0..4)
            .flat_map(|i| (0..4).map(move |j| m[(i, j)]))
            .collect();
        rows.into_pyarray(py).reshape([4, 4])
    }

    /// The geometric Jacobian (6 × dof: linear rows, then angular), base frame.
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = convert::values(q, "q")?;
        let j = self.chain.jacobian(&q).or_raise()?;
        let n = j.ncols();
        let j = &j;
        let rows: Vec<f64> = (0..6)
            .flat_map(|i| (0..n).map(move |k| j[(i, k)]))
            .collect();
        rows.into_pyarray(py).reshape([6, n])
    }

    /// Inverse kinematics for a `position` (and an `orientation` quaternion
    /// `[x, y, z, w]`; `None`: position only) from `seed` (default zeros
    /// clamped into the limits), with seeded random restarts. Unset options
    /// take the library defaults (tolerances 1e-5, 40 iterations, 200 attempts,
    /// restart seed 0).
    #[pyo3(signature = (position, orientation=None, *, seed=None, position_tolerance=None,
        orientation_tolerance=None, max_iterations=None, max_attempts=None, restart_seed=None))]
    #[allow(clippy::too_many_arguments)]
    fn ik(
        &self,
        py: Python<'_>,
        position: &Bound<'_, PyAny>,
        orientation: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        position_tolerance: Option<f64>,
        orientation_tolerance: Option<f64>,
        max_iterations: Option<usize>,
        max_attempts: Option<usize>,
        restart_seed: Option<u64>,
    ) -> PyResult<IkSolution> {
        let p: [f64; 3] = fixed(position, "position")?;
        let target = match orientation {
            Some(o) => IkTarget::Pose(pose_from_xyz_xyzw(p, fixed(o, "orientation")?).or_raise()?),
            None => {
                if p.iter().any(|v| !v.is_finite()) {
                    return Err(RobotError::BadParameter {
                        name: "position",
                        problem: "must be finite".into(),
                    })
                    .or_raise();
                }
                IkTarget::Position(nalgebra::Vector3::from(p))
            }
        };
        let seed = seed.map(|s| convert::values(s, "seed")).transpose()?;
        let d = IkParams::default();
        let params = IkParams {
            position_tolerance: position_tolerance.unwrap_or(d.position_tolerance),
            orientation_tolerance: orientation_tolerance.unwrap_or(d.orientation_tolerance),
            max_iterations: max_iterations.unwrap_or(d.max_iterations),
            max_attempts: max_attempts.unwrap_or(d.max_attempts),
            seed: restart_seed.unwrap_or(d.seed),
            ..d
        };
        let s = py
            .detach(|| self.chain.solve_ik(&target, seed.as_deref(), &params))
            .or_raise()?;
        Ok(IkSolution {
            joints: s.joints,
            position_error: s.position_error,
            orientation_error: s.orientation_error,
            converged: s.converged,
            attempts: s.attempts,
            iterations: s.iterations,
        })
    }

    fn __repr__(&self) -> String {
        format!("Chain({}, dof={})", self.chain.describe(), self.chain.dof())
    }
}
