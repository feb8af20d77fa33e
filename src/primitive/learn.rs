//! Learning DMPs from one or several demonstrations of the same segment type.
//!
//! For every sample of every demonstration the forcing target is (Ijspeert 2013
//! eq. 2.12, with `τ` the demonstration's own duration):
//!
//! ```text
//! f_target(t) = τ² ÿ − α_z (β_z (g − y) − τ ẏ),     x(t) = exp(−α_x (t − t_0) / τ)
//! ```
//!
//! Derivatives are second-order finite differences on the (possibly non-uniform)
//! time stamps. **Several demonstrations** are time-normalised through the phase:
//! each one maps to `x ∈ [exp(−α_x), 1]` whatever its duration, its targets are
//! divided by its own amplitude `g_k − y_{0,k}` (for goal-scaled degrees of
//! freedom), and all `(x, target)` pairs enter one regression in which each
//! demonstration carries the same total weight (`1/n_k` per sample). For ridge
//! regression this is exactly the least-squares fit to the average forcing profile;
//! for LWR it is the weighted average of the per-demonstration local fits.
//!
//! The spread of the demonstrations (mean and standard deviation of start, goal and
//! duration) is kept in [`SegmentStats`], so that a primitive knows its typical
//! start, goal and duration.

use super::basis::GaussianBasis;
use super::dmp::Dmp;
use super::{DemoError, DmpValidParams, FitMethod, PrimitiveError};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// One demonstration of a joint-space movement: time stamps and row-major positions.
#[derive(Debug, Clone, PartialEq)]
pub struct Demo {
    /// Time stamps in seconds, strictly increasing, at least 3 of them.
    pub time: Vec<f64>,
    /// Number of degrees of freedom `D`.
    pub dim: usize,
    /// Row-major positions, `positions[t * D + d]`.
    pub positions: Vec<f64>,
}

impl Demo {
    /// Build a demonstration, checking shapes, finiteness and the time axis.
    pub fn new(time: Vec<f64>, dim: usize, positions: Vec<f64>) -> Result<Self, DemoError> {
        if dim == 0 {
            return Err(DemoError::NoDof);
        }
        if positions.len() != time.len() * dim {
            return Err(DemoError::Shape {
                values: positions.len(),
                samples: time.len(),
                dim,
            });
        }
        check_time(&time)?;
        if positions.iter().any(|v| !v.is_finite()) {
            return Err(DemoError::NonFinitePosition);
        }
        Ok(Self {
            time,
            dim,
            positions,
        })
    }

    /// Channel `d` as a vector.
    pub fn channel(&self, d: usize) -> Vec<f64> {
        (0..self.time.len())
            .map(|t| self.positions[t * self.dim + d])
            .collect()
    }

    /// Duration `t_last − t_first` in seconds.
    pub fn duration(&self) -> f64 {
        duration(&self.time)
    }
}

/// Duration of a non-empty time axis.
pub(crate) fn duration(time: &[f64]) -> f64 {
    match (time.first(), time.last()) {
        (Some(a), Some(b)) => b - a,
        _ => 0.0,
    }
}

/// A time axis usable for learning: ≥ 3 finite, strictly increasing stamps.
pub(crate) fn check_time(time: &[f64]) -> Result<(), DemoError> {
    if time.len() < 3 {
        return Err(DemoError::TooFewSamples(time.len()));
    }
    if time.iter().any(|t| !t.is_finite()) {
        return Err(DemoError::NonFiniteTime);
    }
    if let Some(w) = time.windows(2).find(|w| w[1] <= w[0]) {
        return Err(DemoError::TimeOrder {
            prev: w[0],
            next: w[1],
        });
    }
    Ok(())
}

/// First and second derivatives of `y(t)` by three-point finite differences on a
/// non-uniform grid (second order inside, one-sided second order at the ends).
/// Needs at least 3 samples.
pub fn derivatives(t: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = t.len();
    let mut dy = vec![0.0; n];
    let mut ddy = vec![0.0; n];
    if n < 3 {
        return (dy, ddy);
    }
    // Derivatives at t[c] of the parabola through samples i-1, i, i+1 (centre i).
    let parabola = |i: usize, at: usize| -> (f64, f64) {
        let (t0, t1, t2) = (t[i - 1], t[i], t[i + 1]);
        let (y0, y1, y2) = (y[i - 1], y[i], y[i + 1]);
        let x = t[at];
        // Lagrange basis derivatives.
        let d0 = (2.0 * x - t1 - t2) / ((t0 - t1) * (t0 - t2));
        let d1 = (2.0 * x - t0 - t2) / ((t1 - t0) * (t1 - t2));
        let d2 = (2.0 * x - t0 - t1) / ((t2 - t0) * (t2 - t1));
        let dd = 2.0
            * (y0 / ((t0 - t1) * (t0 - t2))
                + y1 / ((t1 - t0) * (t1 - t2))
                + y2 / ((t2 - t0) * (t2 - t1)));
        (d0 * y0 + d1 * y1 + d2 * y2, dd)
    };
    for i in 1..n - 1 {
        (dy[i], ddy[i]) = parabola(i, i);
    }
    (dy[0], ddy[0]) = parabola(1, 0);
    (dy[n - 1], ddy[n - 1]) = parabola(n - 2, n - 1);
    (dy, ddy)
}

/// Accumulates `(phase, targets, weight)` samples and solves for the forcing
/// weights of `dim` degrees of freedom at once (the features do not depend on the
/// degree of freedom, so one Gram matrix serves all of them).
pub(crate) struct WeightFit<'a> {
    basis: &'a GaussianBasis,
    method: FitMethod,
    dim: usize,
    feats: Vec<f64>,
    /// Ridge: Gram matrix `Σ c φ φᵀ` (N×N); LWR: unused.
    gram: DMatrix<f64>,
    /// Ridge: `Σ c φ targetᵀ` (N×D); LWR: numerators `Σ c ψ_i x target` (N×D).
    rhs: DMatrix<f64>,
    /// LWR denominators `Σ c ψ_i x²`.
    den: Vec<f64>,
}

impl<'a> WeightFit<'a> {
    pub(crate) fn new(basis: &'a GaussianBasis, method: FitMethod, dim: usize) -> Self {
        let n = basis.len();
        Self {
            basis,
            method,
            dim,
            feats: vec![0.0; n],
            gram: DMatrix::zeros(n, n),
            rhs: DMatrix::zeros(n, dim),
            den: vec![0.0; n],
        }
    }

    /// Add one sample: phase `x`, one target per degree of freedom, weight `c`.
    pub(crate) fn add(&mut self, x: f64, targets: &[f64], c: f64) {
        let n = self.basis.len();
        match self.method {
            FitMethod::Ridge { .. } => {
                self.basis.features(x, &mut self.feats);
                for i in 0..n {
                    let fi = c * self.feats[i];
                    if fi == 0.0 {
                        continue;
                    }
                    for j in i..n {
                        self.gram[(i, j)] += fi * self.feats[j];
                    }
                    for (d, t) in targets.iter().enumerate() {
                        self.rhs[(i, d)] += fi * t;
                    }
                }
            }
            FitMethod::Lwr => {
                self.basis.activations(x, &mut self.feats);
                for i in 0..n {
                    let p = c * self.feats[i];
                    self.den[i] += p * x * x;
                    for (d, t) in targets.iter().enumerate() {
                        self.rhs[(i, d)] += p * x * t;
                    }
                }
            }
        }
    }

    /// Solve for `weights[d][i]`.
    pub(crate) fn solve(mut self) -> Result<Vec<Vec<f64>>, PrimitiveError> {
        let n = self.basis.len();
        let sol = match self.method {
            FitMethod::Ridge { lambda } => {
                for i in 0..n {
                    for j in 0..i {
                        self.gram[(i, j)] = self.gram[(j, i)];
                    }
                }
                let mean_diag = self.gram.trace() / n as f64;
                let reg = lambda * if mean_diag > 0.0 { mean_diag } else { 1.0 };
                for i in 0..n {
                    self.gram[(i, i)] += reg;
                }
                let chol = self
                    .gram
                    .cholesky()
                    .ok_or_else(|| PrimitiveError::BadParameter {
                        name: "lambda",
                        problem: "the regularised Gram matrix is not positive definite".into(),
                    })?;
                chol.solve(&self.rhs)
            }
            FitMethod::Lwr => {
                let mut w = self.rhs;
                for i in 0..n {
                    let den = self.den[i];
                    for d in 0..self.dim {
                        w[(i, d)] = if den > 1e-300 { w[(i, d)] / den } else { 0.0 };
                    }
                }
                w
            }
        };
        if sol.iter().any(|v| !v.is_finite()) {
            return Err(PrimitiveError::BadParameter {
                name: "fit",
                problem: "the weight fit produced non-finite values".into(),
            });
        }
        Ok((0..self.dim)
            .map(|d| (0..n).map(|i| sol[(i, d)]).collect())
            .collect())
    }
}

/// Per degree of freedom: scale the forcing term by `g − y_0` only if every
/// demonstration moves from start to goal by at least 5 % of its own range.
pub(crate) fn decide_goal_scaling(demos: &[Demo]) -> Vec<bool> {
    let dim = demos.first().map(|d| d.dim).unwrap_or(0);
    (0..dim)
        .map(|d| {
            demos.iter().all(|demo| {
                let c = demo.channel(d);
                let (lo, hi) = c
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                        (l.min(*v), h.max(*v))
                    });
                let amp = (c[c.len() - 1] - c[0]).abs();
                amp > 1e-12 && amp >= 0.05 * (hi - lo)
            })
        })
        .collect()
}

/// Mean and sample standard deviation (0 for a single value) of each column.
pub(crate) fn mean_std(rows: &[Vec<f64>]) -> (Vec<f64>, Vec<f64>) {
    let n = rows.len();
    let d = rows.first().map(|r| r.len()).unwrap_or(0);
    let mut mean = vec![0.0; d];
    for r in rows {
        for (m, v) in mean.iter_mut().zip(r) {
            *m += v / n as f64;
        }
    }
    let mut std = vec![0.0; d];
    if n > 1 {
        for r in rows {
            for ((s, m), v) in std.iter_mut().zip(&mean).zip(r) {
                *s += (v - m) * (v - m) / (n - 1) as f64;
            }
        }
        for s in std.iter_mut() {
            *s = s.sqrt();
        }
    }
    (mean, std)
}

/// Fit a joint-space DMP to one or several demonstrations of the same movement
/// (see the module documentation for the time normalisation). The DMP's default
/// start, goal and duration are the demonstrations' means.
pub fn fit_dmp(demos: &[Demo], params: &DmpValidParams) -> Result<Dmp, PrimitiveError> {
    let first = demos.first().ok_or(PrimitiveError::NoDemo)?;
    let dim = first.dim;
    for (index, demo) in demos.iter().enumerate() {
        let bad = |problem: String| PrimitiveError::BadDemo { index, problem };
        if demo.dim != dim {
            return Err(bad(format!(
                "{} degrees of freedom, demonstration 0 has {dim}",
                demo.dim
            )));
        }
        check_time(&demo.time).map_err(|source| PrimitiveError::Demo { index, source })?;
        if demo.positions.len() != demo.time.len() * dim {
            return Err(bad("positions do not match the time axis".into()));
        }
    }
    let basis = GaussianBasis::new(params.n_basis(), params.alpha_x());
    let goal_scaled = decide_goal_scaling(demos);
    let mut fit = WeightFit::new(&basis, params.fit(), dim);
    let (az, bz) = (params.alpha_z(), params.beta_z());
    let mut starts = Vec::new();
    let mut goals = Vec::new();
    let mut taus = Vec::new();
    for demo in demos {
        let n = demo.time.len();
        let tau = demo.duration();
        let t0 = demo.time[0];
        let mut targets = vec![vec![0.0; dim]; n];
        let start: Vec<f64> = demo.positions[..dim].to_vec();
        let goal: Vec<f64> = demo.positions[(n - 1) * dim..].to_vec();
        for d in 0..dim {
            let y = demo.channel(d);
            let (dy, ddy) = derivatives(&demo.time, &y);
            let amp = if goal_scaled[d] {
                goal[d] - start[d]
            } else {
                1.0
            };
            for t in 0..n {
                let f = tau * tau * ddy[t] - az * (bz * (goal[d] - y[t]) - tau * dy[t]);
                targets[t][d] = f / amp;
            }
        }
        let c = 1.0 / n as f64;
        for (t, target) in targets.iter().enumerate() {
            let x = (-params.alpha_x() * (demo.time[t] - t0) / tau).exp();
            fit.add(x, target, c);
        }
        starts.push(start);
        goals.push(goal);
        taus.push(vec![tau]);
    }
    let weights = fit.solve()?;
    let (start, _) = mean_std(&starts);
    let (goal, _) = mean_std(&goals);
    let (tau, _) = mean_std(&taus);
    Ok(Dmp {
        params: params.clone(),
        basis,
        weights,
        goal_scaled,
        start,
        goal,
        tau: tau[0],
    })
}

/// The spread of the demonstrations a primitive was learned from, per output
/// column (joint columns, then `x, y, z, qx, qy, qz, qw` for a Cartesian part).
///
/// Standard deviations are sample standard deviations (0 for one demonstration).
/// For quaternion columns the mean is the sign-aligned, renormalised average (a
/// unit quaternion; the chordal mean) and the standard deviations are those of the
/// sign-aligned components.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentStats {
    /// Number of demonstrations (segments) learned from.
    pub count: usize,
    /// Mean start per column.
    pub start_mean: Vec<f64>,
    /// Standard deviation of the start per column.
    pub start_std: Vec<f64>,
    /// Mean goal per column.
    pub goal_mean: Vec<f64>,
    /// Standard deviation of the goal per column.
    pub goal_std: Vec<f64>,
    /// Mean duration in seconds.
    pub duration_mean: f64,
    /// Standard deviation of the duration in seconds.
    pub duration_std: f64,
}

impl SegmentStats {
    /// Statistics of `starts`, `goals` (one row per demonstration) and `durations`;
    /// columns `quat..quat+4` (if any) hold `[x, y, z, w]` quaternions.
    pub fn from_samples(
        starts: &[Vec<f64>],
        goals: &[Vec<f64>],
        durations: &[f64],
        quat: Option<usize>,
    ) -> Self {
        let stats = |rows: &[Vec<f64>]| {
            let mut rows = rows.to_vec();
            if let Some(q) = quat {
                align_quaternion_signs(&mut rows, q);
            }
            let (mut mean, std) = mean_std(&rows);
            if let Some(q) = quat {
                let norm = mean[q..q + 4].iter().map(|v| v * v).sum::<f64>().sqrt();
                if norm > 0.0 {
                    for v in &mut mean[q..q + 4] {
                        *v /= norm;
                    }
                }
            }
            (mean, std)
        };
        let (start_mean, start_std) = stats(starts);
        let (goal_mean, goal_std) = stats(goals);
        let d: Vec<Vec<f64>> = durations.iter().map(|v| vec![*v]).collect();
        let (dm, ds) = mean_std(&d);
        Self {
            count: durations.len(),
            start_mean,
            start_std,
            goal_mean,
            goal_std,
            duration_mean: dm.first().copied().unwrap_or(0.0),
            duration_std: ds.first().copied().unwrap_or(0.0),
        }
    }
}

/// Flip quaternions (columns `q..q+4` of each row) onto the hemisphere of the first.
fn align_quaternion_signs(rows: &mut [Vec<f64>], q: usize) {
    let Some(reference) = rows.first().map(|r| r[q..q + 4].to_vec()) else {
        return;
    };
    for r in rows.iter_mut() {
        let dot: f64 = r[q..q + 4].iter().zip(&reference).map(|(a, b)| a * b).sum();
        if dot < 0.0 {
            for v in &mut r[q..q + 4] {
                *v = -*v;
            }
        }
    }
}
