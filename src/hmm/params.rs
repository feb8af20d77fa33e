//! Checked hyper-parameters of the sticky HDP-VAR-HMM and its Gibbs sampler,
//! builder style (as linfa's `ParamGuard`): set what you need, then [`HdpVarHmmParams::check`].
//!
//! Defaults follow the IMP work (Wu, Rojas et al.) and Fox et al. 2011, except the
//! truncation: for segmentation we default to L = 10, the value the IMP papers use
//! for their richer (diagnosis) models, because a demonstration usually has more
//! phases than a single skill's monitoring model (L = 5) needs; the weak-limit
//! prior leaves unused states empty, so a larger L costs time, not accuracy.

use super::hdp::{BetaPrior, GammaPrior};
use serde::{Deserialize, Serialize};

/// Invalid hyper-parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid parameter `{name}`: {reason}")]
pub struct ParamError {
    /// Parameter name.
    pub name: &'static str,
    /// Why it is invalid.
    pub reason: String,
}

/// Hyper-parameters of the model and the sampler.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HdpVarHmmParams {
    /// Weak-limit truncation L (number of states available).
    pub truncation: usize,
    /// VAR order r.
    pub ar_order: usize,
    /// Append a constant regressor (affine term b in `y_t = A ȳ_t + b + e_t`).
    pub affine: bool,
    /// Minimum number of (modelled) samples per visit to a state, D ≥ 1
    /// (see [`super::dwell`]); 1 = the plain sticky HDP-VAR-HMM.
    pub min_dwell: usize,
    /// Gibbs iterations per chain.
    pub iterations: usize,
    /// Iterations discarded before the best sample is looked for.
    pub burn_in: usize,
    /// Independent chains (run in parallel); the best by log joint is kept.
    pub chains: usize,
    /// Master seed; chain c uses a seed derived from (seed, c).
    pub seed: u64,
    /// IW degrees of freedom offset: ν = d + `nu_offset` (IMP default 2).
    pub nu_offset: f64,
    /// s_F: E[Σ] = s_F · empirical covariance of the targets.
    pub s_f: f64,
    /// K = `k_scale` · I (column precision of the MN prior on A).
    pub k_scale: f64,
    /// Gamma(a, b) prior (shape, rate) on α + κ.
    pub alpha_kappa_prior: GammaPrior,
    /// Gamma(a, b) prior (shape, rate) on γ.
    pub gamma_prior: GammaPrior,
    /// Beta(c, d) prior on ρ = κ / (α + κ).
    pub rho_prior: BetaPrior,
    /// Initial κ.
    pub kappa_init: f64,
    /// Initial α.
    pub alpha_init: f64,
    /// Initial γ.
    pub gamma_init: f64,
    /// Resample α, κ, γ (otherwise they stay at their initial values).
    pub resample_concentrations: bool,
}

impl HdpVarHmmParams {
    /// For segmenting demonstrations (`spair segment`): the defaults
    /// (L = 10, 200 iterations, 50 burn-in, 2 chains).
    pub fn segmentation() -> Self {
        Self::default()
    }

    /// For one class model of a diagnoser (`spair diagnose`): L = 10 as in the
    /// IMP papers, 100 iterations, 30 burn-in, 2 chains.
    pub fn diagnosis() -> Self {
        Self {
            iterations: 100,
            burn_in: 30,
            ..Self::default()
        }
    }

    /// For one skill's monitoring model (`spair monitor`, IMP: L = 5): 100
    /// iterations, 30 burn-in, 1 chain.
    pub fn monitoring() -> Self {
        Self {
            truncation: 5,
            iterations: 100,
            burn_in: 30,
            chains: 1,
            ..Self::default()
        }
    }
}

impl Default for HdpVarHmmParams {
    fn default() -> Self {
        Self {
            truncation: 10,
            ar_order: 1,
            affine: true,
            min_dwell: 1,
            iterations: 200,
            burn_in: 50,
            chains: 2,
            seed: 0,
            nu_offset: 2.0,
            s_f: 1.0,
            k_scale: 1.0,
            alpha_kappa_prior: GammaPrior {
                shape: 0.5,
                rate: 5.0,
            },
            gamma_prior: GammaPrior {
                shape: 0.5,
                rate: 5.0,
            },
            rho_prior: BetaPrior { a: 1.0, b: 5.0 },
            kappa_init: 50.0,
            alpha_init: 1.0,
            gamma_init: 1.0,
            resample_concentrations: true,
        }
    }
}

macro_rules! setter {
    ($name:ident, $ty:ty, $doc:literal) => {
        #[doc = $doc]
        pub fn $name(mut self, v: $ty) -> Self {
            self.$name = v;
            self
        }
    };
}

impl HdpVarHmmParams {
    setter!(truncation, usize, "Set the truncation L.");
    setter!(ar_order, usize, "Set the VAR order r.");
    setter!(affine, bool, "Use an affine term.");
    setter!(min_dwell, usize, "Set the minimum dwell D (samples).");
    setter!(iterations, usize, "Set the Gibbs iterations per chain.");
    setter!(burn_in, usize, "Set the burn-in.");
    setter!(chains, usize, "Set the number of chains.");
    setter!(seed, u64, "Set the master seed.");
    setter!(s_f, f64, "Set s_F.");
    setter!(k_scale, f64, "Set the K scale.");
    setter!(kappa_init, f64, "Set the initial κ.");
    setter!(alpha_init, f64, "Set the initial α.");
    setter!(gamma_init, f64, "Set the initial γ.");
    setter!(resample_concentrations, bool, "Resample α, κ, γ.");

    /// Validate every value; the sampler only accepts checked parameters.
    pub fn check(self) -> Result<Self, ParamError> {
        let err = |name, reason: &str| {
            Err(ParamError {
                name,
                reason: reason.to_string(),
            })
        };
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if self.truncation < 1 {
            return err("truncation", "must be ≥ 1");
        }
        if self.ar_order < 1 {
            return err("ar_order", "must be ≥ 1");
        }
        if self.min_dwell < 1 {
            return err("min_dwell", "must be ≥ 1");
        }
        if self.iterations < 1 {
            return err("iterations", "must be ≥ 1");
        }
        if self.burn_in >= self.iterations {
            return err("burn_in", "must be smaller than iterations");
        }
        if self.chains < 1 {
            return err("chains", "must be ≥ 1");
        }
        if !(self.nu_offset.is_finite() && self.nu_offset > 1.0) {
            return err("nu_offset", "must be > 1 so that E[Σ] exists (ν > d + 1)");
        }
        for (name, v) in [
            ("s_f", self.s_f),
            ("k_scale", self.k_scale),
            ("kappa_init", self.kappa_init),
            ("alpha_init", self.alpha_init),
            ("gamma_init", self.gamma_init),
            ("alpha_kappa_prior.shape", self.alpha_kappa_prior.shape),
            ("alpha_kappa_prior.rate", self.alpha_kappa_prior.rate),
            ("gamma_prior.shape", self.gamma_prior.shape),
            ("gamma_prior.rate", self.gamma_prior.rate),
            ("rho_prior.a", self.rho_prior.a),
            ("rho_prior.b", self.rho_prior.b),
        ] {
            if !pos(v) {
                return Err(ParamError {
                    name,
                    reason: format!("must be finite and > 0, got {v}"),
                });
            }
        }
        Ok(self)
    }
}
