//! The IMP monitor's threshold curve over the time since a skill started:
//! `θ(t) = μ(t) − c·σ(t)`, with μ and σ the mean and standard deviation of the
//! cumulative log-likelihood `L_t` of nominal runs at step t (Wu, Rojas et al.,
//! IMP monitoring; the runs are held-out folds, see [`super::monitor`]).
//!
//! **Runs longer than every nominal run.** μ and σ are only estimated at steps
//! where at least [`MIN_RUNS`] nominal curves exist. Beyond the last such step
//! `T`, μ continues linearly with the nominal runs' mean per-sample
//! log-likelihood over their second half, and σ grows like a random walk,
//! `σ(t) = σ(T)·sqrt(t/T)`: the cumulative sum of roughly independent per-sample
//! terms. A run that stays nominal past the longest demonstration therefore keeps
//! a threshold that moves with it instead of a frozen one.

use serde::{Deserialize, Serialize};

/// Fewest nominal curves a step needs to get its own μ and σ.
pub const MIN_RUNS: usize = 3;

/// Mean and standard deviation of nominal cumulative log-likelihoods per step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ThresholdCurve {
    /// μ(t), t = 0..T.
    pub mean: Vec<f64>,
    /// σ(t).
    pub std: Vec<f64>,
    /// Mean per-step log-likelihood used past T.
    pub rate: f64,
    /// Number of nominal curves.
    pub runs: usize,
}

impl ThresholdCurve {
    /// Estimate from nominal curves (each `L_0, L_1, …`).
    pub fn fit(curves: &[Vec<f64>]) -> Result<Self, String> {
        if curves.len() < MIN_RUNS {
            return Err(format!(
                "{} nominal runs; at least {MIN_RUNS} are needed for a threshold",
                curves.len()
            ));
        }
        if curves.iter().any(|c| c.iter().any(|v| !v.is_finite())) {
            return Err("a nominal run has a non-finite log-likelihood".into());
        }
        let max_len = curves.iter().map(Vec::len).max().unwrap_or(0);
        let (mut mean, mut std) = (Vec::new(), Vec::new());
        for t in 0..max_len {
            let vals: Vec<f64> = curves.iter().filter_map(|c| c.get(t).copied()).collect();
            if vals.len() < MIN_RUNS {
                break;
            }
            let n = vals.len() as f64;
            let m = vals.iter().sum::<f64>() / n;
            let v = vals.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
            mean.push(m);
            std.push(v.sqrt());
        }
        if mean.is_empty() {
            return Err("nominal runs are too short to estimate a threshold".into());
        }
        // Mean per-step increment over the second half of each curve.
        let mut inc = Vec::new();
        for c in curves {
            let h = c.len() / 2;
            if c.len() >= 2 && c.len() - 1 > h {
                inc.push((c[c.len() - 1] - c[h]) / (c.len() - 1 - h) as f64);
            }
        }
        let rate = if inc.is_empty() {
            0.0
        } else {
            inc.iter().sum::<f64>() / inc.len() as f64
        };
        Ok(Self {
            mean,
            std,
            rate,
            runs: curves.len(),
        })
    }

    /// (μ(t), σ(t)), extrapolated past the last estimated step (module docs).
    pub fn at(&self, t: usize) -> (f64, f64) {
        let last = self.mean.len() - 1;
        if t <= last {
            (self.mean[t], self.std[t])
        } else {
            let extra = (t - last) as f64;
            let grow = ((t + 1) as f64 / (last + 1) as f64).sqrt();
            (self.mean[last] + self.rate * extra, self.std[last] * grow)
        }
    }

    /// θ(t) = μ(t) − c·σ(t).
    pub fn threshold(&self, t: usize, c: f64) -> f64 {
        let (m, s) = self.at(t);
        m - c * s
    }
}
