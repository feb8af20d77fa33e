//! The sticky HDP prior on the transition matrix, in its weak-limit form, and the
//! auxiliary-variable updates of its concentrations (Fox, Sudderth, Jordan,
//! Willsky 2011, Ann. Appl. Stat. 5(2A), Appendix A (β, π, m, w, m̄) and Appendix C
//! (α+κ, γ, ρ); Teh, Jordan, Beal, Blei 2006 §4 for the table counts).
//!
//! - `β | γ ~ Dir(γ/L, …, γ/L)`, `π_j | α, κ, β ~ Dir(αβ + κ e_j)`.
//! - Tables `m_jk = Σ_{i=1}^{n_jk} x_i`, `x_i ~ Bern((αβ_k + κδ_jk)/(i − 1 + αβ_k + κδ_jk))`.
//! - Override `w_j ~ Binomial(m_jj, ρ / (ρ + β_j (1 − ρ)))`, `ρ = κ/(α+κ)`;
//!   `m̄_jk = m_jk` off the diagonal, `m̄_jj = m_jj − w_j`.
//! - `β ~ Dir(γ/L + m̄_·k)`, `π_j ~ Dir(αβ_k + n_jk + κδ_jk)`.
//!
//! Dirichlet draws are made in log space ([`super::random::log_dirichlet`]).

use super::random::{beta as beta_draw, distribution, gamma_shape_rate, log_dirichlet};
use super::NumericsError;
use rand::Rng;
use rand::RngExt;
use rand_distr::{Binomial, Distribution};
use serde::{Deserialize, Serialize};

/// A Gamma(shape, rate) prior.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GammaPrior {
    /// Shape a.
    pub shape: f64,
    /// Rate b.
    pub rate: f64,
}

/// A Beta(a, b) prior.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BetaPrior {
    /// First shape c.
    pub a: f64,
    /// Second shape d.
    pub b: f64,
}

/// Current values of the sticky HDP's global weights and concentrations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HdpState {
    /// log β_k, k < L.
    pub log_beta: Vec<f64>,
    /// α.
    pub alpha: f64,
    /// κ.
    pub kappa: f64,
    /// γ.
    pub gamma: f64,
}

/// Auxiliary counts of one sweep.
#[derive(Debug, Clone)]
pub struct TableCounts {
    /// m_jk (L×L).
    pub m: Vec<u64>,
    /// w_j.
    pub w: Vec<u64>,
    /// m̄_jk (L×L).
    pub mbar: Vec<u64>,
}

impl HdpState {
    /// Truncation level L.
    pub fn l(&self) -> usize {
        self.log_beta.len()
    }

    /// ρ = κ / (α + κ).
    pub fn rho(&self) -> f64 {
        self.kappa / (self.alpha + self.kappa)
    }

    /// Sample the table counts m, overrides w and m̄ given transition counts `n` (L×L).
    pub fn sample_tables<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        n: &[u64],
    ) -> Result<TableCounts, NumericsError> {
        let l = self.l();
        let mut m = vec![0u64; l * l];
        for j in 0..l {
            for k in 0..l {
                let njk = n[j * l + k];
                if njk == 0 {
                    continue;
                }
                let mass =
                    self.alpha * self.log_beta[k].exp() + if j == k { self.kappa } else { 0.0 };
                let mut tables = 0u64;
                for i in 0..njk {
                    let p = mass / (i as f64 + mass);
                    if rng.random::<f64>() < p {
                        tables += 1;
                    }
                }
                m[j * l + k] = tables;
            }
        }
        let rho = self.rho();
        let mut w = vec![0u64; l];
        let mut mbar = m.clone();
        for j in 0..l {
            let mjj = m[j * l + j];
            if mjj == 0 {
                continue;
            }
            let bj = self.log_beta[j].exp();
            let p = rho / (rho + bj * (1.0 - rho));
            let p = if p.is_finite() { p } else { 1.0 };
            let bin = Binomial::new(mjj, p.clamp(0.0, 1.0))
                .map_err(|e| distribution("override draw: ", e))?;
            w[j] = bin.sample(rng);
            mbar[j * l + j] = mjj - w[j];
        }
        Ok(TableCounts { m, w, mbar })
    }

    /// `β ~ Dir(γ/L + m̄_·k)`.
    pub fn sample_beta<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
        t: &TableCounts,
    ) -> Result<(), NumericsError> {
        let l = self.l();
        let alpha: Vec<f64> = (0..l)
            .map(|k| self.gamma / l as f64 + (0..l).map(|j| t.mbar[j * l + k]).sum::<u64>() as f64)
            .collect();
        log_dirichlet(rng, &alpha, &mut self.log_beta)
    }

    /// `π_j ~ Dir(αβ_k + n_jk + κδ_jk)` for every row j; returns log π (L×L).
    pub fn sample_pi<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        n: &[u64],
    ) -> Result<Vec<f64>, NumericsError> {
        let l = self.l();
        let mut log_pi = vec![0.0; l * l];
        let mut params = vec![0.0; l];
        for j in 0..l {
            for k in 0..l {
                params[k] = self.alpha * self.log_beta[k].exp()
                    + n[j * l + k] as f64
                    + if j == k { self.kappa } else { 0.0 };
            }
            log_dirichlet(rng, &params, &mut log_pi[j * l..(j + 1) * l])?;
        }
        Ok(log_pi)
    }

    /// `γ | m̄` in the weak limit, β integrated out:
    /// `p(γ | m̄) ∝ p(γ) Γ(γ)/Γ(γ + m̄_··) Π_k Γ(γ/L + m̄_·k)/Γ(γ/L)`.
    /// Each `Γ(γ/L + m̄_·k)/Γ(γ/L)` is augmented with its Antoniak table count
    /// `u_k = Σ_{i<m̄_·k} Bern((γ/L)/(i + γ/L))` (Teh et al. 2006 §4; the same
    /// draw as the tables m), which leaves `γ^{u_·}`; then `η ~ Beta(γ + 1, m̄_··)`
    /// and the two-component Gamma mixture of Escobar & West (1995) with `u_·` in
    /// place of the number of used components. (The DP formula with `K̄`, the
    /// number of states with m̄_·k > 0, is the L → ∞ limit of this and biased at
    /// finite L; the Geweke test in tests/it/hmm_geweke.rs detects it.)
    fn sample_gamma<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
        mbar: &[u64],
        gamma_prior: GammaPrior,
    ) -> Result<(), NumericsError> {
        let l = self.l();
        let mbar_total: u64 = mbar.iter().sum();
        if mbar_total == 0 {
            self.gamma = gamma_shape_rate(rng, gamma_prior.shape, gamma_prior.rate)?;
            return Ok(());
        }
        let g = self.gamma / l as f64;
        let mut u = 0u64;
        for k in 0..l {
            let mk: u64 = (0..l).map(|j| mbar[j * l + k]).sum();
            for i in 0..mk {
                if rng.random::<f64>() < g / (i as f64 + g) {
                    u += 1;
                }
            }
        }
        let u = u as f64;
        let eta = beta_draw(rng, self.gamma + 1.0, mbar_total as f64)?;
        let rate = gamma_prior.rate - eta.max(f64::MIN_POSITIVE).ln();
        let odds = (gamma_prior.shape + u - 1.0) / (mbar_total as f64 * rate);
        let p = odds / (1.0 + odds);
        let shape = if rng.random::<f64>() < p {
            gamma_prior.shape + u
        } else {
            gamma_prior.shape + u - 1.0
        };
        self.gamma = gamma_shape_rate(rng, shape, rate)?;
        Ok(())
    }

    /// Resample (α+κ), γ and ρ under their priors (Fox et al. 2011, App. C), then set
    /// α = (1 − ρ)(α+κ) and κ = ρ(α+κ).
    pub fn sample_concentrations<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
        n: &[u64],
        t: &TableCounts,
        alpha_kappa_prior: GammaPrior,
        gamma_prior: GammaPrior,
        rho_prior: BetaPrior,
    ) -> Result<(), NumericsError> {
        let l = self.l();
        let m_total: u64 = t.m.iter().sum();
        // (α + κ): r_j ~ Beta(α+κ+1, n_j·), s_j ~ Bern(n_j· / (n_j· + α+κ)).
        let ak = self.alpha + self.kappa;
        let (mut sum_s, mut sum_log_r) = (0u64, 0.0);
        for j in 0..l {
            let nj: u64 = n[j * l..(j + 1) * l].iter().sum();
            if nj == 0 {
                continue;
            }
            let r = beta_draw(rng, ak + 1.0, nj as f64)?;
            sum_log_r += r.max(f64::MIN_POSITIVE).ln();
            if rng.random::<f64>() < nj as f64 / (nj as f64 + ak) {
                sum_s += 1;
            }
        }
        let ak_new = gamma_shape_rate(
            rng,
            alpha_kappa_prior.shape + m_total as f64 - sum_s as f64,
            alpha_kappa_prior.rate - sum_log_r,
        )?;
        self.sample_gamma(rng, &t.mbar, gamma_prior)?;
        // ρ ~ Beta(c + Σ w_j, d + m_·· − Σ w_j).
        let sum_w: u64 = t.w.iter().sum();
        let rho = beta_draw(
            rng,
            rho_prior.a + sum_w as f64,
            rho_prior.b + (m_total - sum_w) as f64,
        )?;
        self.alpha = (1.0 - rho) * ak_new;
        self.kappa = rho * ak_new;
        if !(self.alpha > 0.0 && self.alpha.is_finite()) {
            return Err(NumericsError::Alpha {
                alpha: self.alpha,
                sum: ak_new,
                rho,
            });
        }
        Ok(())
    }
}
