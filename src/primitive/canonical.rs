//! The canonical system `τẋ = −α_x x`, `x(0) = 1` (Ijspeert 2013 eq. 2.2).
//!
//! The phase `x` replaces time in the forcing term, so that slowing a movement down
//! (a larger `τ`) stretches the whole movement uniformly. The system is integrated
//! exactly: `x(t + h) = x(t)·exp(−α_x h / τ)`.

use serde::{Deserialize, Serialize};

/// The exponentially decaying phase of a discrete DMP.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CanonicalSystem {
    /// Decay gain `α_x` (> 0).
    pub alpha_x: f64,
}

impl CanonicalSystem {
    /// A canonical system with gain `alpha_x`.
    pub fn new(alpha_x: f64) -> Self {
        Self { alpha_x }
    }

    /// Phase at time `t` of a movement of duration `tau`: `exp(−α_x t / τ)`.
    pub fn phase(&self, t: f64, tau: f64) -> f64 {
        (-self.alpha_x * t / tau).exp()
    }

    /// Exact one-step factor: `x(t + h) = decay(h, τ)·x(t)`.
    pub fn decay(&self, h: f64, tau: f64) -> f64 {
        (-self.alpha_x * h / tau).exp()
    }

    /// Time at which the phase reaches `x` (inverse of [`phase`](Self::phase)).
    pub fn time_of_phase(&self, x: f64, tau: f64) -> f64 {
        -x.ln() * tau / self.alpha_x
    }
}

/// One integration step of a rollout, as scheduled by [`for_each_step`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Step {
    /// Step length in seconds.
    pub h: f64,
    /// True for a step of the nominal `dt`, false for the final shorter one.
    pub full: bool,
    /// Time at the end of the step.
    pub t_end: f64,
    /// Phase at the middle of the step (where the forcing term is evaluated).
    pub x_mid: f64,
    /// Phase at the end of the step.
    pub x_end: f64,
}

/// Number of full steps of `dt` in `tau` and the length of the final partial step
/// (0 when `dt` divides `tau` up to rounding).
pub(crate) fn schedule(tau: f64, dt: f64) -> (usize, f64) {
    let ratio = tau / dt;
    let n = (ratio + 1e-9).floor();
    let rest = tau - n * dt;
    let rest = if rest > 1e-9 * dt { rest } else { 0.0 };
    (n as usize, rest)
}

/// Walk the canonical system from `t = 0` to `t = τ` in steps of `dt` (the last one
/// shortened so that the rollout ends exactly at `τ`), calling `f` once per step.
pub(crate) fn for_each_step(canon: &CanonicalSystem, tau: f64, dt: f64, mut f: impl FnMut(Step)) {
    let (n, rest) = schedule(tau, dt);
    let half_full = canon.decay(0.5 * dt, tau);
    let mut x = 1.0;
    for k in 0..n {
        let x_mid = x * half_full;
        x = x_mid * half_full;
        f(Step {
            h: dt,
            full: true,
            t_end: (k + 1) as f64 * dt,
            x_mid,
            x_end: x,
        });
    }
    if rest > 0.0 {
        let half = canon.decay(0.5 * rest, tau);
        let x_mid = x * half;
        f(Step {
            h: rest,
            full: false,
            t_end: tau,
            x_mid,
            x_end: x_mid * half,
        });
    }
}
