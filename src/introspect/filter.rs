//! The online forward filter behind the monitors: the cumulative log-likelihood
//! `log p(y_{1:t}) = Σ_s log c_s`, with `c_s` the normaliser of the scaled forward
//! recursion (Rabiner 1989, §V-A), one sample at a time.
//!
//! Per sample: the VAR regressor from a ring of the last r samples, L emission
//! log-likelihoods (O(L·d·p)), one prediction step (O(L²), or O(L² + L·D) on the
//! minimum-dwell space of [`crate::hmm::dwell`]), and a normalisation. Each
//! state's joint term `ln P_k + ll_k` (predicted mass, emission) is shifted by
//! the largest one before exponentiation, so the recursion never under- or
//! overflows; `log c_s` is accumulated in log space.
//! Nothing is allocated after construction, and no history beyond the AR order is
//! kept.

use crate::hmm::messages::{Emission, Transitions};
use crate::hmm::{HdpVarHmm, HmmError};

/// Online forward filter of a fitted model.
#[derive(Debug, Clone)]
pub struct ForwardFilter {
    emissions: Vec<Emission>,
    tr: Transitions,
    l: usize,
    dwell: usize,
    d: usize,
    ar_order: usize,
    affine: bool,
    /// Last r samples, most recent first after `lags_filled` reaches r.
    lags: Vec<f64>,
    lags_filled: usize,
    x: Vec<f64>,
    ll: Vec<f64>,
    alpha: Vec<f64>,
    pred: Vec<f64>,
    scratch: Vec<f64>,
    /// Predicted mass per state (length L).
    scratch_state: Vec<f64>,
    started: bool,
    cumulative: f64,
    steps: usize,
}

impl ForwardFilter {
    /// Prepare a filter for `model`.
    pub fn new(model: &HdpVarHmm) -> Result<Self, HmmError> {
        let l = model.num_states();
        let dwell = model.params.min_dwell().max(1);
        let p = model.p();
        Ok(Self {
            emissions: model.emissions()?,
            tr: model.transitions(),
            l,
            dwell,
            d: model.d,
            ar_order: model.ar_order,
            affine: model.affine,
            lags: vec![0.0; model.d * model.ar_order],
            lags_filled: 0,
            x: vec![0.0; p],
            ll: vec![0.0; l],
            alpha: vec![0.0; l * dwell],
            pred: vec![0.0; l * dwell],
            scratch: vec![0.0; model.d],
            scratch_state: vec![0.0; l],
            started: false,
            cumulative: 0.0,
            steps: 0,
        })
    }

    /// Start a new sequence.
    pub fn reset(&mut self) {
        self.lags_filled = 0;
        self.started = false;
        self.cumulative = 0.0;
        self.steps = 0;
    }

    /// Cumulative log-likelihood so far (0 before the first modelled sample).
    pub fn cumulative(&self) -> f64 {
        self.cumulative
    }

    /// Number of modelled samples so far.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Most likely current state (filtered), if any sample was modelled.
    pub fn current_state(&self) -> Option<usize> {
        if !self.started {
            return None;
        }
        let dd = self.dwell;
        (0..self.l).max_by(|&a, &b| {
            let sa: f64 = self.alpha[a * dd..(a + 1) * dd].iter().sum();
            let sb: f64 = self.alpha[b * dd..(b + 1) * dd].iter().sum();
            sa.total_cmp(&sb)
        })
    }

    /// Feed one sample (length d). Returns `Some(log c_t)` once the AR order is
    /// filled, `None` for the first r conditioning samples.
    pub fn push(&mut self, y: &[f64]) -> Option<f64> {
        let (d, r) = (self.d, self.ar_order);
        if self.lags_filled < r {
            self.shift_in(y);
            return None;
        }
        // Regressor [y_{t-1}; …; y_{t-r}; 1].
        self.x[..d * r].copy_from_slice(&self.lags);
        if self.affine {
            self.x[d * r] = 1.0;
        }
        for k in 0..self.l {
            self.ll[k] = self.emissions[k].loglik(y, &self.x, &mut self.scratch);
        }
        self.predict();
        let log_c = self.update();
        self.started = true;
        self.cumulative += log_c;
        self.steps += 1;
        self.shift_in(y);
        Some(log_c)
    }

    /// The prediction p(s_t | y_{1:t-1}) into `pred`: π₀ at the first step,
    /// else the filtered `alpha` through the transitions (with a minimum dwell
    /// D > 1, through the dwell chain of [`crate::hmm::dwell`]).
    fn predict(&mut self) {
        let (l, dd) = (self.l, self.dwell);
        if !self.started {
            self.pred.iter_mut().for_each(|v| *v = 0.0);
            for k in 0..l {
                self.pred[k * dd] = self.tr.log_pi0[k].exp();
            }
        } else if dd == 1 {
            for k in 0..l {
                let mut s = 0.0;
                for j in 0..l {
                    s += self.alpha[j] * self.tr.pi[j * l + k];
                }
                self.pred[k] = s;
            }
        } else {
            for k in 0..l {
                for c in 1..dd - 1 {
                    self.pred[k * dd + c] = self.alpha[k * dd + c - 1];
                }
                let free = self.alpha[k * dd + dd - 1];
                self.pred[k * dd + dd - 1] =
                    self.alpha[k * dd + dd - 2] + free * self.tr.pi[k * l + k];
                let mut enter = 0.0;
                for j in 0..l {
                    if j != k {
                        enter += self.alpha[j * dd + dd - 1] * self.tr.pi[j * l + k];
                    }
                }
                self.pred[k * dd] = enter;
            }
        }
    }

    /// The update by this step's emissions `ll`, normalised: `alpha` becomes
    /// p(s_t | y_{1:t}) and the return value is ln p(y_t | y_{1:t-1}).
    ///
    /// In log space per state: with P_k the predicted mass of state k, the
    /// shift is mx = max_k (ln P_k + ll_k), so the state carrying the most joint
    /// mass contributes exp(0) = 1 and c ≥ 1. (Shifting by the largest emission
    /// alone underflows to c = 0 when the predicted mass sits only on states
    /// whose emission is > 745 nats below it.)
    fn update(&mut self) -> f64 {
        let (l, dd) = (self.l, self.dwell);
        let mut mx = f64::NEG_INFINITY;
        for k in 0..l {
            let mass: f64 = self.pred[k * dd..(k + 1) * dd].iter().sum();
            self.scratch_state[k] = mass;
            if mass > 0.0 {
                mx = mx.max(mass.ln() + self.ll[k]);
            }
        }
        let mut c = 0.0;
        for k in 0..l {
            let mass = self.scratch_state[k];
            let scale = if mass > 0.0 && mx.is_finite() {
                (mass.ln() + self.ll[k] - mx).exp() / mass
            } else {
                0.0
            };
            for s in 0..dd {
                let v = self.pred[k * dd + s] * scale;
                self.alpha[k * dd + s] = v;
                c += v;
            }
        }
        if c > 0.0 {
            self.alpha.iter_mut().for_each(|v| *v /= c);
            mx + c.ln()
        } else {
            f64::NEG_INFINITY
        }
    }

    fn shift_in(&mut self, y: &[f64]) {
        let d = self.d;
        let r = self.ar_order;
        if r == 0 {
            return;
        }
        self.lags.copy_within(0..d * (r - 1), d);
        self.lags[..d].copy_from_slice(y);
        self.lags_filled = (self.lags_filled + 1).min(r);
    }
}
