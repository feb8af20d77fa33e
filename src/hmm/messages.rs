//! Log-space message passing for an HMM with VAR emissions (Fox et al. 2011,
//! blocked sampler of §IV; Rabiner 1989 for the forward/Viterbi recursions).
//!
//! With `ℓ_t(k)` the emission log-likelihood of sample `t` under state `k`:
//! - backward messages `log m_t(j) = logsumexp_k [log π_jk + ℓ_t(k) + log m_{t+1}(k)]`,
//!   `log m_n = 0`: O(n·L²);
//! - forward sampling `z_0 ∝ π_0(k) e^{ℓ_0(k)} m_1(k)`,
//!   `z_t ∝ π_{z_{t−1} k} e^{ℓ_t(k)} m_{t+1}(k)`;
//! - `log p(y) = logsumexp_k [log π_0(k) + ℓ_0(k) + log m_1(k)]`.
//!
//! Each log-sum-exp over `k` subtracts one shared maximum of
//! `b_k = ℓ_t(k) + log m_{t+1}(k)` and multiplies the row of π (probability space)
//! with `exp(b_k − max)`: exact log-sum-exp with L exponentials per time step. If a
//! row's sum underflows, that row is recomputed with its own maximum, so no
//! probability is ever clamped; impossible transitions stay exactly −∞.

use super::design::Design;
use super::random::sample_log_weights;
use super::NumericsError;
use nalgebra::DMatrix;
use rand::Rng;

/// Emission parameters of one state prepared for fast evaluation:
/// `ℓ(y | ȳ) = c − ½‖L⁻¹(y − A ȳ)‖²`, `c = −½(d log 2π + log|Σ|)`.
#[derive(Debug, Clone)]
pub struct Emission {
    /// d.
    pub d: usize,
    /// p.
    pub p: usize,
    /// A, row-major d×p.
    pub a: Vec<f64>,
    /// Lower Cholesky factor of Σ, row-major d×d.
    pub l: Vec<f64>,
    /// 1 / diag(L), so the substitution multiplies instead of dividing.
    pub inv_diag: Vec<f64>,
    /// Normalising constant c.
    pub log_norm: f64,
}

impl Emission {
    /// Prepare from A (d×p) and the lower Cholesky factor of Σ.
    pub fn new(a: &DMatrix<f64>, sigma_l: &DMatrix<f64>) -> Self {
        let (d, p) = a.shape();
        let mut av = Vec::with_capacity(d * p);
        for i in 0..d {
            for j in 0..p {
                av.push(a[(i, j)]);
            }
        }
        let mut lv = Vec::with_capacity(d * d);
        for i in 0..d {
            for j in 0..d {
                lv.push(sigma_l[(i, j)]);
            }
        }
        let log_det: f64 = 2.0 * (0..d).map(|i| sigma_l[(i, i)].ln()).sum::<f64>();
        Self {
            d,
            p,
            a: av,
            l: lv,
            inv_diag: (0..d).map(|i| 1.0 / sigma_l[(i, i)]).collect(),
            log_norm: -0.5 * (d as f64 * (2.0 * std::f64::consts::PI).ln() + log_det),
        }
    }

    /// Log-likelihood of target `y` given regressor `x`; `scratch` holds d values.
    #[inline]
    pub fn loglik(&self, y: &[f64], x: &[f64], scratch: &mut [f64]) -> f64 {
        let (d, p) = (self.d, self.p);
        let mut quad = 0.0;
        for i in 0..d {
            let row = &self.a[i * p..(i + 1) * p];
            let mut r = y[i];
            for j in 0..p {
                r -= row[j] * x[j];
            }
            // Forward substitution L v = r.
            let lrow = &self.l[i * d..(i + 1) * d];
            for j in 0..i {
                r -= lrow[j] * scratch[j];
            }
            let v = r * self.inv_diag[i];
            scratch[i] = v;
            quad += v * v;
        }
        self.log_norm - 0.5 * quad
    }
}

/// Transition model in both probability and log space (L×L row-major, rows = from).
#[derive(Debug, Clone)]
pub struct Transitions {
    /// Number of states L.
    pub l: usize,
    /// π_jk.
    pub pi: Vec<f64>,
    /// log π_jk (−∞ where π_jk = 0).
    pub log_pi: Vec<f64>,
    /// log π_0(k), the initial distribution.
    pub log_pi0: Vec<f64>,
}

impl Transitions {
    /// From log-probabilities.
    pub fn from_log(l: usize, log_pi: Vec<f64>, log_pi0: Vec<f64>) -> Self {
        let pi = log_pi.iter().map(|v| v.exp()).collect();
        Self {
            l,
            pi,
            log_pi,
            log_pi0,
        }
    }
}

/// Fill `ll` (n×L row-major) with `ℓ_t(k)` for all samples and states.
pub fn emission_logliks(design: &Design, states: &[Emission], ll: &mut Vec<f64>) {
    let l = states.len();
    ll.clear();
    ll.resize(design.n * l, 0.0);
    let mut scratch = vec![0.0; design.d];
    for t in 0..design.n {
        let (y, x) = (design.y(t), design.x(t));
        let row = &mut ll[t * l..(t + 1) * l];
        for (k, s) in states.iter().enumerate() {
            row[k] = s.loglik(y, x, &mut scratch);
        }
    }
}

/// Backward messages: fills `msg` ((n+1)×L) with `log m_t(j)`; returns `log p(y)`.
pub fn backward(tr: &Transitions, ll: &[f64], n: usize, msg: &mut Vec<f64>) -> f64 {
    let l = tr.l;
    msg.clear();
    msg.resize((n + 1) * l, 0.0);
    let mut b = vec![0.0; l];
    let mut e = vec![0.0; l];
    for t in (1..n).rev() {
        let (head, tail) = msg.split_at_mut((t + 1) * l);
        let next = &tail[..l];
        let cur = &mut head[t * l..(t + 1) * l];
        let llt = &ll[t * l..(t + 1) * l];
        let mut mx = f64::NEG_INFINITY;
        for k in 0..l {
            b[k] = llt[k] + next[k];
            mx = mx.max(b[k]);
        }
        for k in 0..l {
            e[k] = (b[k] - mx).exp();
        }
        for j in 0..l {
            let row = &tr.pi[j * l..(j + 1) * l];
            let s: f64 = row.iter().zip(&e).map(|(p, e)| p * e).sum();
            cur[j] = if s > 0.0 {
                mx + s.ln()
            } else {
                // Underflow or truly impossible: exact log-sum-exp for this row, with
                // its own maximum (terms more than ~745 below it contribute exactly 0).
                let lrow = &tr.log_pi[j * l..(j + 1) * l];
                let mut row_max = f64::NEG_INFINITY;
                for k in 0..l {
                    row_max = row_max.max(lrow[k] + b[k]);
                }
                if row_max == f64::NEG_INFINITY {
                    f64::NEG_INFINITY
                } else {
                    let mut acc = 0.0;
                    for k in 0..l {
                        let v = lrow[k] + b[k] - row_max;
                        if v > -746.0 {
                            acc += v.exp();
                        }
                    }
                    row_max + acc.ln()
                }
            };
        }
    }
    let first: Vec<f64> = (0..l)
        .map(|k| tr.log_pi0[k] + ll[k] + if n > 1 { msg[l + k] } else { 0.0 })
        .collect();
    super::random::log_sum_exp(&first)
}

/// Draw a state sequence from `p(z | y, θ)` given backward messages.
pub fn sample_states<R: Rng + ?Sized>(
    rng: &mut R,
    tr: &Transitions,
    ll: &[f64],
    msg: &[f64],
    n: usize,
    z: &mut Vec<usize>,
) -> Result<(), NumericsError> {
    let l = tr.l;
    z.clear();
    let mut w = vec![0.0; l];
    for t in 0..n {
        let next = if t + 1 < n {
            &msg[(t + 1) * l..(t + 2) * l]
        } else {
            &msg[n * l..(n + 1) * l]
        };
        for k in 0..l {
            let prior = if t == 0 {
                tr.log_pi0[k]
            } else {
                tr.log_pi[z[t - 1] * l + k]
            };
            w[k] = prior + ll[t * l + k] + next[k];
        }
        let k = sample_log_weights(rng, &w).ok_or(NumericsError::ZeroProbability(t))?;
        z.push(k);
    }
    Ok(())
}

/// Most likely state sequence (Viterbi in log space) and its log joint.
pub fn viterbi(tr: &Transitions, ll: &[f64], n: usize) -> (Vec<usize>, f64) {
    let l = tr.l;
    if n == 0 {
        return (Vec::new(), 0.0);
    }
    let mut delta: Vec<f64> = (0..l).map(|k| tr.log_pi0[k] + ll[k]).collect();
    let mut back = vec![0usize; n * l];
    let mut next = vec![0.0; l];
    for t in 1..n {
        for k in 0..l {
            let (mut best, mut arg) = (f64::NEG_INFINITY, 0);
            for j in 0..l {
                let v = delta[j] + tr.log_pi[j * l + k];
                if v > best {
                    best = v;
                    arg = j;
                }
            }
            next[k] = best + ll[t * l + k];
            back[t * l + k] = arg;
        }
        std::mem::swap(&mut delta, &mut next);
    }
    let (mut arg, mut best) = (0, f64::NEG_INFINITY);
    for (k, &v) in delta.iter().enumerate() {
        if v > best {
            best = v;
            arg = k;
        }
    }
    let mut z = vec![0; n];
    z[n - 1] = arg;
    for t in (1..n).rev() {
        z[t - 1] = back[t * l + z[t]];
    }
    (z, best)
}
