//! Joint-space discrete DMP: one transformation system per degree of freedom,
//! driven by a shared canonical phase (Ijspeert 2013 eq. 2.1–2.3):
//!
//! ```text
//! τ ż = α_z (β_z (g − y) − z) + f(x),    τ ẏ = z,
//! f(x) = Σ ψ_i(x) w_i / Σ ψ_i(x) · x · (g − y_0)
//! ```
//!
//! **Integrator.** Given `f`, the transformation system is linear. With `e = y − g`
//! and `f` held constant over a step of length `h`, `(e − f/(α_z β_z), z)` evolves by
//! the matrix exponential `Φ = exp(A h)`, `A = (1/τ)·[[0, 1], [−α_z β_z, −α_z]]`,
//! computed once per rollout (nalgebra's Padé `exp`). The forcing term is evaluated
//! at the exact phase of the middle of the step (an exponential midpoint rule), and
//! the phase itself is advanced exactly. The linear spring-damper is therefore exact
//! for any step; the only error is the variation of `f` within a step (second order).
//!
//! **Amplitude scaling.** A degree of freedom whose demonstrations barely move from
//! start to goal (`|g − y_0|` below 5 % of its own range, e.g. an out-and-back motion)
//! is fitted and rolled out *without* the `(g − y_0)` factor; scaling by a near-zero
//! amplitude would blow the weights up and mirror or explode the motion for a new
//! goal (the known ill-conditioning of the 2013 formulation). [`Dmp::goal_scaled`]
//! records the choice per degree of freedom. For a goal-scaled degree of freedom a
//! new goal on the other side of the start mirrors the movement, as in the 2013
//! formulation.

use super::basis::GaussianBasis;
use super::canonical::{for_each_step, CanonicalSystem, Step};
use super::{DmpValidParams, PrimitiveError};
use nalgebra::Matrix2;
use serde::{Deserialize, Serialize};

/// A fitted multi-degree-of-freedom joint-space DMP.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Dmp {
    /// Hyper-parameters it was fitted with.
    pub params: DmpValidParams,
    /// The basis functions of the forcing term.
    pub basis: GaussianBasis,
    /// Forcing-term weights, `weights[d][i]` for degree of freedom `d`, basis `i`.
    pub weights: Vec<Vec<f64>>,
    /// Per degree of freedom: whether the forcing term is scaled by `g − y_0`.
    pub goal_scaled: Vec<bool>,
    /// Default start `y_0` (mean over the demonstrations).
    pub start: Vec<f64>,
    /// Default goal `g` (mean over the demonstrations).
    pub goal: Vec<f64>,
    /// Default duration `τ` in seconds (mean over the demonstrations).
    pub tau: f64,
}

/// A joint-space rollout: positions and velocities sampled at `time`.
#[derive(Debug, Clone, PartialEq)]
pub struct JointTrajectory {
    /// Sample times from 0 to `τ` inclusive.
    pub time: Vec<f64>,
    /// Phase `x` at each sample.
    pub phase: Vec<f64>,
    /// Number of degrees of freedom `D`.
    pub dim: usize,
    /// Row-major positions, `position[t * D + d]`.
    pub position: Vec<f64>,
    /// Row-major velocities `ẏ = z / τ`.
    pub velocity: Vec<f64>,
}

impl JointTrajectory {
    /// Position row `t`.
    pub fn row(&self, t: usize) -> &[f64] {
        &self.position[t * self.dim..(t + 1) * self.dim]
    }
}

/// The exact step of the linear transformation system for one step length.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LinearStep {
    phi: Matrix2<f64>,
    k: f64,
}

impl LinearStep {
    /// `Φ = exp(A h)` for a movement of duration `tau`.
    pub(crate) fn new(params: &DmpValidParams, tau: f64, h: f64) -> Self {
        let k = params.alpha_z() * params.beta_z();
        let a = Matrix2::new(0.0, 1.0 / tau, -k / tau, -params.alpha_z() / tau);
        Self {
            phi: (a * h).exp(),
            k,
        }
    }

    /// Advance `(y, z)` by one step towards goal `g` under the constant forcing `f`.
    #[inline]
    pub(crate) fn apply(&self, y: &mut f64, z: &mut f64, g: f64, f: f64) {
        let shift = g + f / self.k;
        let e = *y - shift;
        let p = &self.phi;
        let e1 = p[(0, 0)] * e + p[(0, 1)] * *z;
        let z1 = p[(1, 0)] * e + p[(1, 1)] * *z;
        *y = shift + e1;
        *z = z1;
    }
}

/// Check a duration / step pair for a rollout.
pub(crate) fn check_timing(tau: f64, dt: f64) -> Result<(), PrimitiveError> {
    if !(tau.is_finite() && tau > 0.0) {
        return Err(PrimitiveError::BadRollout(format!(
            "duration {tau} is not a finite positive number of seconds"
        )));
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(PrimitiveError::BadRollout(format!(
            "time step {dt} is not a finite positive number of seconds"
        )));
    }
    if tau / dt > 1e8 {
        return Err(PrimitiveError::BadRollout(format!(
            "{} steps of {dt} s for {tau} s: more than 1e8 samples",
            (tau / dt).ceil()
        )));
    }
    Ok(())
}

/// Check that a start or goal vector has `dim` finite values.
pub(crate) fn check_vector(what: &str, v: &[f64], dim: usize) -> Result<(), PrimitiveError> {
    if v.len() != dim {
        return Err(PrimitiveError::BadRollout(format!(
            "{what} has {} values, the primitive has {dim}",
            v.len()
        )));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(PrimitiveError::BadRollout(format!(
            "{what} value {} is not finite",
            i + 1
        )));
    }
    Ok(())
}

impl Dmp {
    /// Number of degrees of freedom.
    pub fn dim(&self) -> usize {
        self.weights.len()
    }

    /// Hyper-parameters.
    pub fn params(&self) -> &DmpValidParams {
        &self.params
    }

    /// The canonical system of this DMP.
    pub fn canonical(&self) -> CanonicalSystem {
        CanonicalSystem::new(self.params.alpha_x())
    }

    /// Amplitude factor of degree of freedom `d`: `g − y_0`, or 1 when unscaled.
    fn amplitude(&self, d: usize, start: &[f64], goal: &[f64]) -> f64 {
        if self.goal_scaled[d] {
            goal[d] - start[d]
        } else {
            1.0
        }
    }

    /// Forcing term `f_d(x)` of degree of freedom `d` from precomputed
    /// [`GaussianBasis::features`] `feats` (Ijspeert 2013 eq. 2.3).
    pub fn forcing(&self, d: usize, feats: &[f64], start: &[f64], goal: &[f64]) -> f64 {
        let s: f64 = self.weights[d].iter().zip(feats).map(|(w, p)| w * p).sum();
        s * self.amplitude(d, start, goal)
    }

    /// One step of every degree of freedom (state `ys`, `zs`), forcing evaluated
    /// with the features `feats` of the step's mid phase.
    pub(crate) fn step_all(
        &self,
        ys: &mut [f64],
        zs: &mut [f64],
        start: &[f64],
        goal: &[f64],
        feats: &[f64],
        lin: &LinearStep,
    ) {
        for d in 0..self.dim() {
            let f = self.forcing(d, feats, start, goal);
            lin.apply(&mut ys[d], &mut zs[d], goal[d], f);
        }
    }

    /// Roll out from `start` to `goal` over `tau` seconds, sampled every `dt`
    /// (the last step is shortened to end exactly at `tau`), starting at rest.
    ///
    /// Changing `tau` is the temporal scaling of Ijspeert 2013 section 2.1.3: the
    /// path is the same, only traversed faster or slower.
    pub fn rollout(
        &self,
        start: &[f64],
        goal: &[f64],
        tau: f64,
        dt: f64,
    ) -> Result<JointTrajectory, PrimitiveError> {
        check_vector("start", start, self.dim())?;
        check_vector("goal", goal, self.dim())?;
        check_timing(tau, dt)?;
        let d = self.dim();
        let n_est = (tau / dt).ceil() as usize + 2;
        let mut out = JointTrajectory {
            time: Vec::with_capacity(n_est),
            phase: Vec::with_capacity(n_est),
            dim: d,
            position: Vec::with_capacity(n_est * d),
            velocity: Vec::with_capacity(n_est * d),
        };
        let mut ys = start.to_vec();
        let mut zs = vec![0.0; d];
        out.time.push(0.0);
        out.phase.push(1.0);
        out.position.extend_from_slice(&ys);
        out.velocity.extend_from_slice(&zs);
        let full = LinearStep::new(&self.params, tau, dt);
        let (_, rest) = super::canonical::schedule(tau, dt);
        let partial = LinearStep::new(&self.params, tau, rest.max(f64::MIN_POSITIVE));
        let mut feats = vec![0.0; self.basis.len()];
        for_each_step(&self.canonical(), tau, dt, |s: Step| {
            self.basis.features(s.x_mid, &mut feats);
            let lin = if s.full { &full } else { &partial };
            self.step_all(&mut ys, &mut zs, start, goal, &feats, lin);
            out.time.push(s.t_end);
            out.phase.push(s.x_end);
            out.position.extend_from_slice(&ys);
            out.velocity.extend(zs.iter().map(|z| z / tau));
        });
        Ok(out)
    }

    /// Roll out with the default start, goal and duration learned from the demonstrations.
    pub fn rollout_default(&self, dt: f64) -> Result<JointTrajectory, PrimitiveError> {
        self.rollout(&self.start, &self.goal, self.tau, dt)
    }
}
