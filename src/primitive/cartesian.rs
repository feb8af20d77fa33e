//! Cartesian DMP: position plus orientation as a unit quaternion (Ude 2014).
//!
//! The position is a 3-degree-of-freedom [`Dmp`]. The orientation `q` follows
//! (Ude 2014 eq. 16–19, with `e_o = 2·log(g * q̄)` the rotation vector from `q` to `g`):
//!
//! ```text
//! τ η̇ = α_z (β_z · 2·log(g * q̄) − η) + f_o(x),     τ q̇ = ½ η * q,
//! f_o(x) = Σ ψ_i(x) w_i / Σ ψ_i(x) · x          (w_i ∈ R³)
//! ```
//!
//! Position and orientation share **one** canonical phase, stepped once per sample,
//! so they stay in sync under temporal scaling. The orientation forcing term is not
//! scaled by the start-to-goal rotation (`D_o = I`): Ude's `diag(2·log(g * q̄_0))`
//! depends on the frame and vanishes for rotations about a single axis.
//!
//! **Integrator (orientation).** The rotation error is not linear in `q`, so there is
//! no exact step. Each sample step is split into sub-steps of at most `τ/1000`,
//! integrated by semi-implicit Euler on `η` followed by the exponential map,
//! `q ← exp(h/(2τ)·η) * q` (the rotation by `h·η/τ`), with the forcing term held at
//! the step's mid phase; `q` is renormalised after every sub-step so it stays unit
//! norm. Files store quaternions as `[x, y, z, w]` (ROS order).

use super::basis::GaussianBasis;
use super::canonical::{for_each_step, Step};
use super::dmp::{check_timing, check_vector, Dmp, LinearStep};
use super::learn::{check_time, derivatives, fit_dmp, mean_std, Demo, WeightFit};
use super::{DemoError, DmpValidParams, PrimitiveError};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Unit quaternion from `[x, y, z, w]`, normalised; refuses non-finite or near-zero input.
pub fn quat_from_xyzw(q: &[f64]) -> Result<UnitQuaternion<f64>, DemoError> {
    if q.len() != 4 {
        return Err(DemoError::QuaternionLength(q.len()));
    }
    let raw = Quaternion::new(q[3], q[0], q[1], q[2]);
    let n = raw.norm();
    if !n.is_finite() || n < 1e-6 {
        return Err(DemoError::QuaternionNorm {
            q: q.to_vec(),
            norm: n,
        });
    }
    Ok(UnitQuaternion::new_normalize(raw))
}

/// `[x, y, z, w]` of a unit quaternion.
pub fn quat_to_xyzw(q: &UnitQuaternion<f64>) -> [f64; 4] {
    let c = q.coords;
    [c[0], c[1], c[2], c[3]]
}

/// `2·log(a * b̄)`: the rotation vector (axis × angle, angle ∈ [0, π]) taking `b` to
/// `a` along the shortest path (Ude 2014 eq. 17).
pub fn rotation_error(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> Vector3<f64> {
    let mut d = (a * b.inverse()).into_inner();
    if d.w < 0.0 {
        d = -d;
    }
    let v = d.imag();
    let s = v.norm();
    if s < 1e-12 {
        // atan2(s, w) / s → 1 / w for small angles.
        return v * (2.0 / d.w.max(1e-300));
    }
    v * (2.0 * s.atan2(d.w) / s)
}

/// One demonstration of a Cartesian pose trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseDemo {
    /// Time stamps in seconds, strictly increasing, at least 3.
    pub time: Vec<f64>,
    /// Positions `[x, y, z]`.
    pub position: Vec<[f64; 3]>,
    /// Orientations `[x, y, z, w]`, normalised and made sign-continuous on construction.
    pub orientation: Vec<[f64; 4]>,
}

impl PoseDemo {
    /// Build a pose demonstration; quaternions are normalised and flipped where
    /// needed so that consecutive samples lie on the same hemisphere.
    pub fn new(
        time: Vec<f64>,
        position: Vec<[f64; 3]>,
        orientation: Vec<[f64; 4]>,
    ) -> Result<Self, DemoError> {
        check_time(&time)?;
        if position.len() != time.len() || orientation.len() != time.len() {
            return Err(DemoError::PoseShape {
                times: time.len(),
                positions: position.len(),
                orientations: orientation.len(),
            });
        }
        if position.iter().flatten().any(|v| !v.is_finite()) {
            return Err(DemoError::NonFinitePosition);
        }
        let mut out: Vec<[f64; 4]> = Vec::with_capacity(orientation.len());
        for (t, q) in orientation.iter().enumerate() {
            let u = quat_from_xyzw(q).map_err(|e| DemoError::Sample {
                sample: t,
                source: Box::new(e),
            })?;
            let mut c = quat_to_xyzw(&u);
            if let Some(prev) = out.last() {
                let dot: f64 = prev.iter().zip(&c).map(|(a, b)| a * b).sum();
                if dot < 0.0 {
                    c.iter_mut().for_each(|v| *v = -*v);
                }
            }
            out.push(c);
        }
        Ok(Self {
            time,
            position,
            orientation: out,
        })
    }
}

/// A fitted Cartesian DMP.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CartesianDmp {
    /// The position part (3 degrees of freedom; its parameters and basis are shared).
    pub position: Dmp,
    /// Orientation forcing weights, `orientation_weights[axis][i]`.
    pub orientation_weights: Vec<Vec<f64>>,
    /// Default start orientation `[x, y, z, w]` (mean of the demonstrations).
    pub start_orientation: [f64; 4],
    /// Default goal orientation `[x, y, z, w]` (mean of the demonstrations).
    pub goal_orientation: [f64; 4],
}

/// A Cartesian rollout sampled at `time`.
#[derive(Debug, Clone, PartialEq)]
pub struct CartesianTrajectory {
    /// Sample times from 0 to `τ` inclusive.
    pub time: Vec<f64>,
    /// Phase at each sample.
    pub phase: Vec<f64>,
    /// Positions `[x, y, z]`.
    pub position: Vec<[f64; 3]>,
    /// Orientations `[x, y, z, w]` (unit norm).
    pub orientation: Vec<[f64; 4]>,
    /// Angular velocities `ω = η / τ` in rad/s (world frame).
    pub angular_velocity: Vec<[f64; 3]>,
}

/// Rollout state of the orientation part.
pub(crate) struct OrientationState {
    pub q: UnitQuaternion<f64>,
    pub eta: Vector3<f64>,
}

/// Sum of the quaternions after sign alignment, renormalised (chordal mean).
fn mean_quaternion(qs: &[[f64; 4]]) -> [f64; 4] {
    let rows: Vec<Vec<f64>> = qs
        .iter()
        .map(|q| {
            let dot: f64 = q.iter().zip(&qs[0]).map(|(a, b)| a * b).sum();
            let s = if dot < 0.0 { -1.0 } else { 1.0 };
            q.iter().map(|v| v * s).collect()
        })
        .collect();
    let (m, _) = mean_std(&rows);
    let n = m.iter().map(|v| v * v).sum::<f64>().sqrt();
    if n < 1e-9 {
        return qs[0];
    }
    [m[0] / n, m[1] / n, m[2] / n, m[3] / n]
}

impl CartesianDmp {
    /// Fit position and orientation to one or several pose demonstrations.
    pub fn fit(demos: &[PoseDemo], params: &DmpValidParams) -> Result<Self, PrimitiveError> {
        if demos.is_empty() {
            return Err(PrimitiveError::NoDemo);
        }
        let pos_demos: Vec<Demo> = demos
            .iter()
            .enumerate()
            .map(|(index, d)| {
                Demo::new(
                    d.time.clone(),
                    3,
                    d.position.iter().flatten().copied().collect(),
                )
                .map_err(|source| PrimitiveError::Demo { index, source })
            })
            .collect::<Result<_, _>>()?;
        let position = fit_dmp(&pos_demos, params)?;
        let basis: &GaussianBasis = &position.basis;
        let mut fit = WeightFit::new(basis, params.fit(), 3);
        let (az, bz) = (params.alpha_z(), params.beta_z());
        let mut starts = Vec::new();
        let mut goals = Vec::new();
        for (index, demo) in demos.iter().enumerate() {
            let n = demo.time.len();
            let qs: Vec<UnitQuaternion<f64>> = demo
                .orientation
                .iter()
                .map(|q| quat_from_xyzw(q))
                .collect::<Result<_, _>>()
                .map_err(|source| PrimitiveError::Demo { index, source })?;
            let t = &demo.time;
            let tau = t[n - 1] - t[0];
            let goal = qs[n - 1];
            // Angular velocity by central log differences, one-sided at the ends.
            let omega: Vec<Vector3<f64>> = (0..n)
                .map(|i| {
                    let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
                    rotation_error(&qs[b], &qs[a]) / (t[b] - t[a])
                })
                .collect();
            let mut domega = vec![Vector3::zeros(); n];
            for axis in 0..3 {
                let w: Vec<f64> = omega.iter().map(|o| o[axis]).collect();
                let (dw, _) = derivatives(t, &w);
                for (o, v) in domega.iter_mut().zip(dw) {
                    o[axis] = v;
                }
            }
            let c = 1.0 / n as f64;
            for i in 0..n {
                let e = rotation_error(&goal, &qs[i]);
                let f = domega[i] * (tau * tau) - (e * bz - omega[i] * tau) * az;
                let x = (-params.alpha_x() * (t[i] - t[0]) / tau).exp();
                fit.add(x, f.as_slice(), c);
            }
            starts.push(demo.orientation[0]);
            goals.push(demo.orientation[n - 1]);
        }
        let orientation_weights = fit.solve()?;
        Ok(Self {
            position,
            orientation_weights,
            start_orientation: mean_quaternion(&starts),
            goal_orientation: mean_quaternion(&goals),
        })
    }

    /// Hyper-parameters (shared by position and orientation).
    pub fn params(&self) -> &DmpValidParams {
        &self.position.params
    }

    /// Orientation forcing `f_o(x)` from precomputed basis features.
    pub fn orientation_forcing(&self, feats: &[f64]) -> Vector3<f64> {
        let mut f = Vector3::zeros();
        for (axis, w) in self.orientation_weights.iter().enumerate() {
            f[axis] = w.iter().zip(feats).map(|(a, b)| a * b).sum();
        }
        f
    }

    /// Advance the orientation over one sample step of length `h` (see the module
    /// documentation for the sub-stepping).
    pub(crate) fn step_orientation(
        &self,
        st: &mut OrientationState,
        goal: &UnitQuaternion<f64>,
        feats: &[f64],
        h: f64,
        tau: f64,
    ) {
        let p = self.params();
        let f = self.orientation_forcing(feats);
        let m = (h / (tau / 1000.0)).ceil().max(1.0) as usize;
        let hs = h / m as f64;
        for _ in 0..m {
            let e = rotation_error(goal, &st.q);
            st.eta += ((e * p.beta_z() - st.eta) * p.alpha_z() + f) * (hs / tau);
            let rot = UnitQuaternion::from_scaled_axis(st.eta * (hs / tau));
            st.q = UnitQuaternion::new_normalize((rot * st.q).into_inner());
        }
    }

    /// Roll out from a start pose to a goal pose (`[x, y, z]` and `[x, y, z, w]`) over
    /// `tau` seconds sampled every `dt`, starting at rest, on one shared phase.
    pub fn rollout(
        &self,
        start_position: &[f64],
        start_orientation: &[f64],
        goal_position: &[f64],
        goal_orientation: &[f64],
        tau: f64,
        dt: f64,
    ) -> Result<CartesianTrajectory, PrimitiveError> {
        check_vector("start position", start_position, 3)?;
        check_vector("goal position", goal_position, 3)?;
        check_timing(tau, dt)?;
        let q0 = quat_from_xyzw(start_orientation)
            .map_err(|e| PrimitiveError::BadRollout(format!("start orientation: {e}")))?;
        let qg = quat_from_xyzw(goal_orientation)
            .map_err(|e| PrimitiveError::BadRollout(format!("goal orientation: {e}")))?;
        let dmp = &self.position;
        let mut out = CartesianTrajectory {
            time: vec![0.0],
            phase: vec![1.0],
            position: vec![[start_position[0], start_position[1], start_position[2]]],
            orientation: vec![quat_to_xyzw(&q0)],
            angular_velocity: vec![[0.0; 3]],
        };
        let mut ys = start_position.to_vec();
        let mut zs = vec![0.0; 3];
        let mut st = OrientationState {
            q: q0,
            eta: Vector3::zeros(),
        };
        let full = LinearStep::new(dmp.params(), tau, dt);
        let (_, rest) = super::canonical::schedule(tau, dt);
        let partial = LinearStep::new(dmp.params(), tau, rest.max(f64::MIN_POSITIVE));
        let mut feats = vec![0.0; dmp.basis.len()];
        for_each_step(&dmp.canonical(), tau, dt, |s: Step| {
            dmp.basis.features(s.x_mid, &mut feats);
            let lin = if s.full { &full } else { &partial };
            dmp.step_all(&mut ys, &mut zs, start_position, goal_position, &feats, lin);
            self.step_orientation(&mut st, &qg, &feats, s.h, tau);
            out.time.push(s.t_end);
            out.phase.push(s.x_end);
            out.position.push([ys[0], ys[1], ys[2]]);
            out.orientation.push(quat_to_xyzw(&st.q));
            let w = st.eta / tau;
            out.angular_velocity.push([w[0], w[1], w[2]]);
        });
        Ok(out)
    }
}
