//! The latent-state variant of the IMP monitor (Wu, Rojas et al., "A latent
//! state-based multimodal execution monitor with anomaly detection and
//! classification for robot introspection", Applied Sciences 9(6), 2019): the
//! threshold depends on the most likely hidden state of the skill model instead
//! of the time since the skill started.
//!
//! **Score.** Per modelled step t the forward filter gives the increment
//! `log c_t = log p(y_t | y_{1:t−1})` and the filtered MAP state
//! `ẑ_t = argmax_k p(z_t = k | y_{1:t})`. A single increment is too noisy to test
//! at every sample (at 20 Hz a per-sample 3σ test fires about once a minute on
//! Gaussian noise alone), so the score is the mean of the last `W` increments,
//! `s_t = (1/W) Σ_{u=t−W+1..t} log c_u` (fewer at the start of a skill).
//!
//! **Threshold.** For every state k, μ_k and σ_k are the mean and standard
//! deviation of `s_t` over the nominal steps with `ẑ_t = k`, and an execution is
//! anomalous when `s_t < μ_{ẑ_t} − c·σ_{ẑ_t}`. States visited fewer than
//! [`MIN_STATE_STEPS`] times use the statistics pooled over all states.
//!
//! **Calibration on runs the model has not seen.** The state identities belong to
//! the deployed model (fitted on all executions), so its per-state statistics
//! are in-sample and optimistic. The cross-validation folds measure that
//! optimism: for each fold model, the pooled mean and standard deviation of `s_t`
//! on its training executions and on its held-out executions. The deployed
//! statistics are corrected by the mean optimism, `μ_k − Δ` with
//! `Δ = mean_f(μ_in,f − μ_out,f)`, and the mean spread ratio,
//! `σ_k·ρ` with `ρ = mean_f(σ_out,f / σ_in,f)` — the usual optimism correction of
//! in-sample error estimates (Efron 1983), applied to the monitor's score.

use super::filter::ForwardFilter;
use super::threshold::{band_multiplier, Band};
use super::{IntrospectError, ThresholdError};
use crate::hmm::{Design, HdpVarHmm};
use serde::{Deserialize, Serialize};

/// Fewest steps a state needs to get its own μ_k and σ_k.
pub const MIN_STATE_STEPS: usize = 20;

/// Per modelled step: the filtered MAP state and the windowed mean increment.
pub fn latent_trace(
    model: &HdpVarHmm,
    design: &Design,
    d: usize,
    window: usize,
) -> Result<Vec<(usize, f64)>, IntrospectError> {
    let mut f = ForwardFilter::new(model)?;
    let w = window.max(1);
    let mut ring = vec![0.0; w];
    let mut out = Vec::with_capacity(design.n);
    for lag in (1..=design.ar_order).rev() {
        let x0 = design.x(0);
        f.push(&x0[(lag - 1) * d..lag * d]);
    }
    for t in 0..design.n {
        if let Some(inc) = f.push(design.y(t)) {
            let k = f.steps() - 1;
            ring[k % w] = inc;
            let n = (k + 1).min(w);
            let s = ring[..n].iter().sum::<f64>() / n as f64;
            out.push((f.current_state().unwrap_or(0), s));
        }
    }
    Ok(out)
}

/// Running mean and variance (sums) of a score.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Moments {
    /// Number of values.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (0 for n < 2).
    pub std: f64,
}

impl Moments {
    /// Moments of `values`.
    pub fn of(values: impl Iterator<Item = f64>) -> Self {
        let v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
        let n = v.len();
        if n == 0 {
            return Self::default();
        }
        let mean = v.iter().sum::<f64>() / n as f64;
        let std = if n > 1 {
            (v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        Self { n, mean, std }
    }
}

/// Pooled moments of the scores of several traces.
pub fn pooled(traces: &[Vec<(usize, f64)>]) -> Moments {
    Moments::of(traces.iter().flatten().map(|&(_, s)| s))
}

/// Per-state thresholds of the latent-state monitor (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LatentThreshold {
    /// Window W of the score (modelled steps).
    pub window: usize,
    /// In-sample moments of the score per state of the deployed model.
    pub states: Vec<Moments>,
    /// In-sample moments pooled over states (fallback for rare states).
    pub pooled: Moments,
    /// Optimism correction Δ subtracted from every mean.
    pub shift: f64,
    /// Spread ratio ρ multiplying every standard deviation.
    pub scale: f64,
    /// Folds the correction was measured on.
    pub folds: usize,
}

impl LatentThreshold {
    /// Fit from the deployed model's traces of its training executions and, per
    /// fold, the (in-sample, held-out) pooled moments of the fold model.
    pub fn fit(
        deployed: &[Vec<(usize, f64)>],
        num_states: usize,
        window: usize,
        folds: &[(Moments, Moments)],
    ) -> Result<Self, ThresholdError> {
        let states = (0..num_states)
            .map(|k| {
                Moments::of(
                    deployed
                        .iter()
                        .flatten()
                        .filter(|(z, _)| *z == k)
                        .map(|&(_, s)| s),
                )
            })
            .collect();
        let pooled = pooled(deployed);
        if pooled.n < 2 {
            return Err(ThresholdError::TooFewSteps);
        }
        let usable: Vec<&(Moments, Moments)> = folds
            .iter()
            .filter(|(i, o)| i.n >= 2 && o.n >= 2 && i.std > 0.0)
            .collect();
        let (shift, scale) = if usable.is_empty() {
            (0.0, 1.0)
        } else {
            let m = usable.len() as f64;
            (
                usable.iter().map(|(i, o)| i.mean - o.mean).sum::<f64>() / m,
                usable.iter().map(|(i, o)| o.std / i.std).sum::<f64>() / m,
            )
        };
        Ok(Self {
            window: window.max(1),
            states,
            pooled,
            shift,
            scale,
            folds: usable.len(),
        })
    }

    /// Threshold of every state for width c and `band` (the band's n is the
    /// number of steps behind the state's moments).
    pub fn thresholds(&self, c: f64, band: Band) -> Vec<f64> {
        self.states
            .iter()
            .map(|m| {
                let m = if m.n >= MIN_STATE_STEPS {
                    m
                } else {
                    &self.pooled
                };
                m.mean - self.shift - band_multiplier(band, c, m.n) * m.std * self.scale
            })
            .collect()
    }
}
