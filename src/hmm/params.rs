//! Checked hyper-parameters of the sticky HDP-VAR-HMM and its Gibbs sampler,
//! as linfa's `ParamGuard`: [`HdpVarHmmParams`] is the builder (presets and
//! setters), [`HdpVarHmmParams::check`] returns the validated
//! [`HdpVarHmmValidParams`] (private fields, read through getters), and only
//! validated parameters reach the sampler.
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

/// The values (the fields of both the builder and the validated type).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Values {
    /// Weak-limit truncation L (number of states available).
    truncation: usize,
    /// VAR order r; 0 (with the affine term) is a Gaussian emission per state,
    /// `y_t = b_k + e_t`.
    ar_order: usize,
    /// Append a constant regressor (affine term b in `y_t = A ȳ_t + b + e_t`).
    affine: bool,
    /// Minimum number of (modelled) samples per visit to a state, D ≥ 1
    /// (see [`super::dwell`]); 1 = the plain sticky HDP-VAR-HMM.
    min_dwell: usize,
    /// Gibbs iterations per chain.
    iterations: usize,
    /// Iterations discarded before the best sample is looked for.
    burn_in: usize,
    /// Independent chains (run in parallel); the best by log joint is kept.
    chains: usize,
    /// Master seed; chain c uses a seed derived from (seed, c).
    seed: u64,
    /// IW degrees of freedom offset: ν = d + `nu_offset` (IMP default 2).
    nu_offset: f64,
    /// s_F: E[Σ] = s_F · empirical covariance of the targets.
    s_f: f64,
    /// K = `k_scale` · I (column precision of the MN prior on A).
    k_scale: f64,
    /// Gamma(a, b) prior (shape, rate) on α + κ.
    alpha_kappa_prior: GammaPrior,
    /// Gamma(a, b) prior (shape, rate) on γ.
    gamma_prior: GammaPrior,
    /// Beta(c, d) prior on ρ = κ / (α + κ).
    rho_prior: BetaPrior,
    /// Initial κ.
    kappa_init: f64,
    /// Initial α.
    alpha_init: f64,
    /// Initial γ.
    gamma_init: f64,
    /// Resample α, κ, γ (otherwise they stay at their initial values).
    resample_concentrations: bool,
}

/// Validated hyper-parameters of the model and the sampler (from
/// [`HdpVarHmmParams::check`]; deserialising one checks it too).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "HdpVarHmmParams", into = "HdpVarHmmParams")]
pub struct HdpVarHmmValidParams(Values);

impl From<HdpVarHmmValidParams> for HdpVarHmmParams {
    /// Back to a builder, to change a value and check again.
    fn from(p: HdpVarHmmValidParams) -> Self {
        Self(p.0)
    }
}

impl TryFrom<HdpVarHmmParams> for HdpVarHmmValidParams {
    type Error = ParamError;
    fn try_from(p: HdpVarHmmParams) -> Result<Self, ParamError> {
        p.check()
    }
}

/// Hyper-parameters of the model and the sampler, unchecked: presets and
/// setters, then [`HdpVarHmmParams::check`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct HdpVarHmmParams(Values);

macro_rules! getter {
    ($name:ident, $ty:ty) => {
        #[doc = concat!("The value of `", stringify!($name), "` (see the field's documentation).")]
        pub fn $name(&self) -> $ty {
            self.0.$name.clone()
        }
    };
}

impl HdpVarHmmValidParams {
    /// The segmentation preset ([`HdpVarHmmParams::segmentation`]), valid by
    /// construction: the presets are constants that pass the check (tested).
    pub fn segmentation() -> Self {
        Self(HdpVarHmmParams::segmentation().0)
    }

    /// The diagnosis preset ([`HdpVarHmmParams::diagnosis`]), valid by construction.
    pub fn diagnosis() -> Self {
        Self(HdpVarHmmParams::diagnosis().0)
    }

    /// The monitoring preset ([`HdpVarHmmParams::monitoring`]), valid by construction.
    pub fn monitoring() -> Self {
        Self(HdpVarHmmParams::monitoring().0)
    }

    /// The same parameters with another master seed (any seed is valid).
    pub fn with_seed(&self, seed: u64) -> Self {
        let mut v = self.0.clone();
        v.seed = seed;
        Self(v)
    }

    getter!(truncation, usize);
    getter!(ar_order, usize);
    getter!(affine, bool);
    getter!(min_dwell, usize);
    getter!(iterations, usize);
    getter!(burn_in, usize);
    getter!(chains, usize);
    getter!(seed, u64);
    getter!(nu_offset, f64);
    getter!(s_f, f64);
    getter!(k_scale, f64);
    getter!(alpha_kappa_prior, GammaPrior);
    getter!(gamma_prior, GammaPrior);
    getter!(rho_prior, BetaPrior);
    getter!(kappa_init, f64);
    getter!(alpha_init, f64);
    getter!(gamma_init, f64);
    getter!(resample_concentrations, bool);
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
        Self::default().iterations(100).burn_in(30)
    }

    /// For one skill's monitoring model (`spair monitor`, IMP: L = 5): 100
    /// iterations, 30 burn-in, 1 chain.
    pub fn monitoring() -> Self {
        Self::default()
            .truncation(5)
            .iterations(100)
            .burn_in(30)
            .chains(1)
    }
}

impl Default for HdpVarHmmParams {
    fn default() -> Self {
        Self(Values {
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
        })
    }
}

macro_rules! setter {
    ($name:ident, $ty:ty, $doc:literal) => {
        #[doc = $doc]
        pub fn $name(mut self, v: $ty) -> Self {
            self.0.$name = v;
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

    setter!(nu_offset, f64, "Set the IW degrees-of-freedom offset.");
    setter!(
        alpha_kappa_prior,
        GammaPrior,
        "Set the Gamma prior on α + κ."
    );
    setter!(gamma_prior, GammaPrior, "Set the Gamma prior on γ.");
    setter!(rho_prior, BetaPrior, "Set the Beta prior on ρ.");

    /// Validate every value: the parameters the sampler accepts.
    pub fn check(self) -> Result<HdpVarHmmValidParams, ParamError> {
        self.validate()?;
        Ok(HdpVarHmmValidParams(self.0))
    }

    /// [`HdpVarHmmParams::check`] of a copy, keeping the builder.
    pub fn checked(&self) -> Result<HdpVarHmmValidParams, ParamError> {
        self.clone().check()
    }

    fn validate(&self) -> Result<(), ParamError> {
        let p = &self.0;
        let err = |name, reason: &str| {
            Err(ParamError {
                name,
                reason: reason.to_string(),
            })
        };
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if p.truncation < 1 {
            return err("truncation", "must be ≥ 1");
        }
        if p.ar_order < 1 && !p.affine {
            return err(
                "ar_order",
                "must be ≥ 1 (0 needs the affine term: a Gaussian emission per state)",
            );
        }
        if p.min_dwell < 1 {
            return err("min_dwell", "must be ≥ 1");
        }
        if p.iterations < 1 {
            return err("iterations", "must be ≥ 1");
        }
        if p.burn_in >= p.iterations {
            return err("burn_in", "must be smaller than iterations");
        }
        if p.chains < 1 {
            return err("chains", "must be ≥ 1");
        }
        if !(p.nu_offset.is_finite() && p.nu_offset > 1.0) {
            return err("nu_offset", "must be > 1 so that E[Σ] exists (ν > d + 1)");
        }
        for (name, v) in [
            ("s_f", p.s_f),
            ("k_scale", p.k_scale),
            ("kappa_init", p.kappa_init),
            ("alpha_init", p.alpha_init),
            ("gamma_init", p.gamma_init),
            ("alpha_kappa_prior.shape", p.alpha_kappa_prior.shape),
            ("alpha_kappa_prior.rate", p.alpha_kappa_prior.rate),
            ("gamma_prior.shape", p.gamma_prior.shape),
            ("gamma_prior.rate", p.gamma_prior.rate),
            ("rho_prior.a", p.rho_prior.a),
            ("rho_prior.b", p.rho_prior.b),
        ] {
            if !pos(v) {
                return Err(ParamError {
                    name,
                    reason: format!("must be finite and > 0, got {v}"),
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_pass_the_check_and_bad_values_are_named() {
        for p in [
            HdpVarHmmParams::segmentation(),
            HdpVarHmmParams::diagnosis(),
            HdpVarHmmParams::monitoring(),
        ] {
            assert!(p.check().is_ok());
        }
        let e = HdpVarHmmParams::default().burn_in(500).check();
        assert_eq!(e.map(|_| ()).map_err(|e| e.name), Err("burn_in"));
        assert!(HdpVarHmmParams::default().ar_order(0).check().is_ok());
        let e = HdpVarHmmParams::default().ar_order(0).affine(false).check();
        assert_eq!(e.map(|_| ()).map_err(|e| e.name), Err("ar_order"));
        let e = HdpVarHmmParams::default().k_scale(f64::NAN).check();
        assert_eq!(e.map(|_| ()).map_err(|e| e.name), Err("k_scale"));
    }
}
