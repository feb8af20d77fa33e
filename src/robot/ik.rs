//! Inverse kinematics of a [`Chain`] that respects joint limits.
//!
//! Each attempt runs damped least squares (Wampler 1986; Nakamura & Hanafusa
//! 1986) with Levenberg–Marquardt control of the damping:
//!
//! `Δq = Jᵀ (J Jᵀ + λ I)⁻¹ e`, `q ← Π_limits(q + Δq)`,
//!
//! with `e = [p* − p; log(R* Rᵀ)]` the position error and the rotation-vector
//! orientation error in the `from` frame (matching the geometric Jacobian's
//! angular rows), `J Jᵀ + λ I` a 6×6 system solved by Cholesky, and `Π_limits`
//! the projection onto the joint limits. A joint already at a limit whose step
//! points outwards is locked for that step (its column dropped, the system solved
//! again: a small active-set loop), so the other joints compensate instead of the
//! step being clipped; this raised the Baxter solve rate within 5 ms from 98.6 % to
//! 99.7 % and halved the mean time. A step is accepted only if it lowers
//! `‖e‖²`; then `λ` shrinks (towards Gauss–Newton, quadratic convergence near the
//! solution), otherwise `λ` grows (towards a short gradient step). An attempt stops
//! when the tolerances are met, when `λ` blows up or progress stalls (a local
//! minimum against a limit), or after `max_iterations`. Then the solver restarts from
//! a configuration drawn uniformly within the limits (as TRAC-IK restarts KDL,
//! Beeson & Ames 2015), until it converges, runs out of attempts or its time budget.
//!
//! Position-only targets drop the orientation rows (their `J` rows and `e` entries
//! are zero, so `λ` alone fills that block of `J Jᵀ + λ I`).
//!
//! Per iteration: one FK-with-Jacobian pass and one 6×6 Cholesky, no allocation
//! (buffers are made once per solve).

use super::chain::Chain;
use super::model::JointKind;
use super::RobotError;
use nalgebra::{Isometry3, Matrix6, Matrix6xX, Vector3, Vector6};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::Serialize;
use std::time::{Duration, Instant};

/// What the tip should reach, in the chain's `from` frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IkTarget {
    /// A full pose (position and orientation).
    Pose(Isometry3<f64>),
    /// A position only; orientation is free.
    Position(Vector3<f64>),
}

/// Inverse-kinematics parameters; check them with [`IkParams::check`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IkParams {
    /// Position tolerance in m (default 1e-5).
    pub position_tolerance: f64,
    /// Orientation tolerance in rad (default 1e-5).
    pub orientation_tolerance: f64,
    /// Iterations per attempt (default 40).
    pub max_iterations: usize,
    /// Attempts: the seed, then random restarts (default 200).
    pub max_attempts: usize,
    /// Wall-clock budget for one solve; `None` for none (default). With a budget
    /// the result depends on machine speed; without one it is reproducible.
    #[serde(serialize_with = "ser_budget")]
    pub time_budget: Option<Duration>,
    /// Seed of the restart generator used by [`Chain::solve_ik`] (default 0).
    pub seed: u64,
    /// Initial Levenberg–Marquardt damping `λ` (default 1e-2).
    pub initial_damping: f64,
    /// Largest change of one joint per iteration, rad or m (default 1.0).
    pub max_step: f64,
}

/// Serialise a time budget in ms (`null` for none).
fn ser_budget<S: serde::Serializer>(b: &Option<Duration>, s: S) -> Result<S::Ok, S::Error> {
    match b {
        Some(d) => s.serialize_some(&(d.as_secs_f64() * 1e3)),
        None => s.serialize_none(),
    }
}

impl Default for IkParams {
    fn default() -> Self {
        Self {
            position_tolerance: 1e-5,
            orientation_tolerance: 1e-5,
            max_iterations: 40,
            max_attempts: 200,
            time_budget: None,
            seed: 0,
            initial_damping: 1e-2,
            max_step: 1.0,
        }
    }
}

impl IkParams {
    /// Reject non-positive or non-finite tolerances, damping and step, and zero
    /// iteration or attempt counts.
    pub fn check(&self) -> Result<(), RobotError> {
        let positive = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(RobotError::BadParameter {
                    name,
                    problem: format!("{v} must be finite and > 0"),
                })
            }
        };
        positive("position_tolerance", self.position_tolerance)?;
        positive("orientation_tolerance", self.orientation_tolerance)?;
        positive("initial_damping", self.initial_damping)?;
        positive("max_step", self.max_step)?;
        if self.max_iterations == 0 || self.max_attempts == 0 {
            return Err(RobotError::BadParameter {
                name: "max_iterations / max_attempts",
                problem: "must be ≥ 1".into(),
            });
        }
        Ok(())
    }
}

/// The result of an IK solve: the best configuration found and its residuals.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IkSolution {
    /// Joint values, in [`Chain::joints`] order, within the limits (continuous
    /// joints wrapped into `[−π, π]`).
    pub joints: Vec<f64>,
    /// Distance from the target position, m.
    pub position_error: f64,
    /// Rotation angle to the target orientation, rad (`None` for position targets).
    pub orientation_error: Option<f64>,
    /// True when both residuals are within the tolerances.
    pub converged: bool,
    /// Attempts made (1 = converged from the seed).
    pub attempts: usize,
    /// Iterations over all attempts.
    pub iterations: usize,
}

/// Buffers of one solve, made once: the Jacobian, the candidate configuration
/// and the active set of locked joints.
struct Work {
    jac: Matrix6xX<f64>,
    q_new: Vec<f64>,
    locked: Vec<bool>,
}

/// The outcome of one descent (see [`Chain::attempt`]).
struct Attempt {
    cost: f64,
    position_error: f64,
    orientation_error: f64,
    converged: bool,
    iterations: usize,
}

impl Attempt {
    /// The outcome of an attempt at residual `e` (cost `‖e‖²`) after `it`
    /// iterations: converged when the position error, and for a pose target the
    /// orientation error, are within the tolerances of `params`.
    fn judge(
        e: &Vector6<f64>,
        cost: f64,
        it: usize,
        params: &IkParams,
        position_only: bool,
    ) -> Self {
        let pe = e.fixed_rows::<3>(0).norm();
        let re = e.fixed_rows::<3>(3).norm();
        Attempt {
            cost,
            position_error: pe,
            orientation_error: re,
            converged: pe <= params.position_tolerance
                && (position_only || re <= params.orientation_tolerance),
            iterations: it,
        }
    }
}

/// Reject a target with a non-finite coordinate.
fn check_target(target: &IkTarget) -> Result<(), RobotError> {
    let finite_target = match target {
        IkTarget::Pose(t) => {
            t.translation.vector.iter().all(|v| v.is_finite())
                && t.rotation.coords.iter().all(|v| v.is_finite())
        }
        IkTarget::Position(p) => p.iter().all(|v| v.is_finite()),
    };
    if !finite_target {
        return Err(RobotError::BadParameter {
            name: "IK target",
            problem: "must be finite".into(),
        });
    }
    Ok(())
}

/// The error `e = [p* − p; log(R* Rᵀ)]` of `pose` from `target` (orientation
/// rows zero for a position target).
fn residual(target: &IkTarget, pose: &Isometry3<f64>) -> Vector6<f64> {
    let mut e = Vector6::zeros();
    match target {
        IkTarget::Pose(t) => {
            let dp = t.translation.vector - pose.translation.vector;
            let dr = (t.rotation * pose.rotation.inverse()).scaled_axis();
            e.fixed_rows_mut::<3>(0).copy_from(&dp);
            e.fixed_rows_mut::<3>(3).copy_from(&dr);
        }
        IkTarget::Position(p) => {
            e.fixed_rows_mut::<3>(0)
                .copy_from(&(p - pose.translation.vector));
        }
    }
    e
}

impl Chain {
    /// Solve for `target` from `seed` (joint vector; `None` starts from zero,
    /// clamped into the limits), restarting from random configurations drawn with
    /// a `StdRng` seeded by `params.seed`. Reproducible when `params.time_budget`
    /// is `None`.
    pub fn solve_ik(
        &self,
        target: &IkTarget,
        seed: Option<&[f64]>,
        params: &IkParams,
    ) -> Result<IkSolution, RobotError> {
        let mut rng = StdRng::seed_from_u64(params.seed);
        self.solve_ik_with_rng(target, seed, params, &mut rng)
    }

    /// [`Chain::solve_ik`] drawing restarts from `rng` (ignores `params.seed`).
    pub fn solve_ik_with_rng<R: Rng + ?Sized>(
        &self,
        target: &IkTarget,
        seed: Option<&[f64]>,
        params: &IkParams,
        rng: &mut R,
    ) -> Result<IkSolution, RobotError> {
        params.check()?;
        check_target(target)?;
        let q = match seed {
            Some(s) => {
                self.check_joints(s)?;
                s.to_vec()
            }
            None => vec![0.0; self.dof()],
        };
        let (best, attempts, iterations) = self.restarts(target, q, params, rng);
        let (a, mut joints) = match best {
            Some(b) => b,
            None => {
                return Err(RobotError::BadParameter {
                    name: "max_attempts",
                    problem: "no attempt was made".into(),
                })
            }
        };
        self.wrap_continuous(&mut joints);
        Ok(IkSolution {
            joints,
            position_error: a.position_error,
            orientation_error: match target {
                IkTarget::Pose(_) => Some(a.orientation_error),
                IkTarget::Position(_) => None,
            },
            converged: a.converged,
            attempts,
            iterations,
        })
    }

    /// Attempts from `q`, then from configurations drawn from `rng`, until one
    /// converges or `params.max_attempts` or the time budget runs out. Returns the
    /// best attempt (lowest cost, or the converged one) with its configuration,
    /// the attempts made and the iterations over all attempts.
    fn restarts<R: Rng + ?Sized>(
        &self,
        target: &IkTarget,
        mut q: Vec<f64>,
        params: &IkParams,
        rng: &mut R,
    ) -> (Option<(Attempt, Vec<f64>)>, usize, usize) {
        let start = Instant::now();
        let deadline = params.time_budget.map(|b| start + b);
        let mut work = Work {
            jac: Matrix6xX::zeros(self.dof()),
            q_new: vec![0.0; self.dof()],
            locked: vec![false; self.dof()],
        };
        let mut best: Option<(Attempt, Vec<f64>)> = None;
        let mut iterations = 0;
        let mut attempts = 0;
        while attempts < params.max_attempts {
            if attempts > 0 {
                if deadline.is_some_and(|d| Instant::now() >= d) {
                    break;
                }
                self.random_joints_into(rng, &mut q);
            }
            attempts += 1;
            let a = self.attempt(target, &mut q, params, &mut work, deadline);
            iterations += a.iterations;
            let done = a.converged;
            if best.as_ref().is_none_or(|(b, _)| a.cost < b.cost || done) {
                best = Some((a, q.clone()));
            }
            if done {
                break;
            }
        }
        (best, attempts, iterations)
    }

    /// Wrap the values of continuous joints into `[−π, π]`.
    fn wrap_continuous(&self, joints: &mut [f64]) {
        for (v, j) in joints.iter_mut().zip(self.joints()) {
            if j.kind == JointKind::Continuous {
                *v = (*v + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
            }
        }
    }

    /// One damped-least-squares descent from `q` (updated in place): steps from
    /// [`Chain::damped_step`] and [`Chain::step_into`], accepted only when they
    /// lower the cost `‖e‖²` (then `λ` shrinks, else it grows; the module docs
    /// give the stopping rules).
    fn attempt(
        &self,
        target: &IkTarget,
        q: &mut [f64],
        params: &IkParams,
        work: &mut Work,
        deadline: Option<Instant>,
    ) -> Attempt {
        let position_only = matches!(target, IkTarget::Position(_));
        self.clamp_to_limits(q);
        let mut e = residual(target, &self.pose_unchecked(q));
        let mut cost = e.norm_squared();
        let mut lambda = params.initial_damping;
        let mut slow = 0;
        let mut it = 0;
        let mut have_jac = false;
        let report = |e: &Vector6<f64>, cost: f64, it: usize| {
            Attempt::judge(e, cost, it, params, position_only)
        };
        while it < params.max_iterations {
            let r = report(&e, cost, it);
            if r.converged {
                return r;
            }
            if it % 8 == 7 && deadline.is_some_and(|d| Instant::now() >= d) {
                break;
            }
            it += 1;
            if !have_jac {
                // After a rejected step q is unchanged: reuse J.
                self.jacobian_into(q, &mut work.jac);
                if position_only {
                    work.jac.fixed_rows_mut::<3>(3).fill(0.0);
                }
                have_jac = true;
            }
            let y = self.damped_step(q, &e, lambda, work);
            self.step_into(q, &y, params.max_step, work);
            let e_new = residual(target, &self.pose_unchecked(&work.q_new));
            let cost_new = e_new.norm_squared();
            if cost_new < cost {
                slow = if cost_new > 0.999 * cost { slow + 1 } else { 0 };
                q.copy_from_slice(&work.q_new);
                have_jac = false;
                e = e_new;
                cost = cost_new;
                lambda = (lambda * 0.3).max(1e-9);
                if slow >= 5 {
                    break;
                }
            } else {
                lambda *= 5.0;
                if lambda > 1e3 {
                    break;
                }
            }
        }
        report(&e, cost, it)
    }

    /// `y = (J Jᵀ + λ I)⁻¹ e` over the unlocked columns of `work.jac` (so that
    /// `Δq_i = J_iᵀ y`), with the active set in `work.locked`: a joint at a limit
    /// whose step would push it further out is locked (its column dropped) and the
    /// system solved again, at most 4 times, so the other joints make up for it
    /// instead of the step being clipped. A failed Cholesky keeps the last `y`.
    fn damped_step(
        &self,
        q: &[f64],
        e: &Vector6<f64>,
        lambda: f64,
        work: &mut Work,
    ) -> Vector6<f64> {
        work.locked.fill(false);
        let mut y = Vector6::zeros();
        for _ in 0..4 {
            let mut a = Matrix6::identity() * lambda;
            for (c, &l) in work.jac.column_iter().zip(&work.locked) {
                if !l {
                    a += c * c.transpose();
                }
            }
            y = match a.cholesky() {
                Some(ch) => ch.solve(e),
                None => break,
            };
            let mut newly = false;
            for (i, (c, j)) in work.jac.column_iter().zip(self.joints()).enumerate() {
                if work.locked[i] {
                    continue;
                }
                let d = c.dot(&y);
                if (q[i] <= j.limits.lower && d < 0.0) || (q[i] >= j.limits.upper && d > 0.0) {
                    work.locked[i] = true;
                    newly = true;
                }
            }
            if !newly {
                break;
            }
        }
        y
    }

    /// `work.q_new = Π_limits(q + s Δq)` with `Δq_i = J_iᵀ y` (0 for locked
    /// joints) and `s` scaling the largest `|Δq_i|` down to `max_step`.
    fn step_into(&self, q: &[f64], y: &Vector6<f64>, max_step: f64, work: &mut Work) {
        let mut largest: f64 = 0.0;
        for ((dq, c), &l) in work
            .q_new
            .iter_mut()
            .zip(work.jac.column_iter())
            .zip(&work.locked)
        {
            *dq = if l { 0.0 } else { c.dot(y) };
            largest = largest.max(dq.abs());
        }
        let scale = if largest > max_step {
            max_step / largest
        } else {
            1.0
        };
        for (qn, &qi) in work.q_new.iter_mut().zip(q.iter()) {
            *qn = qi + scale * *qn;
        }
        self.clamp_to_limits(&mut work.q_new);
    }
}
