//! The matrix-normal inverse-Wishart (MNIW) prior on the VAR dynamics of one state
//! (Fox, Sudderth, Jordan, Willsky 2011, IEEE TSP 59(4), §III-B):
//!
//! `Σ ~ IW(ν, S_0)`, `A | Σ ~ MN(M, Σ, K⁻¹)`, i.e. `vec(A) ~ N(vec(M), K⁻¹ ⊗ Σ)`.
//!
//! Given `n` targets `Y` (d×n) and regressors `Ȳ` (p×n) the posterior is MNIW with
//! `S_ȳȳ = ȲȲᵀ + K`, `S_yȳ = YȲᵀ + MK`, `S_yy = YYᵀ + MKMᵀ`,
//! `S_{y|ȳ} = S_yy − S_yȳ S_ȳȳ⁻¹ S_yȳᵀ`,
//! `Σ | · ~ IW(ν + n, S_{y|ȳ} + S_0)`, `A | Σ, · ~ MN(S_yȳ S_ȳȳ⁻¹, Σ, S_ȳȳ⁻¹)`.
//!
//! All draws go through Cholesky factors (Bartlett decomposition for the Wishart),
//! never explicit inverses.
//!
//! **Jitter policy** ([`cholesky_jittered`]): a matrix that should be SPD but fails
//! Cholesky (round-off on a near-singular scatter matrix) is retried with
//! `ε · mean(diag)` added to the diagonal, ε = 1e-12, 1e-11, …, 1e-6; past that
//! the matrix is reported as not positive definite.

use super::random::{distribution, std_normal};
use super::NumericsError;
use nalgebra::{Cholesky, DMatrix, Dyn};
use rand::Rng;
use rand_distr::{Distribution, Gamma};
use serde::{Deserialize, Serialize};
use statrs::function::gamma::ln_gamma;

/// Cholesky factorisation with the documented jitter policy. Returns the factor and
/// the jitter that was added (0 when none was needed).
pub fn cholesky_jittered(m: &DMatrix<f64>) -> Result<(Cholesky<f64, Dyn>, f64), NumericsError> {
    if m.iter().any(|v| !v.is_finite()) {
        return Err(NumericsError::NonFiniteMatrix);
    }
    if let Some(c) = Cholesky::new(m.clone()) {
        return Ok((c, 0.0));
    }
    let n = m.nrows();
    let scale = (m.diagonal().sum() / n as f64).abs().max(f64::MIN_POSITIVE);
    let mut eps = 1e-12;
    while eps <= 1e-6 * 1.0001 {
        let mut j = m.clone();
        for i in 0..n {
            j[(i, i)] += eps * scale;
        }
        if let Some(c) = Cholesky::new(j) {
            return Ok((c, eps * scale));
        }
        eps *= 10.0;
    }
    Err(NumericsError::NotPositiveDefinite { n })
}

/// Hyper-parameters of the MNIW prior for a state with `d` outputs and `p`
/// regressors (`p = d·r`, plus one with an affine term).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MniwPrior {
    /// Degrees of freedom ν of the inverse Wishart (> d − 1).
    pub nu: f64,
    /// Scale matrix S_0 (d×d, SPD).
    pub s0: DMatrix<f64>,
    /// Mean M of the dynamics (d×p).
    pub m: DMatrix<f64>,
    /// Column precision K (p×p, SPD).
    pub k: DMatrix<f64>,
}

/// Sufficient statistics of the samples assigned to one state.
#[derive(Debug, Clone)]
pub struct SuffStats {
    /// Number of samples.
    pub n: usize,
    /// Σ ȳ ȳᵀ (p×p).
    pub xx: DMatrix<f64>,
    /// Σ y ȳᵀ (d×p).
    pub yx: DMatrix<f64>,
    /// Σ y yᵀ (d×d).
    pub yy: DMatrix<f64>,
}

impl SuffStats {
    /// Empty statistics for `d` outputs and `p` regressors.
    pub fn zeros(d: usize, p: usize) -> Self {
        Self {
            n: 0,
            xx: DMatrix::zeros(p, p),
            yx: DMatrix::zeros(d, p),
            yy: DMatrix::zeros(d, d),
        }
    }

    /// Add one (target, regressor) pair (lower triangles of ȳȳᵀ and yyᵀ only; see
    /// [`SuffStats::symmetrize`]). Works on the column-major storage directly, one
    /// contiguous column at a time.
    pub fn add(&mut self, y: &[f64], x: &[f64]) {
        let (d, p) = (y.len(), x.len());
        self.n += 1;
        let (xx, yx) = (self.xx.as_mut_slice(), self.yx.as_mut_slice());
        for (j, &xj) in x.iter().enumerate() {
            for (c, xi) in xx[j * p + j..(j + 1) * p].iter_mut().zip(&x[j..]) {
                *c += xi * xj;
            }
            for (c, yi) in yx[j * d..(j + 1) * d].iter_mut().zip(y) {
                *c += yi * xj;
            }
        }
        let yy = self.yy.as_mut_slice();
        for (j, &yj) in y.iter().enumerate() {
            for (c, yi) in yy[j * d + j..(j + 1) * d].iter_mut().zip(&y[j..]) {
                *c += yi * yj;
            }
        }
    }

    /// Mirror the lower triangles accumulated by [`SuffStats::add`] into full
    /// symmetric matrices. Call once after the last `add`.
    pub fn symmetrize(&mut self) {
        for m in [&mut self.xx, &mut self.yy] {
            let n = m.nrows();
            for j in 0..n {
                for i in j + 1..n {
                    m[(j, i)] = m[(i, j)];
                }
            }
        }
    }
}

/// The MNIW posterior of one state: `Σ ~ IW(nu, s)`, `A | Σ ~ MN(m, Σ, s_xx⁻¹)`.
#[derive(Debug, Clone)]
pub struct MniwPosterior {
    /// ν + n.
    pub nu: f64,
    /// S_{y|ȳ} + S_0.
    pub s: DMatrix<f64>,
    /// Posterior mean of A: S_yȳ S_ȳȳ⁻¹.
    pub m: DMatrix<f64>,
    /// Cholesky factor of S_ȳȳ.
    pub s_xx_chol: Cholesky<f64, Dyn>,
}

impl MniwPrior {
    /// Output dimension d.
    pub fn d(&self) -> usize {
        self.s0.nrows()
    }

    /// Regressor dimension p.
    pub fn p(&self) -> usize {
        self.k.nrows()
    }

    /// Condition on the statistics of the samples assigned to a state.
    pub fn posterior(&self, st: &SuffStats) -> Result<MniwPosterior, NumericsError> {
        let mk = &self.m * &self.k;
        let s_xx = &st.xx + &self.k;
        let s_yx = &st.yx + &mk;
        let s_yy = &st.yy + &mk * self.m.transpose();
        let (chol, _) = cholesky_jittered(&s_xx)?;
        // M_n = S_yȳ S_ȳȳ⁻¹  ⇔  S_ȳȳ M_nᵀ = S_yȳᵀ.
        let m_n = chol.solve(&s_yx.transpose()).transpose();
        let mut s = s_yy - &m_n * s_yx.transpose() + &self.s0;
        s = (&s + s.transpose()) * 0.5;
        Ok(MniwPosterior {
            nu: self.nu + st.n as f64,
            s,
            m: m_n,
            s_xx_chol: chol,
        })
    }

    /// The prior itself as a posterior with no data (for empty states).
    pub fn as_posterior(&self) -> Result<MniwPosterior, NumericsError> {
        let d = self.d();
        self.posterior(&SuffStats::zeros(d, self.p()))
    }

    /// `log p(A, Σ)` under this prior.
    pub fn log_density(&self, a: &DMatrix<f64>, sigma_chol: &Cholesky<f64, Dyn>) -> f64 {
        let d = self.d() as f64;
        let p = self.p() as f64;
        let ln_det_sigma = 2.0
            * sigma_chol
                .l()
                .diagonal()
                .iter()
                .map(|v| v.ln())
                .sum::<f64>();
        let ln_det_s0 = match cholesky_jittered(&self.s0) {
            Ok((c, _)) => 2.0 * c.l().diagonal().iter().map(|v| v.ln()).sum::<f64>(),
            Err(_) => return f64::NEG_INFINITY,
        };
        let ln_det_k = match cholesky_jittered(&self.k) {
            Ok((c, _)) => 2.0 * c.l().diagonal().iter().map(|v| v.ln()).sum::<f64>(),
            Err(_) => return f64::NEG_INFINITY,
        };
        let nu = self.nu;
        // IW: (ν/2) ln|S0| − (νd/2) ln 2 − ln Γ_d(ν/2) − ((ν+d+1)/2) ln|Σ| − ½ tr(S0 Σ⁻¹)
        let tr_s0_sinv = sigma_chol.solve(&self.s0).trace();
        let ln_iw = 0.5 * nu * ln_det_s0
            - 0.5 * nu * d * std::f64::consts::LN_2
            - ln_multigamma(self.d(), 0.5 * nu)
            - 0.5 * (nu + d + 1.0) * ln_det_sigma
            - 0.5 * tr_s0_sinv;
        // MN: −(dp/2) ln 2π − (p/2) ln|Σ| + (d/2) ln|K| − ½ tr(Σ⁻¹ (A−M) K (A−M)ᵀ)
        let diff = a - &self.m;
        let quad = sigma_chol
            .solve(&(&diff * &self.k * diff.transpose()))
            .trace();
        let ln_mn = -0.5 * d * p * (2.0 * std::f64::consts::PI).ln() - 0.5 * p * ln_det_sigma
            + 0.5 * d * ln_det_k
            - 0.5 * quad;
        ln_iw + ln_mn
    }
}

/// `ln Γ_d(x) = d(d−1)/4 ln π + Σ_{j=1}^{d} ln Γ(x + (1 − j)/2)`.
pub fn ln_multigamma(d: usize, x: f64) -> f64 {
    let df = d as f64;
    df * (df - 1.0) / 4.0 * std::f64::consts::PI.ln()
        + (1..=d)
            .map(|j| ln_gamma(x + (1.0 - j as f64) / 2.0))
            .sum::<f64>()
}

impl MniwPosterior {
    /// Draw `(A, Σ)`; returns A (d×p) and the Cholesky factor of Σ.
    pub fn sample<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
    ) -> Result<(DMatrix<f64>, Cholesky<f64, Dyn>), NumericsError> {
        let d = self.s.nrows();
        let p = self.m.ncols();
        // Σ ~ IW(ν, S): with S = L Lᵀ and B the Bartlett factor of a
        // Wishart(ν, I) draw, W = L⁻ᵀ B Bᵀ L⁻¹ ~ Wishart(ν, S⁻¹), so
        // Σ = W⁻¹ = Xᵀ X with X = B⁻¹ Lᵀ.
        let (l_s, _) = cholesky_jittered(&self.s)?;
        let mut b = DMatrix::<f64>::zeros(d, d);
        for i in 0..d {
            let shape = 0.5 * (self.nu - i as f64);
            let g = Gamma::new(shape, 2.0).map_err(|e| distribution("Bartlett χ² draw: ", e))?;
            b[(i, i)] = g.sample(rng).sqrt();
            for j in 0..i {
                b[(i, j)] = std_normal(rng);
            }
        }
        let x = b
            .solve_lower_triangular(&l_s.l().transpose())
            .ok_or(NumericsError::Singular("Bartlett"))?;
        let sigma = x.transpose() * x;
        let sigma = (&sigma + sigma.transpose()) * 0.5;
        let (sigma_chol, _) = cholesky_jittered(&sigma)?;
        // A = M + L_Σ Z L_x⁻¹ with S_ȳȳ = L_x L_xᵀ.
        let z = DMatrix::from_fn(d, p, |_, _| std_normal(rng));
        let zt = self
            .s_xx_chol
            .l()
            .transpose()
            .solve_upper_triangular(&z.transpose())
            .ok_or(NumericsError::Singular("S_yy"))?;
        let a = &self.m + sigma_chol.l() * zt.transpose();
        Ok((a, sigma_chol))
    }
}
