//! `spair.Dmp`: joint-space discrete DMPs (Ijspeert et al. 2013, eq. 2.1–2.3),
//! fitted to demonstrations and rolled out (`spair::primitive`).

use crate::convert::{self, nth};
use crate::errors::{OrRaise, PrimitiveError};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use spair::primitive::learn::fit_dmp;
use spair::primitive::{Demo, DmpParams, DmpValidParams, FitMethod, PrimitiveError as Error};

/// A fitted joint-space DMP (`spair::primitive::Dmp`).
#[pyclass(module = "spair", frozen)]
pub struct Dmp {
    dmp: spair::primitive::Dmp,
}

/// The DMP hyper-parameters: the defaults with the options given, checked.
fn params(
    n_basis: Option<usize>,
    alpha_z: Option<f64>,
    beta_z: Option<f64>,
    alpha_x: Option<f64>,
    fit: Option<&str>,
    ridge_lambda: Option<f64>,
) -> PyResult<DmpValidParams> {
    let d = DmpValidParams::default();
    let alpha_z = alpha_z.unwrap_or(d.alpha_z());
    let default_lambda = match d.fit() {
        FitMethod::Ridge { lambda } => lambda,
        FitMethod::Lwr => 1e-6,
    };
    let fit = match fit {
        None => match (d.fit(), ridge_lambda) {
            (FitMethod::Ridge { .. }, Some(lambda)) => FitMethod::Ridge { lambda },
            (f, _) => f,
        },
        Some("ridge") => FitMethod::Ridge {
            lambda: ridge_lambda.unwrap_or(default_lambda),
        },
        Some("lwr") => FitMethod::Lwr,
        Some(other) => {
            return Err(PyValueError::new_err(format!(
                "fit `{other}`: expected `ridge` or `lwr`"
            )))
        }
    };
    DmpParams::from(d.clone())
        .n_basis(n_basis.unwrap_or(d.n_basis()))
        .alpha_z(alpha_z)
        // Critical damping for the α_z given, as the default.
        .beta_z(beta_z.unwrap_or(alpha_z / 4.0))
        .alpha_x(alpha_x.unwrap_or(d.alpha_x()))
        .fit(fit)
        .check()
        .or_raise()
}

fn vector(v: Option<&Bound<'_, PyAny>>, default: &[f64], what: &str) -> PyResult<Vec<f64>> {
    v.map_or_else(|| Ok(default.to_vec()), |v| convert::values(v, what))
}

#[pymethods]
impl Dmp {
    /// Fit one DMP to demonstrations of the same movement (`samples ×
    /// degrees of freedom` arrays) with their `times` (s; or a sampling
    /// `period` for all). Unset hyper-parameters take the library defaults
    /// (N = 50, α_z = 25, β_z = α_z / 4, α_x = ln 100, ridge λ = 1e-6).
    #[staticmethod]
    #[pyo3(signature = (demos, *, times=None, period=None, n_basis=None, alpha_z=None,
        beta_z=None, alpha_x=None, fit=None, ridge_lambda=None))]
    #[allow(clippy::too_many_arguments)]
    fn fit(
        demos: Vec<Bound<'_, PyAny>>,
        times: Option<Vec<Bound<'_, PyAny>>>,
        period: Option<f64>,
        n_basis: Option<usize>,
        alpha_z: Option<f64>,
        beta_z: Option<f64>,
        alpha_x: Option<f64>,
        fit: Option<&str>,
        ridge_lambda: Option<f64>,
    ) -> PyResult<Self> {
        if times.is_some() == period.is_some() {
            return Err(PyValueError::new_err(
                "give either `times` (one array per demonstration) or a sampling `period`",
            ));
        }
        let p = params(n_basis, alpha_z, beta_z, alpha_x, fit, ridge_lambda)?;
        let n = demos.len();
        let demos = demos
            .iter()
            .enumerate()
            .map(|(index, a)| {
                let what = format!("demos[{index}]");
                let (values, rows, dim) = convert::rows(a, &what)?;
                let time = match nth(times.as_ref(), index, n, "times")? {
                    Some(t) => convert::values(&t, &format!("times[{index}]"))?,
                    None => (0..rows)
                        .map(|t| t as f64 * period.unwrap_or(1.0))
                        .collect(),
                };
                Demo::new(time, dim, values)
                    .map_err(|source| Error::Demo { index, source })
                    .or_raise()
            })
            .collect::<PyResult<Vec<_>>>()?;
        Ok(Self {
            dmp: fit_dmp(&demos, &p).or_raise()?,
        })
    }

    /// Roll out from `start` to `goal` over `tau` s (defaults: the
    /// demonstrations' means), sampled every `dt` s, starting at rest.
    /// Returns `(time, position, velocity)`; position and velocity are
    /// `samples × degrees of freedom`.
    #[pyo3(signature = (dt, *, start=None, goal=None, tau=None))]
    #[allow(clippy::type_complexity)]
    fn rollout<'py>(
        &self,
        py: Python<'py>,
        dt: f64,
        start: Option<&Bound<'py, PyAny>>,
        goal: Option<&Bound<'py, PyAny>>,
        tau: Option<f64>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
    )> {
        let m = &self.dmp;
        let start = vector(start, &m.start, "start")?;
        let goal = vector(goal, &m.goal, "goal")?;
        let tr = m
            .rollout(&start, &goal, tau.unwrap_or(m.tau), dt)
            .or_raise()?;
        let n = tr.time.len();
        Ok((
            tr.time.into_pyarray(py),
            tr.position.into_pyarray(py).reshape([n, tr.dim])?,
            tr.velocity.into_pyarray(py).reshape([n, tr.dim])?,
        ))
    }

    /// The DMP as JSON (the library's serialisation).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.dmp).map_err(|e| PrimitiveError::new_err(e.to_string()))
    }

    /// A DMP from `to_json`'s text (its hyper-parameters checked as read).
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        let dmp: spair::primitive::Dmp =
            serde_json::from_str(text).map_err(|e| PrimitiveError::new_err(e.to_string()))?;
        let d = dmp.weights.len();
        if dmp.start.len() != d || dmp.goal.len() != d || dmp.goal_scaled.len() != d {
            return Err(PrimitiveError::new_err(format!(
                "start, goal and goal scaling do not match the {d} degrees of freedom"
            )));
        }
        Ok(Self { dmp })
    }

    /// Degrees of freedom.
    #[getter]
    fn dim(&self) -> usize {
        self.dmp.dim()
    }

    /// Default start y₀ (mean over the demonstrations).
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.dmp.start.clone().into_pyarray(py)
    }

    /// Default goal g (mean over the demonstrations).
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.dmp.goal.clone().into_pyarray(py)
    }

    /// Default duration τ (s).
    #[getter]
    fn tau(&self) -> f64 {
        self.dmp.tau
    }

    /// Forcing-term weights, degrees of freedom × basis functions.
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.dmp.basis.len();
        let d = self.dmp.dim();
        self.dmp.weights.concat().into_pyarray(py).reshape([d, n])
    }

    fn __repr__(&self) -> String {
        format!(
            "Dmp(dim={}, tau={}, n_basis={})",
            self.dmp.dim(),
            self.dmp.tau,
            self.dmp.basis.len()
        )
    }
}
