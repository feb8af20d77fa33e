//! Sparse GP regression with inducing inputs: the variational free energy (VFE)
//! of Titsias, "Variational learning of inducing variables in sparse Gaussian
//! processes" (AISTATS 2009), several outputs sharing one kernel and noise.
//!
//! * **Inducing inputs** `Z` (m × d): m rows of the training inputs chosen by
//!   k-means++ seeding (Arthur & Vassilvitskii 2007; D² sampling, seeded), held
//!   fixed. They are *not* optimised: with 600-D inputs that is 600·m more
//!   parameters and an O(n m d) gradient per evaluation; hyper-parameters with
//!   well-spread fixed `Z` is what is done here.
//! * **Bound**: the collapsed bound (Titsias Eq. 9)
//!   `F = log N(y | 0, Q_nn + σ_n² I) − tr(K_nn − Q_nn) / (2σ_n²)`,
//!   `Q_nn = K_nm K_mm⁻¹ K_mn`, in O(n m²) ([`bound`] gives the computation and
//!   the analytic gradient). `F ≤ log p(y)` for every `Z`, with equality when
//!   `Z = X`.
//! * **Hyper-parameters** (kernel log parameters and `log σ_n`) by maximising
//!   `F` with [`super::lbfgs`] from the builder's values, with the same box
//!   penalty as [`super::regression`].
//! * **Prediction** (Titsias Eq. 6; Bauer, van der Wilk & Rasmussen, NeurIPS
//!   2016, Eq. 7): with `P = K_mm + σ_n⁻² K_mn K_nm`,
//!   mean `σ_n⁻² k_*ᵀ P⁻¹ K_mn y`, latent variance
//!   `k_** − k_*ᵀ K_mm⁻¹ k_* + k_*ᵀ P⁻¹ k_*`, on the normalised scale (as
//!   [`super::GpRegression`]); add σ_n² for a new observation.
//! * **Jitter**: `K_mm` always gets `kmm_jitter × mean diag` (default 1e-6,
//!   GPflow's) and then the [`super::cholesky`] policy; `B = I + …` needs none.
//!
//! Model files hold `Z`, `K_mn K_nm` and `K_mn Y` (O(m d + m²), not O(n d)) and
//! refactorise on load.

mod bound;
mod params;

pub use params::{SparseGpParams, SparseGpValidParams};

use self::bound::{b_factor, BoundData, Factors};
use super::cholesky::Cholesky;
use super::kernel::{check_kernel_name, row_sq_norms, InnerProducts, Kernel};
use super::lbfgs::{minimize, LbfgsSettings};
use super::regression::{OptimizerReport, Prediction};
use super::{mat_to_rows, rows_to_mat, GpError};
use crate::model_file::ModelFormat;
use faer::{Accum, Mat, MatRef};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

/// Row indices of `m` inducing inputs by k-means++ seeding (D² sampling) with
/// `seed`: the first uniformly, each next with probability proportional to its
/// squared distance to the nearest one chosen. Stops early when every row
/// coincides with a chosen one (duplicates are never chosen twice).
pub fn kmeans_pp_indices(x: MatRef<'_, f64>, m: usize, seed: u64) -> Vec<usize> {
    let n = x.nrows();
    if n == 0 || m == 0 {
        return Vec::new();
    }
    let mut rng = StdRng::seed_from_u64(seed);
    let sq = row_sq_norms(x);
    let mut chosen = vec![rng.random_range(0..n)];
    let mut d2 = vec![f64::INFINITY; n];
    while chosen.len() < m.min(n) {
        let c = chosen[chosen.len() - 1];
        let mut dot = Mat::zeros(n, 1);
        faer::linalg::matmul::matmul(
            dot.as_mut(),
            Accum::Replace,
            x,
            x.row(c).transpose().as_mat(),
            1.0,
            faer::get_global_parallelism(),
        );
        for i in 0..n {
            d2[i] = d2[i].min((sq[i] + sq[c] - 2.0 * dot[(i, 0)]).max(0.0));
        }
        let total: f64 = d2.iter().sum();
        if total.is_nan() || total <= 0.0 {
            break;
        }
        let mut u = rng.random::<f64>() * total;
        let mut pick = n - 1;
        for (i, v) in d2.iter().enumerate() {
            if u < *v {
                pick = i;
                break;
            }
            u -= v;
        }
        if d2[pick] <= 0.0 {
            break;
        }
        chosen.push(pick);
    }
    chosen
}

/// Output means and standard deviations (`normalize_y`), and the normalised
/// outputs. A constant output is only centred.
fn normalise(y: &Mat<f64>, normalize: bool) -> (Mat<f64>, Vec<f64>, Vec<f64>) {
    let (n, p) = (y.nrows(), y.ncols());
    let mut mean = vec![0.0; p];
    let mut std = vec![1.0; p];
    if normalize {
        for c in 0..p {
            let mu = (0..n).map(|i| y[(i, c)]).sum::<f64>() / n as f64;
            let v = (0..n).map(|i| (y[(i, c)] - mu).powi(2)).sum::<f64>() / n as f64;
            mean[c] = mu;
            std[c] = if v.sqrt() > 0.0 { v.sqrt() } else { 1.0 };
        }
    }
    let yn = Mat::from_fn(n, p, |i, c| (y[(i, c)] - mean[c]) / std[c]);
    (yn, mean, std)
}

/// The bound `F` and its gradient with respect to `(kernel log params…,
/// log σ_n)` at inducing rows `z`, inputs `x` and (already normalised) targets
/// `y` — the objective [`SparseGp`] maximises ([`bound`] module docs).
pub fn collapsed_bound<K: Kernel, R: AsRef<[f64]>, S: AsRef<[f64]>, T: AsRef<[f64]>>(
    params: &SparseGpValidParams<K>,
    x: &[R],
    y: &[S],
    z: &[T],
) -> Result<(f64, Vec<f64>), GpError> {
    let xm = rows_to_mat(x, None, "inputs")?;
    let ym = rows_to_mat(y, None, "targets")?;
    let zm = rows_to_mat(z, Some(xm.ncols()), "inducing inputs")?;
    let d = BoundData::new(
        zm.as_ref(),
        xm.as_ref(),
        ym.as_ref(),
        params.kmm_jitter(),
        params.jitter(),
    );
    let kernel = params.kernel();
    let s = params.noise_std().powi(2);
    let f = Factors::new(&kernel, s, &d)?;
    Ok((f.bound(s, &d), f.gradient(&kernel, s, &d)))
}

/// A fitted sparse GP regression (module docs).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(
    try_from = "SparseGpFile<K>",
    into = "SparseGpFile<K>",
    bound = "K: Kernel"
)]
pub struct SparseGp<K: Kernel> {
    params: SparseGpValidParams<K>,
    z: Mat<f64>,
    /// `Z` row-major (for single predictions).
    z_rows: Vec<f64>,
    z_sq: Vec<f64>,
    /// `K_mn K_nm` and `K_mn Y` (normalised Y): the training data's summary.
    psi_raw: Mat<f64>,
    b_raw: Mat<f64>,
    kmm_added: f64,
    l: Cholesky,
    lb: Cholesky,
    /// Mean weights `σ_n⁻² P⁻¹ K_mn Y`, m × p.
    w: Mat<f64>,
    y_mean: Vec<f64>,
    y_std: Vec<f64>,
    n_train: usize,
    bound: f64,
    loo: Vec<f64>,
    report: Option<OptimizerReport>,
}

/// Serialised form (see the module docs).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(bound = "K: Kernel")]
struct SparseGpFile<K: Kernel> {
    kernel_name: String,
    params: SparseGpValidParams<K>,
    inducing: Vec<Vec<f64>>,
    kmn_knm: Vec<Vec<f64>>,
    kmn_y: Vec<Vec<f64>>,
    kmm_jitter_added: f64,
    y_mean: Vec<f64>,
    y_std: Vec<f64>,
    n_train: usize,
    bound: f64,
    loo_variances: Vec<f64>,
    optimizer: Option<OptimizerReport>,
}

impl<K: Kernel> From<SparseGp<K>> for SparseGpFile<K> {
    fn from(m: SparseGp<K>) -> Self {
        Self {
            kernel_name: K::NAME.to_string(),
            inducing: mat_to_rows(&m.z),
            kmn_knm: mat_to_rows(&m.psi_raw),
            kmn_y: mat_to_rows(&m.b_raw),
            kmm_jitter_added: m.kmm_added,
            y_mean: m.y_mean,
            y_std: m.y_std,
            n_train: m.n_train,
            bound: m.bound,
            loo_variances: m.loo,
            optimizer: m.report,
            params: m.params,
        }
    }
}

impl<K: Kernel> TryFrom<SparseGpFile<K>> for SparseGp<K> {
    type Error = GpError;
    fn try_from(f: SparseGpFile<K>) -> Result<Self, GpError> {
        check_kernel_name::<K>(&f.kernel_name)?;
        let z = rows_to_mat(&f.inducing, None, "stored inducing inputs")?;
        let psi_raw = rows_to_mat(&f.kmn_knm, Some(z.nrows()), "stored K_mn K_nm")?;
        let b_raw = rows_to_mat(&f.kmn_y, None, "stored K_mn Y")?;
        let (m, p) = (z.nrows(), b_raw.ncols());
        if psi_raw.nrows() != m || b_raw.nrows() != m || f.y_mean.len() != p || f.y_std.len() != p {
            return Err(GpError::InconsistentModel(format!(
                "{m} inducing inputs, K_mn K_nm {}×{}, K_mn Y {}×{p}, {} means, {} stds",
                psi_raw.nrows(),
                psi_raw.ncols(),
                b_raw.nrows(),
                f.y_mean.len(),
                f.y_std.len()
            )));
        }
        if !(f.kmm_jitter_added.is_finite() && f.kmm_jitter_added >= 0.0) {
            return Err(GpError::InconsistentModel(format!(
                "kmm_jitter_added = {}",
                f.kmm_jitter_added
            )));
        }
        let parts = Summary {
            z,
            psi_raw,
            b_raw,
            kmm_added: f.kmm_jitter_added,
        };
        let mut model = SparseGp::from_summary(f.params, parts, f.y_mean, f.y_std)?;
        model.n_train = f.n_train;
        model.bound = f.bound;
        model.loo = f.loo_variances;
        model.report = f.optimizer;
        Ok(model)
    }
}

impl<K: Kernel> ModelFormat for SparseGp<K> {
    const FORMAT: &'static str = "spair.gp.sparse_regression";
    const VERSION: u32 = 1;
}

/// What a fitted model keeps of its training data.
struct Summary {
    z: Mat<f64>,
    psi_raw: Mat<f64>,
    b_raw: Mat<f64>,
    kmm_added: f64,
}

/// `v ← L⁻¹ v` for a lower-triangular `L` (column-oriented forward substitution).
fn forward_substitute(l: MatRef<'_, f64>, v: &mut [f64]) {
    for j in 0..v.len() {
        let col = l.col(j);
        let vj = v[j] / col[j];
        v[j] = vj;
        for i in j + 1..v.len() {
            v[i] -= col[i] * vj;
        }
    }
}

/// `L⁻¹ M L⁻ᵀ` for a symmetric `M`.
fn whiten(l: &Cholesky, mut m: Mat<f64>) -> Mat<f64> {
    l.solve_l_in_place(&mut m);
    let mut t = m.transpose().to_owned();
    l.solve_l_in_place(&mut t);
    t
}

impl<K: Kernel> SparseGp<K> {
    /// Refactorise from the data summary (`K_mn K_nm`, `K_mn Y`) at the
    /// parameters' kernel and noise.
    fn from_summary(
        params: SparseGpValidParams<K>,
        sm: Summary,
        y_mean: Vec<f64>,
        y_std: Vec<f64>,
    ) -> Result<Self, GpError> {
        let kernel = params.kernel();
        let s = params.noise_std().powi(2);
        let zz = InnerProducts::new(sm.z.as_ref());
        let kmm = kernel.matrix_from(&zz);
        let l = Cholesky::with_added(kmm.as_ref(), sm.kmm_added, params.kmm_jitter())?;
        let psi = whiten(&l, sm.psi_raw.clone());
        let lb = b_factor(&psi, s)?;
        let mut bt = sm.b_raw.clone();
        l.solve_l_in_place(&mut bt);
        let mut w = lb.solve(bt.as_ref());
        l.solve_lt_in_place(&mut w);
        for c in 0..w.ncols() {
            w.col_as_slice_mut(c).iter_mut().for_each(|v| *v /= s);
        }
        Ok(Self {
            z_sq: row_sq_norms(sm.z.as_ref()),
            z_rows: mat_to_rows(&sm.z).concat(),
            z: sm.z,
            psi_raw: sm.psi_raw,
            b_raw: sm.b_raw,
            kmm_added: sm.kmm_added,
            l,
            lb,
            w,
            y_mean,
            y_std,
            n_train: 0,
            bound: f64::NAN,
            loo: Vec::new(),
            report: None,
            params,
        })
    }
}

impl<K: Kernel> SparseGpParams<K> {
    /// Validate, then fit on rows `x` (n × d) and targets `y` (n × p), with
    /// `min(m, n)` inducing inputs chosen by [`kmeans_pp_indices`].
    pub fn fit<R: AsRef<[f64]>, S: AsRef<[f64]>>(
        &self,
        x: &[R],
        y: &[S],
    ) -> Result<SparseGp<K>, GpError> {
        let params = self.clone().check()?;
        let xm = rows_to_mat(x, None, "training inputs")?;
        let idx = kmeans_pp_indices(xm.as_ref(), params.n_inducing(), params.seed());
        let z = Mat::from_fn(idx.len(), xm.ncols(), |i, j| xm[(idx[i], j)]);
        SparseGp::fit_mats(params, xm, y, z)
    }

    /// Validate, then fit with the given inducing rows `z` (held fixed).
    pub fn fit_with_inducing<R: AsRef<[f64]>, S: AsRef<[f64]>, T: AsRef<[f64]>>(
        &self,
        x: &[R],
        y: &[S],
        z: &[T],
    ) -> Result<SparseGp<K>, GpError> {
        let params = self.clone().check()?;
        let xm = rows_to_mat(x, None, "training inputs")?;
        let zm = rows_to_mat(z, Some(xm.ncols()), "inducing inputs")?;
        SparseGp::fit_mats(params, xm, y, zm)
    }
}

impl<K: Kernel> SparseGp<K> {
    fn fit_mats<S: AsRef<[f64]>>(
        params: SparseGpValidParams<K>,
        x: Mat<f64>,
        y: &[S],
        z: Mat<f64>,
    ) -> Result<Self, GpError> {
        let ym = rows_to_mat(y, None, "training targets")?;
        if ym.nrows() != x.nrows() {
            return Err(GpError::InvalidData(format!(
                "{} input rows but {} target rows",
                x.nrows(),
                ym.nrows()
            )));
        }
        let (yn, y_mean, y_std) = normalise(&ym, params.normalize_y());
        let d = BoundData::new(
            z.as_ref(),
            x.as_ref(),
            yn.as_ref(),
            params.kmm_jitter(),
            params.jitter(),
        );
        let (params, report) = if params.optimize() {
            let (kernel, noise, rep) = optimise(&params, &d)?;
            (params.with_fitted(kernel, noise), Some(rep))
        } else {
            (params, None)
        };
        let s = params.noise_std().powi(2);
        let f = Factors::new(&params.kernel(), s, &d)?;
        let bound = f.bound(s, &d);
        let loo = loo_latent(&f, s);
        let mut psi_raw = Mat::zeros(z.nrows(), z.nrows());
        let mut b_raw = Mat::zeros(z.nrows(), yn.ncols());
        let par = faer::get_global_parallelism();
        faer::linalg::matmul::matmul(
            psi_raw.as_mut(),
            Accum::Replace,
            f.kmn.as_ref(),
            f.kmn.transpose(),
            1.0,
            par,
        );
        faer::linalg::matmul::matmul(
            b_raw.as_mut(),
            Accum::Replace,
            f.kmn.as_ref(),
            yn.as_ref(),
            1.0,
            par,
        );
        let sm = Summary {
            z,
            psi_raw,
            b_raw,
            kmm_added: f.kmm_added,
        };
        let mut model = Self::from_summary(params, sm, y_mean, y_std)?;
        model.n_train = x.nrows();
        model.bound = bound;
        model.loo = loo;
        model.report = report;
        Ok(model)
    }
}

/// Leave-one-out latent variances at the training inputs under the model the
/// bound fits, `y ~ N(0, Q_nn + σ_n² I)` (GPML Eq. 5.12: the LOO variance of
/// `y_i` is `1 / [Σ⁻¹]_ii`, with `[Σ⁻¹]_ii = s⁻¹ − s⁻² |L_B⁻¹ a_i|²`, `a_i` the
/// i-th column of `A₀`), minus `s`, plus the Nyström gap `k_ii − q_ii` that the
/// predictive variance also carries.
fn loo_latent(f: &Factors, s: f64) -> Vec<f64> {
    let mut c = f.a0.clone();
    f.lb.solve_l_in_place(&mut c);
    (0..c.ncols())
        .map(|i| {
            let q: f64 = f.a0.col_as_slice(i).iter().map(|v| v * v).sum();
            let r: f64 = c.col_as_slice(i).iter().map(|v| v * v).sum();
            let kii = f.knn_diag[i];
            let prec = 1.0 / s - r / (s * s);
            let var_y = if prec > 0.0 {
                1.0 / prec
            } else {
                f64::INFINITY
            };
            (var_y - s + (kii - q).max(0.0)).max(0.0)
        })
        .collect()
}

/// Penalty weight outside the log box (as [`super::regression`]).
const PENALTY: f64 = 10.0;

/// Minimise `−F` (+ box penalty) over the free log hyper-parameters.
struct NegBound<'a, 'b, K: Kernel> {
    params: &'a SparseGpValidParams<K>,
    data: &'a BoundData<'b>,
    /// Best point seen inside the box: (θ, F).
    best: Option<(Vec<f64>, f64)>,
    initial: Option<f64>,
}

impl<K: Kernel> NegBound<'_, '_, K> {
    fn split(&self, theta: &[f64]) -> Result<(K, f64), GpError> {
        let mut k = self.params.kernel();
        let nk = k.log_params().len();
        k.set_log_params(&theta[..nk])?;
        let ln = if self.params.optimize_noise() {
            theta[nk]
        } else {
            self.params.noise_std().ln()
        };
        Ok((k, ln.exp()))
    }

    fn eval(&mut self, theta: &[f64]) -> Result<(f64, Vec<f64>), GpError> {
        let (k, noise) = self.split(theta)?;
        let s = noise * noise;
        let f = Factors::new(&k, s, self.data)?;
        let bound = f.bound(s, self.data);
        let mut grad: Vec<f64> = f.gradient(&k, s, self.data).iter().map(|g| -g).collect();
        if !self.params.optimize_noise() {
            grad.pop();
        }
        let mut cost = -bound;
        let (lo, hi) = self.params.log_bounds();
        for (t, g) in theta.iter().zip(grad.iter_mut()) {
            let over = if *t > hi {
                t - hi
            } else if *t < lo {
                t - lo
            } else {
                0.0
            };
            cost += 0.5 * PENALTY * over * over;
            *g += PENALTY * over;
        }
        if !cost.is_finite() || grad.iter().any(|g| !g.is_finite()) {
            return Err(GpError::Optimizer("non-finite bound".into()));
        }
        self.initial.get_or_insert(bound);
        let inside = theta.iter().all(|t| *t >= lo && *t <= hi);
        let better = self.best.as_ref().is_none_or(|(_, b)| bound > *b);
        if better && (inside || self.best.is_none()) {
            self.best = Some((theta.to_vec(), bound));
        }
        Ok((cost, grad))
    }
}

fn optimise<K: Kernel>(
    params: &SparseGpValidParams<K>,
    data: &BoundData<'_>,
) -> Result<(K, f64, OptimizerReport), GpError> {
    let mut theta0 = params.kernel().log_params();
    if params.optimize_noise() {
        theta0.push(params.noise_std().ln());
    }
    let mut problem = NegBound {
        params,
        data,
        best: None,
        initial: None,
    };
    let settings = LbfgsSettings {
        max_iters: params.max_iters() as usize,
        grad_tol: params.grad_tol(),
        ..LbfgsSettings::default()
    };
    let result = minimize(|t: &[f64]| problem.eval(t), &theta0, &settings)
        .map_err(|e| GpError::Optimizer(format!("at the initial hyper-parameters: {e}")))?;
    let initial = problem.initial.unwrap_or(f64::NAN);
    let (theta, bound) = problem.best.clone().unwrap_or((theta0, initial));
    let (kernel, noise) = problem.split(&theta)?;
    Ok((
        kernel,
        noise,
        OptimizerReport {
            method: "L-BFGS on the Titsias (2009) collapsed bound (spair gp::lbfgs)".into(),
            iterations: result.iterations as u64,
            evaluations: result.evaluations as u64,
            initial_lml: initial,
            final_lml: bound,
            termination: result.termination.to_string(),
        },
    ))
}

impl<K: Kernel> SparseGp<K> {
    /// Predictive means and latent variances at the rows of `xs` (module docs).
    pub fn predict<R: AsRef<[f64]>>(&self, xs: &[R]) -> Result<Prediction, GpError> {
        let xs = rows_to_mat(xs, Some(self.z.ncols()), "test inputs")?;
        Ok(self.predict_mat(xs.as_ref()))
    }

    /// Prediction at one input: means (original units) and the normalised
    /// latent variance (as [`SparseGp::predict`], without matrix temporaries:
    /// `O(m d + m²)`).
    pub fn predict_one(&self, x: &[f64]) -> Result<(Vec<f64>, f64), GpError> {
        let d = self.z.ncols();
        if x.len() != d {
            return Err(GpError::InvalidData(format!(
                "test input has {} features, the model expects {d}",
                x.len()
            )));
        }
        if let Some(j) = x.iter().position(|v| !v.is_finite()) {
            return Err(GpError::InvalidData(format!(
                "test input column {j} is not finite ({})",
                x[j]
            )));
        }
        let kernel = self.params.kernel();
        let sx: f64 = x.iter().map(|v| v * v).sum();
        let mut a: Vec<f64> = self
            .z_rows
            .chunks_exact(d)
            .zip(&self.z_sq)
            .map(|(z, zs)| {
                let dot: f64 = z.iter().zip(x).map(|(p, q)| p * q).sum();
                kernel.eval_products(dot, sx, *zs)
            })
            .collect();
        let mean = (0..self.y_mean.len())
            .map(|c| {
                let mu: f64 = a
                    .iter()
                    .zip(self.w.col_as_slice(c))
                    .map(|(k, w)| k * w)
                    .sum();
                mu * self.y_std[c] + self.y_mean[c]
            })
            .collect();
        forward_substitute(self.l.l(), &mut a);
        let q: f64 = a.iter().map(|v| v * v).sum();
        forward_substitute(self.lb.l(), &mut a);
        let r: f64 = a.iter().map(|v| v * v).sum();
        Ok((mean, (kernel.eval_products(sx, sx, sx) - q + r).max(0.0)))
    }

    fn predict_mat(&self, xs: MatRef<'_, f64>) -> Prediction {
        let t = xs.nrows();
        let p = self.y_mean.len();
        let kernel = self.params.kernel();
        let ip = InnerProducts::cross_with_norms(xs, self.z.as_ref(), self.z_sq.clone());
        let ks = kernel.matrix_from(&ip); // t × m
        let mut mu = Mat::zeros(t, p);
        let par = faer::get_global_parallelism();
        faer::linalg::matmul::matmul(
            mu.as_mut(),
            Accum::Replace,
            ks.as_ref(),
            self.w.as_ref(),
            1.0,
            par,
        );
        let mut a = ks.transpose().to_owned(); // m × t
        self.l.solve_l_in_place(&mut a);
        let mut c = a.clone();
        self.lb.solve_l_in_place(&mut c);
        let kss = kernel.diag(xs);
        let variance: Vec<f64> = (0..t)
            .map(|j| {
                let q: f64 = a.col_as_slice(j).iter().map(|v| v * v).sum();
                let r: f64 = c.col_as_slice(j).iter().map(|v| v * v).sum();
                (kss[j] - q + r).max(0.0)
            })
            .collect();
        let mean = (0..t)
            .map(|i| {
                (0..p)
                    .map(|k| mu[(i, k)] * self.y_std[k] + self.y_mean[k])
                    .collect()
            })
            .collect();
        let variance_original = variance
            .iter()
            .map(|v| self.y_std.iter().map(|sd| v * sd * sd).collect())
            .collect();
        Prediction {
            mean,
            variance,
            noise_variance: self.params.noise_std().powi(2),
            variance_original,
        }
    }

    /// Leave-one-out latent variances at the training inputs, normalised
    /// scale, computed at fit time (see `loo_latent`: GPML Eq. 5.12 under the
    /// bound's model `Q_nn + σ_n² I`, plus the Nyström gap).
    pub fn loo_variances(&self) -> &[f64] {
        &self.loo
    }

    /// Whether a normalised latent variance is below τ.
    pub fn is_confident(&self, variance: f64) -> bool {
        variance < self.params.variance_threshold()
    }

    /// The collapsed bound `F` at the fitted hyper-parameters (normalised
    /// outputs); `≤` the exact log marginal likelihood.
    pub fn bound(&self) -> f64 {
        self.bound
    }

    /// The fitted (or fixed) parameters.
    pub fn params(&self) -> &SparseGpValidParams<K> {
        &self.params
    }

    /// The fitted kernel.
    pub fn kernel(&self) -> K {
        self.params.kernel()
    }

    /// The fitted noise standard deviation (normalised units).
    pub fn noise_std(&self) -> f64 {
        self.params.noise_std()
    }

    /// The optimiser's report, when the hyper-parameters were optimised.
    pub fn optimizer_report(&self) -> Option<&OptimizerReport> {
        self.report.as_ref()
    }

    /// The inducing inputs, one row each.
    pub fn inducing_inputs(&self) -> Vec<Vec<f64>> {
        mat_to_rows(&self.z)
    }

    /// Number of inducing inputs m.
    pub fn n_inducing(&self) -> usize {
        self.z.nrows()
    }

    /// Number of training samples n.
    pub fn n_train(&self) -> usize {
        self.n_train
    }

    /// Input dimension.
    pub fn input_dim(&self) -> usize {
        self.z.ncols()
    }

    /// Output means and standard deviations used for normalisation.
    pub fn normalisation(&self) -> (&[f64], &[f64]) {
        (&self.y_mean, &self.y_std)
    }
}

#[cfg(test)]
mod tests;
