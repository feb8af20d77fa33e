//! The collapsed variational bound of Titsias (2009, Eq. 9) and its analytic
//! gradient, in O(n m²) per evaluation.
//!
//! With `Q_nn = K_nm K_mm⁻¹ K_mn`, `s = σ_n²`, p outputs sharing the kernel:
//!
//! `F = Σ_c log N(y_c | 0, Q_nn + s I) − p/(2s) tr(K_nn − Q_nn)`.
//!
//! Computed as GPflow's `SGPR` (Matthews 2017, § 3.3; Bauer, van der Wilk &
//! Rasmussen 2016): `K_mm + δI = L Lᵀ`, `A₀ = L⁻¹ K_mn`, `Ψ̃ = A₀ A₀ᵀ`,
//! `B = I + Ψ̃ / s = L_B L_Bᵀ`, `b̃ = A₀ Y`, `α̃ = B⁻¹ b̃`:
//!
//! `F = −p/2 log|B| − np/2 log(2π s) − yᵀy/(2s) + b̃ᵀα̃/(2s²) − p/(2s)(tr K_nn − tr Ψ̃)`.
//!
//! Gradient: with `P = K_mm + K_mn K_nm / s = L B Lᵀ`, the partial derivatives
//! (symmetric `K_mm`, entries of `K_mn` independent) are
//!
//! * `∂F/∂K_mm = L⁻ᵀ [−p/2 B⁻¹ + p/2 I − α̃α̃ᵀ/(2s²) − p/(2s) Ψ̃] L⁻¹`,
//! * `∂F/∂K_mn = L⁻ᵀ [2 M_C A₀ + α̃ Yᵀ / s²]` with
//!   `M_C = −p/(2s) B⁻¹ − α̃α̃ᵀ/(2s³) + p/(2s) I`,
//! * `∂F/∂ diag K_nn = −p/(2s)`,
//! * `∂F/∂s = p/(2s²) tr(B⁻¹Ψ̃) − np/(2s) + yᵀy/(2s²) − b̃ᵀα̃/s³ + α̃ᵀΨ̃α̃/(2s⁴)
//!   + p/(2s²)(tr K_nn − tr Ψ̃)`,
//!
//! contracted with the kernel's `∂K/∂ log θ` ([`Kernel::contract_gradient_with_gram`]);
//! `∂F/∂ log σ_n = 2s ∂F/∂s`. The inducing inputs are held fixed.

use super::super::cholesky::{Cholesky, JitterPolicy};
use super::super::kernel::{InnerProducts, Kernel};
use super::super::GpError;
use faer::{Accum, Mat, MatRef};

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// The data statistics an evaluation needs, computed once per fit: the
/// inner products `Z Zᵀ`, `Z Xᵀ` and the squared norms.
pub(crate) struct BoundData<'a> {
    /// `Z` with itself.
    pub zz: InnerProducts,
    /// `Z` (rows, m) against `X` (columns, n).
    pub zx: InnerProducts,
    /// Normalised targets, n × p.
    pub y: MatRef<'a, f64>,
    /// `Σ y²`.
    pub yy: f64,
    /// Relative jitter always added to `K_mm`.
    pub kmm_jitter: f64,
    /// Further jitter policy.
    pub jitter: JitterPolicy,
}

impl<'a> BoundData<'a> {
    /// Statistics of inducing inputs `z` (m × d), inputs `x` (n × d), targets `y`.
    pub fn new(
        z: MatRef<'_, f64>,
        x: MatRef<'_, f64>,
        y: MatRef<'a, f64>,
        kmm_jitter: f64,
        jitter: JitterPolicy,
    ) -> Self {
        let yy = (0..y.ncols())
            .map(|c| (0..y.nrows()).map(|i| y[(i, c)].powi(2)).sum::<f64>())
            .sum();
        Self {
            zz: InnerProducts::new(z),
            zx: InnerProducts::cross(z, x),
            y,
            yy,
            kmm_jitter,
            jitter,
        }
    }
}

/// The factorisations at one hyper-parameter value (what predictions need).
pub(crate) struct Factors {
    /// `K_mm` plus every jitter added (the matrix `L` factorises).
    pub kmm: Mat<f64>,
    /// Absolute jitter added to the diagonal of `K_mm` in total.
    pub kmm_added: f64,
    /// `L`.
    pub l: Cholesky,
    /// `K_mn`.
    pub kmn: Mat<f64>,
    /// `A₀ = L⁻¹ K_mn`.
    pub a0: Mat<f64>,
    /// `Ψ̃ = A₀ A₀ᵀ`.
    pub psi: Mat<f64>,
    /// `L_B`.
    pub lb: Cholesky,
    /// `b̃ = A₀ Y`.
    pub bt: Mat<f64>,
    /// `α̃ = B⁻¹ b̃`.
    pub alpha: Mat<f64>,
    /// `diag K_nn`.
    pub knn_diag: Vec<f64>,
    /// `tr K_nn`.
    pub tr_knn: f64,
}

fn matmul(dst: &mut Mat<f64>, accum: Accum, a: MatRef<'_, f64>, b: MatRef<'_, f64>, k: f64) {
    faer::linalg::matmul::matmul(dst.as_mut(), accum, a, b, k, faer::get_global_parallelism());
}

/// `K_mm + δI` with the fixed relative jitter, factorised by the jitter policy.
fn kmm_factor<K: Kernel>(
    kernel: &K,
    zz: &InnerProducts,
    kmm_jitter: f64,
    policy: &JitterPolicy,
) -> Result<(Mat<f64>, f64, Cholesky), GpError> {
    let mut kmm = kernel.matrix_from(zz);
    let m = kmm.nrows();
    let mean_diag = (0..m).map(|i| kmm[(i, i)]).sum::<f64>() / m as f64;
    let fixed = kmm_jitter * mean_diag;
    for i in 0..m {
        kmm[(i, i)] += fixed;
    }
    let l = Cholesky::new(kmm.as_ref(), policy)?;
    for i in 0..m {
        kmm[(i, i)] += l.jitter_added();
    }
    let added = fixed + l.jitter_added();
    Ok((kmm, added, l))
}

/// `B = I + Ψ̃ / s` and its factor.
pub(crate) fn b_factor(psi: &Mat<f64>, s: f64) -> Result<Cholesky, GpError> {
    let m = psi.nrows();
    let b = Mat::from_fn(m, m, |i, j| {
        psi[(i, j)] / s + if i == j { 1.0 } else { 0.0 }
    });
    Ok(Cholesky::new(b.as_ref(), &JitterPolicy::default())?)
}

impl Factors {
    /// Factorise at `kernel` and noise variance `s`.
    pub fn new<K: Kernel>(kernel: &K, s: f64, d: &BoundData<'_>) -> Result<Self, GpError> {
        let (kmm, kmm_added, l) = kmm_factor(kernel, &d.zz, d.kmm_jitter, &d.jitter)?;
        let kmn = kernel.matrix_from(&d.zx);
        let mut a0 = kmn.clone();
        l.solve_l_in_place(&mut a0);
        let m = a0.nrows();
        let mut psi = Mat::zeros(m, m);
        matmul(&mut psi, Accum::Replace, a0.as_ref(), a0.transpose(), 1.0);
        let lb = b_factor(&psi, s)?;
        let mut bt = Mat::zeros(m, d.y.ncols());
        matmul(&mut bt, Accum::Replace, a0.as_ref(), d.y, 1.0);
        let alpha = lb.solve(bt.as_ref());
        let knn_diag: Vec<f64> =
            d.zx.sq_norm_y
                .iter()
                .map(|&q| kernel.eval_products(q, q, q))
                .collect();
        let tr_knn = knn_diag.iter().sum();
        Ok(Self {
            kmm,
            kmm_added,
            l,
            kmn,
            a0,
            psi,
            lb,
            bt,
            alpha,
            knn_diag,
            tr_knn,
        })
    }

    fn tr_psi(&self) -> f64 {
        (0..self.psi.nrows()).map(|i| self.psi[(i, i)]).sum()
    }

    fn bt_alpha(&self) -> f64 {
        let mut acc = 0.0;
        for c in 0..self.bt.ncols() {
            for i in 0..self.bt.nrows() {
                acc += self.bt[(i, c)] * self.alpha[(i, c)];
            }
        }
        acc
    }

    /// The bound `F` (module docs).
    pub fn bound(&self, s: f64, d: &BoundData<'_>) -> f64 {
        let (n, p) = (d.y.nrows() as f64, d.y.ncols() as f64);
        -0.5 * p * self.lb.log_det() - 0.5 * n * p * (LN_2PI + s.ln()) - 0.5 * d.yy / s
            + 0.5 * self.bt_alpha() / (s * s)
            - 0.5 * p * (self.tr_knn - self.tr_psi()) / s
    }

    /// `L⁻ᵀ M L⁻¹` for a symmetric `M`.
    fn sandwich(&self, mut m: Mat<f64>) -> Mat<f64> {
        self.l.solve_lt_in_place(&mut m);
        let mut t = m.transpose().to_owned();
        self.l.solve_lt_in_place(&mut t);
        t
    }

    /// `∂F/∂(kernel log params…, log σ_n)` (module docs).
    pub fn gradient<K: Kernel>(&self, kernel: &K, s: f64, d: &BoundData<'_>) -> Vec<f64> {
        let (m, n, p) = (self.psi.nrows(), d.y.nrows(), d.y.ncols() as f64);
        let binv = self.lb.inverse();
        let mut aa = Mat::zeros(m, m);
        matmul(
            &mut aa,
            Accum::Replace,
            self.alpha.as_ref(),
            self.alpha.transpose(),
            1.0,
        );
        let eye = |i: usize, j: usize| if i == j { 1.0 } else { 0.0 };
        let m_mm = Mat::from_fn(m, m, |i, j| {
            -0.5 * p * binv[(i, j)] + 0.5 * p * eye(i, j)
                - 0.5 * aa[(i, j)] / (s * s)
                - 0.5 * p * self.psi[(i, j)] / s
        });
        let m_c = Mat::from_fn(m, m, |i, j| {
            -0.5 * p * binv[(i, j)] / s - 0.5 * aa[(i, j)] / (s * s * s) + 0.5 * p * eye(i, j) / s
        });
        let g_mm = self.sandwich(m_mm);
        let mut g_mn = Mat::zeros(m, n);
        matmul(
            &mut g_mn,
            Accum::Replace,
            m_c.as_ref(),
            self.a0.as_ref(),
            2.0,
        );
        matmul(
            &mut g_mn,
            Accum::Add,
            self.alpha.as_ref(),
            d.y.transpose(),
            1.0 / (s * s),
        );
        self.l.solve_lt_in_place(&mut g_mn);
        let mut g = kernel.contract_gradient_with_gram(&d.zz, &self.kmm, &g_mm);
        let g_mn_k = kernel.contract_gradient_with_gram(&d.zx, &self.kmn, &g_mn);
        let mut diag_g = vec![0.0; g.len()];
        let mut tmp = vec![0.0; g.len()];
        for &q in &d.zx.sq_norm_y {
            kernel.gradient_products(q, q, q, &mut tmp);
            diag_g.iter_mut().zip(&tmp).for_each(|(a, b)| *a += b);
        }
        for ((gi, a), b) in g.iter_mut().zip(&g_mn_k).zip(&diag_g) {
            *gi += a - 0.5 * p * b / s;
        }
        g.push(2.0 * s * self.d_noise(&binv, s, d));
        g
    }

    /// `∂F/∂s`.
    fn d_noise(&self, binv: &Mat<f64>, s: f64, d: &BoundData<'_>) -> f64 {
        let (m, n, p) = (self.psi.nrows(), d.y.nrows() as f64, d.y.ncols() as f64);
        let mut tr_binv_psi = 0.0;
        for j in 0..m {
            for i in 0..m {
                tr_binv_psi += binv[(i, j)] * self.psi[(j, i)];
            }
        }
        let mut pa = Mat::zeros(m, self.alpha.ncols());
        matmul(
            &mut pa,
            Accum::Replace,
            self.psi.as_ref(),
            self.alpha.as_ref(),
            1.0,
        );
        let mut a_psi_a = 0.0;
        for c in 0..pa.ncols() {
            for i in 0..m {
                a_psi_a += self.alpha[(i, c)] * pa[(i, c)];
            }
        }
        let s2 = s * s;
        0.5 * p * tr_binv_psi / s2 - 0.5 * n * p / s + 0.5 * d.yy / s2 - self.bt_alpha() / (s2 * s)
            + 0.5 * a_psi_a / (s2 * s2)
            + 0.5 * p * (self.tr_knn - self.tr_psi()) / s2
    }
}
