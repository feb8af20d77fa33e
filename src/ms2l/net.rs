//! The two learned policies, small multilayer perceptrons built with
//! `candle-nn` on the CPU:
//!
//! * π_p, the navigation policy: features → ReLU(64) → ReLU(32) → `(v, ω)`
//!   (normalised), trained by the imitation loss of MS2L Eq. 2,
//!   `L(θ) = 1/N Σ_i ‖π_p(x_i; θ) − a_i‖²`, where `a_i` is the sample's label
//!   (the human's command in the pre-training iteration, the sensor policy's
//!   afterwards);
//! * π_r, the recording policy: a classifier on π_p's **last hidden layer**
//!   (32 features, held fixed) → ReLU(16) → logit, trained by binary
//!   cross-entropy against `ε_i = [e_i > τ]` (Eqs. 3–4, see [`super::dagger`]).
//!
//! Both are trained by AdamW on shuffled mini-batches, the learning rate
//! decaying by a cosine from `lr` to `lr/100` over the epochs. Weights are initialised
//! from spair's seeded RNG (uniform `±1/√fan_in`, PyTorch's `nn.Linear`
//! default), so a run is reproducible for a seed.

use super::{invalid, Ms2lError};
use candle_core::{DType, Device, Tensor, Var};
use candle_nn::{Linear, Module, Optimizer, ParamsAdamW};
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// Network sizes and training settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NetParams {
    /// Hidden layer widths of π_p (the second is the feature layer of π_r).
    pub hidden: [usize; 2],
    /// Hidden width of π_r.
    pub r_hidden: usize,
    /// Training epochs (both nets).
    pub epochs: usize,
    /// Mini-batch size.
    pub batch: usize,
    /// AdamW learning rate.
    pub lr: f64,
    /// AdamW weight decay.
    pub weight_decay: f64,
}

impl Default for NetParams {
    fn default() -> Self {
        Self {
            hidden: [64, 32],
            r_hidden: 16,
            epochs: 100,
            batch: 64,
            lr: 2e-3,
            weight_decay: 1e-4,
        }
    }
}

impl NetParams {
    /// Check the values.
    pub fn check(&self) -> Result<(), Ms2lError> {
        if self.hidden.contains(&0) || self.r_hidden == 0 {
            return Err(invalid("net.hidden", 0.0, "layer widths ≥ 1"));
        }
        if self.epochs == 0 || self.batch == 0 {
            return Err(invalid(
                "net.epochs",
                self.epochs as f64,
                "epochs, batch ≥ 1",
            ));
        }
        if !(self.lr > 0.0 && self.lr.is_finite()) {
            return Err(invalid("net.lr", self.lr, "a positive learning rate"));
        }
        if self.weight_decay.is_nan() || self.weight_decay < 0.0 {
            return Err(invalid("net.weight_decay", self.weight_decay, "≥ 0"));
        }
        Ok(())
    }
}

/// A ReLU multilayer perceptron (linear output).
#[derive(Debug, Clone)]
struct Mlp {
    layers: Vec<Linear>,
    vars: Vec<Var>,
}

impl Mlp {
    fn new(sizes: &[usize], rng: &mut StdRng) -> Result<Self, Ms2lError> {
        let dev = Device::Cpu;
        let mut layers = Vec::new();
        let mut vars = Vec::new();
        for w in sizes.windows(2) {
            let (fan_in, fan_out) = (w[0], w[1]);
            let bound = 1.0 / (fan_in as f32).sqrt();
            let mut u = |n: usize| -> Vec<f32> {
                (0..n).map(|_| rng.random_range(-bound..bound)).collect()
            };
            let wt = Var::from_tensor(&Tensor::from_vec(
                u(fan_in * fan_out),
                (fan_out, fan_in),
                &dev,
            )?)?;
            let b = Var::from_tensor(&Tensor::from_vec(u(fan_out), fan_out, &dev)?)?;
            layers.push(Linear::new(
                wt.as_tensor().clone(),
                Some(b.as_tensor().clone()),
            ));
            vars.push(wt);
            vars.push(b);
        }
        Ok(Self { layers, vars })
    }

    /// Output and the activations of the last hidden layer.
    fn forward(&self, x: &Tensor) -> candle_core::Result<(Tensor, Tensor)> {
        let mut h = x.clone();
        let last = self.layers.len() - 1;
        for l in &self.layers[..last] {
            h = l.forward(&h)?.relu()?;
        }
        let out = self.layers[last].forward(&h)?;
        Ok((out, h))
    }
}

fn matrix(rows: &[Vec<f32>], dim: usize) -> Result<Tensor, Ms2lError> {
    let mut flat = Vec::with_capacity(rows.len() * dim);
    for r in rows {
        if r.len() != dim {
            return Err(invalid(
                "features",
                r.len() as f64,
                "every row of the same length",
            ));
        }
        flat.extend_from_slice(r);
    }
    Ok(Tensor::from_vec(flat, (rows.len(), dim), &Device::Cpu)?)
}

/// Mini-batch AdamW on `loss(mlp, xb, yb)`; returns the final full-data loss.
fn fit(
    mlp: &Mlp,
    x: &Tensor,
    y: &Tensor,
    p: &NetParams,
    rng: &mut StdRng,
    loss: impl Fn(&Tensor, &Tensor) -> candle_core::Result<Tensor>,
) -> Result<f64, Ms2lError> {
    let n = x.dim(0)?;
    let mut opt = candle_nn::AdamW::new(
        mlp.vars.clone(),
        ParamsAdamW {
            lr: p.lr,
            weight_decay: p.weight_decay,
            ..ParamsAdamW::default()
        },
    )?;
    let mut order: Vec<u32> = (0..n as u32).collect();
    for epoch in 0..p.epochs {
        // Cosine decay of the learning rate to 1 % over the epochs.
        let c = 0.5 * (1.0 + (std::f64::consts::PI * epoch as f64 / p.epochs as f64).cos());
        opt.set_learning_rate(p.lr * (0.01 + 0.99 * c));
        order.shuffle(rng);
        for chunk in order.chunks(p.batch) {
            let idx = Tensor::from_slice(chunk, chunk.len(), &Device::Cpu)?;
            let xb = x.index_select(&idx, 0)?;
            let yb = y.index_select(&idx, 0)?;
            let (out, _) = mlp.forward(&xb)?;
            opt.backward_step(&loss(&out, &yb)?)?;
        }
    }
    let (out, _) = mlp.forward(x)?;
    Ok(loss(&out, y)?.to_scalar::<f32>()? as f64)
}

/// Numerically stable binary cross-entropy on logits `z` against `y ∈ {0, 1}`:
/// `max(z, 0) − z·y + log(1 + e^{−|z|})`, averaged.
fn bce_logits(z: &Tensor, y: &Tensor) -> candle_core::Result<Tensor> {
    let soft = (z.abs()?.neg()?.exp()? + 1.0)?.log()?;
    ((z.relu()? - (z * y)?)? + soft)?.mean_all()
}

/// Normalised commands and last-hidden-layer features of a batch.
pub type Prediction = (Vec<[f32; 2]>, Vec<Vec<f32>>);

/// The navigation policy π_p.
#[derive(Debug, Clone)]
pub struct NavPolicy {
    mlp: Mlp,
    dim: usize,
}

impl NavPolicy {
    /// Train π_p by the imitation loss (Eq. 2) on inputs `xs` and normalised
    /// labels `ys`. Returns the policy and its final training loss.
    pub fn train(
        p: &NetParams,
        xs: &[Vec<f32>],
        ys: &[[f32; 2]],
        rng: &mut StdRng,
    ) -> Result<(Self, f64), Ms2lError> {
        p.check()?;
        if xs.is_empty() || xs.len() != ys.len() {
            return Err(Ms2lError::EmptyData("π_p"));
        }
        let dim = xs[0].len();
        let x = matrix(xs, dim)?;
        let yflat: Vec<f32> = ys.iter().flatten().copied().collect();
        let y = Tensor::from_vec(yflat, (ys.len(), 2), &Device::Cpu)?;
        let mlp = Mlp::new(&[dim, p.hidden[0], p.hidden[1], 2], rng)?;
        // Eq. 2: mean over samples of the squared norm (= 2 × mean over entries).
        let loss = fit(&mlp, &x, &y, p, rng, |o, t| {
            (o - t)?.sqr()?.sum(1)?.mean_all()
        })?;
        Ok((Self { mlp, dim }, loss))
    }

    /// Input length.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Normalised commands and last-hidden-layer features for a batch.
    pub fn predict(&self, xs: &[Vec<f32>]) -> Result<Prediction, Ms2lError> {
        if xs.is_empty() {
            return Ok((Vec::new(), Vec::new()));
        }
        let x = matrix(xs, self.dim)?;
        let (out, h) = self.mlp.forward(&x)?;
        let out: Vec<Vec<f32>> = out.to_dtype(DType::F32)?.to_vec2()?;
        let h: Vec<Vec<f32>> = h.to_vec2()?;
        Ok((out.into_iter().map(|r| [r[0], r[1]]).collect(), h))
    }

    /// One observation's normalised command and features.
    pub fn predict_one(&self, x: &[f32]) -> Result<([f32; 2], Vec<f32>), Ms2lError> {
        let (mut a, mut f) = self.predict(&[x.to_vec()])?;
        match (a.pop(), f.pop()) {
            (Some(a), Some(f)) => Ok((a, f)),
            _ => Err(Ms2lError::EmptyData("π_p prediction")),
        }
    }
}

/// The recording policy π_r.
#[derive(Debug, Clone)]
pub struct RecordingPolicy {
    mlp: Mlp,
    dim: usize,
}

impl RecordingPolicy {
    /// Train π_r by binary cross-entropy on π_p's features and the labels
    /// `ε_i`. Returns the policy and its final training loss.
    pub fn train(
        p: &NetParams,
        feats: &[Vec<f32>],
        eps: &[bool],
        rng: &mut StdRng,
    ) -> Result<(Self, f64), Ms2lError> {
        p.check()?;
        if feats.is_empty() || feats.len() != eps.len() {
            return Err(Ms2lError::EmptyData("π_r"));
        }
        let dim = feats[0].len();
        let x = matrix(feats, dim)?;
        let y: Vec<f32> = eps.iter().map(|&e| if e { 1.0 } else { 0.0 }).collect();
        let y = Tensor::from_vec(y, (eps.len(), 1), &Device::Cpu)?;
        let mlp = Mlp::new(&[dim, p.r_hidden, 1], rng)?;
        let loss = fit(&mlp, &x, &y, p, rng, bce_logits)?;
        Ok((Self { mlp, dim }, loss))
    }

    /// `π_r(x)`: the probability that π_p errs, for a batch of features.
    pub fn prob(&self, feats: &[Vec<f32>]) -> Result<Vec<f64>, Ms2lError> {
        if feats.is_empty() {
            return Ok(Vec::new());
        }
        let x = matrix(feats, self.dim)?;
        let (z, _) = self.mlp.forward(&x)?;
        let z: Vec<Vec<f32>> = z.to_vec2()?;
        Ok(z.into_iter()
            .map(|r| 1.0 / (1.0 + (-(r[0] as f64)).exp()))
            .collect())
    }

    /// `π_r(x)` for one observation's features.
    pub fn prob_one(&self, feat: &[f32]) -> Result<f64, Ms2lError> {
        Ok(self.prob(&[feat.to_vec()])?.first().copied().unwrap_or(0.0))
    }
}
