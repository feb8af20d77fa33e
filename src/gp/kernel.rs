//! Covariance functions (GPML ch. 4) and their gradients with respect to the log
//! hyper-parameters (GPML § 5.4.1).
//!
//! Both kernels here, and every dot-product or isotropic stationary kernel, are a
//! function of the inner product `x·x'` and the squared norms `|x|²`, `|x'|²` alone
//! (`|x − x'|² = |x|² + |x'|² − 2 x·x'`). The [`Kernel`] trait is built on that: a
//! kernel supplies its value and gradient from `(x·x', |x|², |x'|²)`, and gram
//! matrices are obtained from one matrix product `X Xᵀ` ([`InnerProducts`]), which
//! is computed once and reused across every hyper-parameter value tried by the
//! optimiser. With 600-dimensional inputs this is what makes fitting fast.

use super::GpError;
use faer::{Accum, Mat, MatRef};
use rayon::prelude::*;
use serde::{de::DeserializeOwned, Deserialize, Serialize};

/// Inner products `G = X Yᵀ` and squared row norms of `X` and `Y`, the sufficient
/// statistics of every [`Kernel`].
#[derive(Debug, Clone)]
pub struct InnerProducts {
    /// `G[i, j] = x_i · y_j`.
    pub dot: Mat<f64>,
    /// `|x_i|²`.
    pub sq_norm_x: Vec<f64>,
    /// `|y_j|²`.
    pub sq_norm_y: Vec<f64>,
}

fn sq_norms(x: MatRef<'_, f64>) -> Vec<f64> {
    let mut out = vec![0.0; x.nrows()];
    for j in 0..x.ncols() {
        for (i, o) in out.iter_mut().enumerate() {
            let v = x[(i, j)];
            *o += v * v;
        }
    }
    out
}

impl InnerProducts {
    /// Statistics of `X` with itself (for gram matrices), one `X Xᵀ` product.
    pub fn new(x: MatRef<'_, f64>) -> Self {
        let n = x.nrows();
        let mut dot = Mat::zeros(n, n);
        faer::linalg::matmul::matmul(
            dot.as_mut(),
            Accum::Replace,
            x,
            x.transpose(),
            1.0,
            faer::get_global_parallelism(),
        );
        // Symmetrise exactly (the product is symmetric up to rounding).
        for j in 0..n {
            for i in 0..j {
                let v = dot[(i, j)];
                dot[(j, i)] = v;
            }
        }
        let sq = (0..n).map(|i| dot[(i, i)]).collect::<Vec<_>>();
        Self {
            dot,
            sq_norm_x: sq.clone(),
            sq_norm_y: sq,
        }
    }

    /// Statistics between test rows `X*` and training rows `X` (`G = X* Xᵀ`).
    pub fn cross(xs: MatRef<'_, f64>, x: MatRef<'_, f64>) -> Self {
        Self::cross_with_norms(xs, x, sq_norms(x))
    }

    /// [`InnerProducts::cross`] with the training rows' squared norms already
    /// known (models keep them, so that a prediction costs `O(m n d)` only once).
    pub fn cross_with_norms(xs: MatRef<'_, f64>, x: MatRef<'_, f64>, sq_norm_x: Vec<f64>) -> Self {
        let mut dot = Mat::zeros(xs.nrows(), x.nrows());
        faer::linalg::matmul::matmul(
            dot.as_mut(),
            Accum::Replace,
            xs,
            x.transpose(),
            1.0,
            faer::get_global_parallelism(),
        );
        Self {
            dot,
            sq_norm_x: sq_norms(xs),
            sq_norm_y: sq_norm_x,
        }
    }
}

/// Squared norms of the rows of `x`.
pub fn row_sq_norms(x: MatRef<'_, f64>) -> Vec<f64> {
    sq_norms(x)
}

/// A covariance function `k(x, x')` with hyper-parameters held on a log scale.
///
/// Implementors give the value and gradient as a function of `(x·x', |x|², |x'|²)`;
/// everything else (single values, gram and cross-covariance matrices, gradient
/// matrices, and the trace contractions of GPML Eq. 5.9) is provided.
pub trait Kernel: Clone + std::fmt::Debug + Send + Sync + Serialize + DeserializeOwned {
    /// Name written into model files (checked on load; serialised kernels carry it
    /// as a `"kernel"` tag).
    const NAME: &'static str;

    /// Names of the log hyper-parameters, in [`Kernel::log_params`] order.
    fn param_names(&self) -> Vec<&'static str>;

    /// The hyper-parameters on a log scale (e.g. `[log ℓ, log σ_f]`).
    fn log_params(&self) -> Vec<f64>;

    /// Set the hyper-parameters from their logs; checks length and finiteness.
    fn set_log_params(&mut self, p: &[f64]) -> Result<(), GpError>;

    /// `k` from the inner product and the squared norms of the two inputs.
    fn eval_products(&self, dot: f64, sq_x: f64, sq_y: f64) -> f64;

    /// `∂k/∂ log θ_j` for every hyper-parameter, written to `out` (length
    /// [`Kernel::log_params`]`.len()`).
    fn gradient_products(&self, dot: f64, sq_x: f64, sq_y: f64, out: &mut [f64]);

    /// Checks the hyper-parameters (positive and finite).
    fn validate(&self) -> Result<(), GpError>;

    /// `k(x, y)`.
    fn value(&self, x: &[f64], y: &[f64]) -> f64 {
        let dot = x.iter().zip(y).map(|(a, b)| a * b).sum();
        let sx = x.iter().map(|a| a * a).sum();
        let sy = y.iter().map(|a| a * a).sum();
        self.eval_products(dot, sx, sy)
    }

    /// `∂k(x, y)/∂ log θ` (GPML § 5.4.1).
    fn value_gradient(&self, x: &[f64], y: &[f64]) -> Vec<f64> {
        let dot = x.iter().zip(y).map(|(a, b)| a * b).sum();
        let sx = x.iter().map(|a| a * a).sum();
        let sy = y.iter().map(|a| a * a).sum();
        let mut g = vec![0.0; self.log_params().len()];
        self.gradient_products(dot, sx, sy, &mut g);
        g
    }

    /// Matrix `K[i, j] = k(x_i, y_j)` from precomputed statistics (columns filled
    /// in parallel).
    fn matrix_from(&self, ip: &InnerProducts) -> Mat<f64> {
        let mut k = Mat::zeros(ip.dot.nrows(), ip.dot.ncols());
        k.as_mut()
            .par_col_iter_mut()
            .enumerate()
            .for_each(|(j, mut col)| {
                let dj = ip.dot.col(j);
                let sy = ip.sq_norm_y[j];
                for i in 0..col.nrows() {
                    col[i] = self.eval_products(dj[i], ip.sq_norm_x[i], sy);
                }
            });
        k
    }

    /// Gram matrix `K(X, X)` of the rows of `x` (GPML Eq. 2.19 notation).
    fn gram(&self, x: MatRef<'_, f64>) -> Mat<f64> {
        self.matrix_from(&InnerProducts::new(x))
    }

    /// Cross-covariance `K(X*, X)` between the rows of `xs` and those of `x`.
    fn cross(&self, xs: MatRef<'_, f64>, x: MatRef<'_, f64>) -> Mat<f64> {
        self.matrix_from(&InnerProducts::cross(xs, x))
    }

    /// Prior variances `k(x_i, x_i)`.
    fn diag(&self, x: MatRef<'_, f64>) -> Vec<f64> {
        sq_norms(x)
            .into_iter()
            .map(|s| self.eval_products(s, s, s))
            .collect()
    }

    /// Gradient matrices `∂K/∂ log θ_j`, one per hyper-parameter.
    fn gram_gradient(&self, x: MatRef<'_, f64>) -> Vec<Mat<f64>> {
        let ip = InnerProducts::new(x);
        let n = x.nrows();
        let p = self.log_params().len();
        let mut out = vec![Mat::zeros(n, n); p];
        let mut g = vec![0.0; p];
        for j in 0..n {
            for i in 0..n {
                self.gradient_products(ip.dot[(i, j)], ip.sq_norm_x[i], ip.sq_norm_y[j], &mut g);
                for (m, gv) in out.iter_mut().zip(&g) {
                    m[(i, j)] = *gv;
                }
            }
        }
        out
    }

    /// The contractions `Σ_ij W_ij ∂K_ij/∂ log θ_j = tr(W ∂K/∂ log θ_j)` for a
    /// symmetric `W`, without forming the gradient matrices (GPML Eq. 5.9 with
    /// `W = ααᵀ − K⁻¹`). Columns are processed in parallel.
    fn contract_gradient(&self, ip: &InnerProducts, w: &Mat<f64>) -> Vec<f64> {
        let p = self.log_params().len();
        w.as_ref()
            .par_col_iter()
            .enumerate()
            .map(|(j, wj)| {
                let mut acc = vec![0.0; p];
                let mut g = vec![0.0; p];
                let dj = ip.dot.col(j);
                for i in 0..wj.nrows() {
                    self.gradient_products(dj[i], ip.sq_norm_x[i], ip.sq_norm_y[j], &mut g);
                    for (a, gv) in acc.iter_mut().zip(&g) {
                        *a += wj[i] * gv;
                    }
                }
                acc
            })
            .reduce(
                || vec![0.0; p],
                |mut a, b| {
                    for (x, y) in a.iter_mut().zip(&b) {
                        *x += y;
                    }
                    a
                },
            )
    }

    /// [`Kernel::contract_gradient`] when the noise-free gram `k` at the same
    /// statistics is at hand; kernels override it to reuse `k` (no exponentials
    /// recomputed). The default ignores `k`.
    fn contract_gradient_with_gram(
        &self,
        ip: &InnerProducts,
        k: &Mat<f64>,
        w: &Mat<f64>,
    ) -> Vec<f64> {
        let _ = k;
        self.contract_gradient(ip, w)
    }
}

fn check_positive(name: &'static str, v: f64) -> Result<(), GpError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(GpError::InvalidParam {
            name,
            value: v,
            reason: "must be finite and > 0",
        })
    }
}

fn check_log_params(p: &[f64], n: usize) -> Result<(), GpError> {
    if p.len() != n {
        return Err(GpError::InvalidData(format!(
            "kernel expects {n} log hyper-parameters, got {}",
            p.len()
        )));
    }
    if let Some(v) = p.iter().find(|v| !v.is_finite()) {
        return Err(GpError::InvalidParam {
            name: "log hyper-parameter",
            value: *v,
            reason: "must be finite",
        });
    }
    Ok(())
}

/// Linear (dot-product) kernel `k(x, x') = σ_b² + σ_v² x·x'` (GPML Eq. 4.21 with
/// an offset; Bayesian linear regression with a bias, § 2.1).
///
/// Log hyper-parameters: `[log σ_b, log σ_v]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "KernelRepr", into = "KernelRepr")]
pub struct Linear {
    /// Bias standard deviation σ_b.
    pub bias_std: f64,
    /// Weight standard deviation σ_v.
    pub weight_std: f64,
}

impl Linear {
    /// `σ_b² + σ_v² x·x'`.
    pub fn new(bias_std: f64, weight_std: f64) -> Self {
        Self {
            bias_std,
            weight_std,
        }
    }
}

impl Default for Linear {
    /// σ_b = σ_v = 1.
    fn default() -> Self {
        Self::new(1.0, 1.0)
    }
}

impl Kernel for Linear {
    const NAME: &'static str = "linear";

    fn param_names(&self) -> Vec<&'static str> {
        vec!["log_bias_std", "log_weight_std"]
    }

    fn log_params(&self) -> Vec<f64> {
        vec![self.bias_std.ln(), self.weight_std.ln()]
    }

    fn set_log_params(&mut self, p: &[f64]) -> Result<(), GpError> {
        check_log_params(p, 2)?;
        self.bias_std = p[0].exp();
        self.weight_std = p[1].exp();
        Ok(())
    }

    fn eval_products(&self, dot: f64, _sq_x: f64, _sq_y: f64) -> f64 {
        self.bias_std * self.bias_std + self.weight_std * self.weight_std * dot
    }

    fn gradient_products(&self, dot: f64, _sq_x: f64, _sq_y: f64, out: &mut [f64]) {
        out[0] = 2.0 * self.bias_std * self.bias_std;
        out[1] = 2.0 * self.weight_std * self.weight_std * dot;
    }

    fn validate(&self) -> Result<(), GpError> {
        check_positive("bias_std", self.bias_std)?;
        check_positive("weight_std", self.weight_std)
    }
}

/// Isotropic squared-exponential kernel
/// `k(x, x') = σ_f² exp(−|x − x'|² / (2ℓ²))` (GPML Eq. 2.31 / 4.9).
///
/// Log hyper-parameters: `[log ℓ, log σ_f]`; gradients (GPML Eq. 5.9 inputs)
/// `∂k/∂ log ℓ = k |x − x'|² / ℓ²`, `∂k/∂ log σ_f = 2k`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "KernelRepr", into = "KernelRepr")]
pub struct SquaredExponential {
    /// Length-scale ℓ.
    pub length_scale: f64,
    /// Signal standard deviation σ_f.
    pub signal_std: f64,
}

impl SquaredExponential {
    /// `σ_f² exp(−r²/(2ℓ²))`.
    pub fn new(length_scale: f64, signal_std: f64) -> Self {
        Self {
            length_scale,
            signal_std,
        }
    }

    fn sq_dist(dot: f64, sq_x: f64, sq_y: f64) -> f64 {
        (sq_x + sq_y - 2.0 * dot).max(0.0)
    }
}

impl Default for SquaredExponential {
    /// ℓ = σ_f = 1 (scikit-learn's `RBF()` default length-scale).
    fn default() -> Self {
        Self::new(1.0, 1.0)
    }
}

impl Kernel for SquaredExponential {
    const NAME: &'static str = "squared_exponential";

    fn param_names(&self) -> Vec<&'static str> {
        vec!["log_length_scale", "log_signal_std"]
    }

    fn log_params(&self) -> Vec<f64> {
        vec![self.length_scale.ln(), self.signal_std.ln()]
    }

    fn set_log_params(&mut self, p: &[f64]) -> Result<(), GpError> {
        check_log_params(p, 2)?;
        self.length_scale = p[0].exp();
        self.signal_std = p[1].exp();
        Ok(())
    }

    fn eval_products(&self, dot: f64, sq_x: f64, sq_y: f64) -> f64 {
        let r2 = Self::sq_dist(dot, sq_x, sq_y);
        self.signal_std
            * self.signal_std
            * (-r2 / (2.0 * self.length_scale * self.length_scale)).exp()
    }

    fn gradient_products(&self, dot: f64, sq_x: f64, sq_y: f64, out: &mut [f64]) {
        let r2 = Self::sq_dist(dot, sq_x, sq_y);
        let l2 = self.length_scale * self.length_scale;
        let k = self.signal_std * self.signal_std * (-r2 / (2.0 * l2)).exp();
        out[0] = k * r2 / l2;
        out[1] = 2.0 * k;
    }

    fn validate(&self) -> Result<(), GpError> {
        check_positive("length_scale", self.length_scale)?;
        check_positive("signal_std", self.signal_std)
    }

    fn diag(&self, x: MatRef<'_, f64>) -> Vec<f64> {
        vec![self.signal_std * self.signal_std; x.nrows()]
    }

    /// `Σ W K r²/ℓ²` and `2 Σ W K`, reusing `K`.
    fn contract_gradient_with_gram(
        &self,
        ip: &InnerProducts,
        k: &Mat<f64>,
        w: &Mat<f64>,
    ) -> Vec<f64> {
        let l2 = self.length_scale * self.length_scale;
        let (a, b) = w
            .as_ref()
            .par_col_iter()
            .enumerate()
            .map(|(j, wj)| {
                let (kj, dj) = (k.col(j), ip.dot.col(j));
                let sy = ip.sq_norm_y[j];
                let (mut a, mut b) = (0.0, 0.0);
                for i in 0..wj.nrows() {
                    let wk = wj[i] * kj[i];
                    a += wk * Self::sq_dist(dj[i], ip.sq_norm_x[i], sy);
                    b += wk;
                }
                (a, b)
            })
            .reduce(|| (0.0, 0.0), |x, y| (x.0 + y.0, x.1 + y.1));
        vec![a / l2, 2.0 * b]
    }
}

/// Serialised form of the kernels: a `kernel` tag naming the type, then the
/// hyper-parameters. The tag is checked before the fields, so that a file holding
/// another kernel is refused with a message naming both.
#[derive(Serialize, Deserialize)]
struct KernelRepr {
    kernel: String,
    #[serde(flatten)]
    params: std::collections::BTreeMap<String, f64>,
}

/// Why a stored kernel does not deserialise.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KernelReprError {
    /// The file holds another kernel.
    #[error("kernel is `{found}`, expected `{expected}`")]
    Kind {
        /// The stored kernel's name.
        found: String,
        /// The kernel asked for.
        expected: &'static str,
    },
    /// A hyper-parameter is missing.
    #[error("`{kernel}` kernel: missing field `{field}`")]
    MissingField {
        /// The kernel.
        kernel: &'static str,
        /// The missing field.
        field: &'static str,
    },
}

fn from_repr(
    r: KernelRepr,
    name: &'static str,
    fields: &[&'static str],
) -> Result<Vec<f64>, KernelReprError> {
    if r.kernel != name {
        return Err(KernelReprError::Kind {
            found: r.kernel,
            expected: name,
        });
    }
    fields
        .iter()
        .map(|f| {
            r.params
                .get(*f)
                .copied()
                .ok_or(KernelReprError::MissingField {
                    kernel: name,
                    field: f,
                })
        })
        .collect()
}

impl From<Linear> for KernelRepr {
    fn from(k: Linear) -> Self {
        Self {
            kernel: Linear::NAME.into(),
            params: [
                ("bias_std".to_string(), k.bias_std),
                ("weight_std".to_string(), k.weight_std),
            ]
            .into_iter()
            .collect(),
        }
    }
}

impl TryFrom<KernelRepr> for Linear {
    type Error = KernelReprError;
    fn try_from(r: KernelRepr) -> Result<Self, KernelReprError> {
        let v = from_repr(r, Self::NAME, &["bias_std", "weight_std"])?;
        Ok(Self::new(v[0], v[1]))
    }
}

impl From<SquaredExponential> for KernelRepr {
    fn from(k: SquaredExponential) -> Self {
        Self {
            kernel: SquaredExponential::NAME.into(),
            params: [
                ("length_scale".to_string(), k.length_scale),
                ("signal_std".to_string(), k.signal_std),
            ]
            .into_iter()
            .collect(),
        }
    }
}

impl TryFrom<KernelRepr> for SquaredExponential {
    type Error = KernelReprError;
    fn try_from(r: KernelRepr) -> Result<Self, KernelReprError> {
        let v = from_repr(r, Self::NAME, &["length_scale", "signal_std"])?;
        Ok(Self::new(v[0], v[1]))
    }
}

/// Refuse a stored model whose kernel is not `K` (model files name their kernel).
pub fn check_kernel_name<K: Kernel>(stored: &str) -> Result<(), GpError> {
    if stored == K::NAME {
        Ok(())
    } else {
        Err(GpError::InconsistentModel(format!(
            "model uses kernel `{stored}`, expected `{}`",
            K::NAME
        )))
    }
}
