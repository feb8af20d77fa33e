//! Mini-batch training: the two losses with their gradients, and the loop
//! (shuffled mini-batches from the caller's RNG, Adam, the cosine decay),
//! returning the final full-data loss.

use super::adam::{cosine_lr, Adam};
use super::layers::check_len;
use super::model::{Acts, Net};
use super::NetParams;
use crate::ms2l::Ms2lError;
use rand::rngs::StdRng;
use rand::seq::SliceRandom;

/// Samples per inference chunk.
pub(super) const INFER_CHUNK: usize = 512;

/// A training loss on the network's outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Loss {
    /// MS2L Eq. 2 without its L2 term: `1/N Σ_i ‖o_i − a_i‖²`.
    Imitation,
    /// Binary cross-entropy on logits `z` against `y ∈ {0, 1}` in its stable
    /// form `1/N Σ_i max(z_i, 0) − z_i y_i + ln(1 + e^{−|z_i|})`.
    Bce,
}

impl Loss {
    /// The loss of outputs `out` against targets `y` (same shape, `n` rows),
    /// accumulated in f64.
    pub fn value(self, out: &[f32], y: &[f32], n: usize) -> f64 {
        let terms = out.iter().zip(y).map(|(&o, &t)| {
            let (o, t) = (o as f64, t as f64);
            match self {
                Self::Imitation => (o - t) * (o - t),
                Self::Bce => o.max(0.0) - o * t + (-o.abs()).exp().ln_1p(),
            }
        });
        terms.sum::<f64>() / n.max(1) as f64
    }

    /// `∂L/∂out` into `grad`: `2(o − a)/N` for [`Loss::Imitation`],
    /// `(σ(z) − y)/N` for [`Loss::Bce`].
    pub fn grad(self, out: &[f32], y: &[f32], n: usize, grad: &mut Vec<f32>) {
        let inv = 1.0 / n.max(1) as f32;
        grad.clear();
        grad.extend(out.iter().zip(y).map(|(&o, &t)| match self {
            Self::Imitation => 2.0 * (o - t) * inv,
            Self::Bce => (1.0 / (1.0 + (-o).exp()) - t) * inv,
        }));
    }
}

/// A row-major `n × dim` matrix of samples.
#[derive(Debug, Clone)]
pub(super) struct Rows<'a> {
    pub data: &'a [f32],
    pub dim: usize,
}

impl<'a> Rows<'a> {
    pub fn len(&self) -> usize {
        self.data.len() / self.dim.max(1)
    }

    pub fn row(&self, i: usize) -> &'a [f32] {
        &self.data[i * self.dim..(i + 1) * self.dim]
    }
}

/// `∂/∂θ (L + λ Σ w²)` of one mini-batch into `grads` (zeroed first); the
/// L2 term on the weights only.
pub(super) fn batch_grad(
    net: &Net,
    (x, y): (&[&[f32]], &[f32]),
    (loss, lambda): (Loss, f32),
    ws: &mut (Acts, Vec<f32>),
    grads: &mut [Vec<f32>],
) -> Result<(), Ms2lError> {
    let (acts, dout) = ws;
    net.forward(x, acts)?;
    check_len("targets", acts.output().len(), y.len())?;
    loss.grad(acts.output(), y, x.len(), dout);
    grads.iter_mut().for_each(|g| g.fill(0.0));
    net.backward(x, acts, dout, grads)?;
    for (i, (g, w)) in grads.iter_mut().zip(net.tensors()).enumerate() {
        if Net::is_weight(i) {
            g.iter_mut()
                .zip(w)
                .for_each(|(g, &w)| *g += 2.0 * lambda * w);
        }
    }
    Ok(())
}

/// Mini-batch Adam on `loss + λ‖W‖²` (targets `y`, `n × outputs`); returns
/// the final full-data loss (without the L2 term).
pub(super) fn fit(
    net: &mut Net,
    (x, y): (&Rows, &[f32]),
    p: &NetParams,
    rng: &mut StdRng,
    loss: Loss,
) -> Result<f64, Ms2lError> {
    let n = x.len();
    let outs = y.len() / n.max(1);
    check_len("targets", n * outs, y.len())?;
    let lens: Vec<usize> = net.tensors().iter().map(|t| t.len()).collect();
    let mut adam = Adam::new(&lens, p.lr);
    let mut grads = net.zero_grads();
    let mut ws = (Acts::default(), Vec::new());
    let (mut rows, mut yb) = (Vec::with_capacity(p.batch), Vec::new());
    let mut order: Vec<u32> = (0..n as u32).collect();
    for epoch in 0..p.epochs {
        adam.lr = cosine_lr(p.lr, epoch, p.epochs);
        order.shuffle(rng);
        for chunk in order.chunks(p.batch) {
            rows.clear();
            yb.clear();
            for &i in chunk {
                rows.push(x.row(i as usize));
                yb.extend_from_slice(&y[i as usize * outs..][..outs]);
            }
            let lambda = p.weight_decay as f32;
            batch_grad(net, (&rows, &yb), (loss, lambda), &mut ws, &mut grads)?;
            adam.step(&mut net.tensors_mut(), &grads)?;
        }
    }
    let (out, _) = forward_all(net, x)?;
    Ok(loss.value(&out, y, n))
}

/// Outputs and last hidden layers of every row, in chunks.
pub(super) fn forward_all(net: &Net, x: &Rows) -> Result<(Vec<f32>, Vec<f32>), Ms2lError> {
    let mut acts = Acts::default();
    let (mut out, mut hidden) = (Vec::new(), Vec::new());
    let n = x.len();
    let mut start = 0;
    while start < n {
        let len = INFER_CHUNK.min(n - start);
        let rows: Vec<&[f32]> = (start..start + len).map(|i| x.row(i)).collect();
        net.forward(&rows, &mut acts)?;
        out.extend_from_slice(acts.output());
        hidden.extend_from_slice(acts.hidden());
        start += len;
    }
    Ok((out, hidden))
}
