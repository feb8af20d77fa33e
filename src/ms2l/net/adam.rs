//! Adam (Kingma & Ba 2015, Algorithm 1) with a cosine learning-rate decay:
//! `m ← β₁m + (1−β₁)g`, `v ← β₂v + (1−β₂)g²`,
//! `θ ← θ − α · m̂ / (√v̂ + ε)` with `m̂ = m/(1−β₁ᵗ)`, `v̂ = v/(1−β₂ᵗ)`,
//! β₁ = 0.9, β₂ = 0.999, ε = 10⁻⁸ (candle's and PyTorch's defaults, no
//! decoupled weight decay: the L2 term is in the loss).

use super::layers::check_len;
use crate::ms2l::Ms2lError;

const BETA1: f64 = 0.9;
const BETA2: f64 = 0.999;
const EPS: f32 = 1e-8;

/// The optimiser's moments for a list of parameter tensors.
#[derive(Debug)]
pub(super) struct Adam {
    m: Vec<Vec<f32>>,
    v: Vec<Vec<f32>>,
    /// Steps taken.
    t: i32,
    /// The learning rate α of the next step.
    pub lr: f64,
}

impl Adam {
    /// Zero moments for tensors of `lens`.
    pub fn new(lens: &[usize], lr: f64) -> Self {
        let zeros = || lens.iter().map(|&n| vec![0.0; n]).collect();
        Self {
            m: zeros(),
            v: zeros(),
            t: 0,
            lr,
        }
    }

    /// One step on `params` with gradients `grads` (same shapes).
    pub fn step(&mut self, params: &mut [&mut [f32]], grads: &[Vec<f32>]) -> Result<(), Ms2lError> {
        check_len("Adam tensors", self.m.len(), params.len())?;
        check_len("Adam gradients", self.m.len(), grads.len())?;
        self.t += 1;
        let (c1, c2) = (1.0 - BETA1.powi(self.t), 1.0 - BETA2.powi(self.t));
        let (b1, b2) = (BETA1 as f32, BETA2 as f32);
        let (s1, s2, lr) = ((1.0 / c1) as f32, (1.0 / c2) as f32, self.lr as f32);
        for (((p, g), m), v) in params
            .iter_mut()
            .zip(grads)
            .zip(&mut self.m)
            .zip(&mut self.v)
        {
            check_len("Adam tensor", m.len(), p.len())?;
            check_len("Adam gradient", m.len(), g.len())?;
            for (((p, &g), m), v) in p.iter_mut().zip(g).zip(m.iter_mut()).zip(v.iter_mut()) {
                *m = b1 * *m + (1.0 - b1) * g;
                *v = b2 * *v + (1.0 - b2) * g * g;
                *p -= lr * (*m * s1) / ((*v * s2).sqrt() + EPS);
            }
        }
        Ok(())
    }
}

/// The learning rate of `epoch` of `epochs`: a cosine from `lr` to `lr/100`,
/// `α_e = lr · (0.01 + 0.99 · ½(1 + cos(π e / E)))`.
pub(super) fn cosine_lr(lr: f64, epoch: usize, epochs: usize) -> f64 {
    let c = 0.5 * (1.0 + (std::f64::consts::PI * epoch as f64 / epochs.max(1) as f64).cos());
    lr * (0.01 + 0.99 * c)
}
