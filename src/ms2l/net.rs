//! The two learned policies, built with `candle` on the CPU:
//!
//! * π_p, the navigation policy: a five-layer convolutional network in the
//!   spirit of the paper's (three convolutions, two fully connected layers)
//!   on the grey camera image plus the sonars —
//!   `conv 5×5/2 (c₁) → conv 3×3/2 (c₂) → conv 3×3/2 (c₃)`, ReLU each, then
//!   the flattened maps and the sonars `→ ReLU(64) → ReLU(32) → (v, ω)`
//!   (normalised), trained by the imitation loss of MS2L Eq. 2,
//!   `L(θ) = 1/N Σ_i ‖π_p(x_i; θ) − a_i‖² + λ‖W‖²`, where `a_i` is the
//!   sample's label (the human's command in the pre-training iteration, the
//!   sensor policy's afterwards) and `λ‖W‖²` the L2 weight decay on the
//!   weights (not the biases);
//! * π_r, the recording policy: a classifier on π_p's **last hidden layer**
//!   (32 features, held fixed) → ReLU(16) → logit, trained by binary
//!   cross-entropy (plus the same L2 term) against `ε_i = [e_i > τ]`
//!   (Eqs. 3–4, see [`super::dagger`]).
//!
//! Both are trained by Adam on shuffled mini-batches, the learning rate
//! decaying by a cosine from `lr` to `lr/100` over the epochs. A network is
//! either initialised from spair's seeded RNG (uniform `±1/√fan_in`,
//! PyTorch's default) or **warm-started** from the previous DAgger
//! iteration's weights (copied, so the previous model is unchanged), so a
//! run is reproducible for a seed.

use super::features::{EXTRA, PLANES};
use super::{invalid, Ms2lError};
use candle_core::{DType, Device, Tensor, Var};
use candle_nn::{Optimizer, ParamsAdamW};
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// Which image planes of the feature vector π_p's convolutions read
/// ([`super::features`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NetInput {
    /// The grey camera image only.
    Grey,
    /// The stereo inverse-depth image only (what Algorithm 1 reads).
    Depth,
    /// Both, as two channels.
    GreyDepth,
}

impl NetInput {
    /// First plane and number of planes.
    fn planes(self) -> (usize, usize) {
        match self {
            Self::Grey => (0, 1),
            Self::Depth => (1, 1),
            Self::GreyDepth => (0, 2),
        }
    }
}

/// Network sizes and training settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct NetParams {
    /// Image size `[width, height]` of each plane at the start of π_p's input.
    pub image: [usize; 2],
    /// The planes π_p's convolutions read.
    pub input: NetInput,
    /// Channels of π_p's three convolutions.
    pub channels: [usize; 3],
    /// Hidden layer widths of π_p (the second is the feature layer of π_r).
    pub hidden: [usize; 2],
    /// Hidden width of π_r.
    pub r_hidden: usize,
    /// Training epochs per DAgger iteration (both nets).
    pub epochs: usize,
    /// Mini-batch size.
    pub batch: usize,
    /// Adam learning rate.
    pub lr: f64,
    /// L2 weight decay λ (added to the loss as `λ Σ w²` over the weights).
    pub weight_decay: f64,
}

impl Default for NetParams {
    fn default() -> Self {
        Self {
            image: [32, 32],
            input: NetInput::GreyDepth,
            channels: [4, 8, 8],
            hidden: [64, 32],
            r_hidden: 16,
            epochs: 60,
            batch: 64,
            lr: 2e-3,
            weight_decay: 1e-4,
        }
    }
}

impl NetParams {
    /// Check the values.
    pub fn check(&self) -> Result<(), Ms2lError> {
        if self.hidden.contains(&0) || self.r_hidden == 0 || self.channels.contains(&0) {
            return Err(invalid("net.hidden", 0.0, "layer widths ≥ 1"));
        }
        if self.image[0] < 8 || self.image[1] < 8 {
            return Err(invalid("net.image", self.image[0] as f64, "≥ 8 × 8"));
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

    /// Input length of π_p: the image planes and the sonars.
    pub fn input_len(&self) -> usize {
        PLANES * self.image[0] * self.image[1] + EXTRA
    }
}

/// Uniform `±1/√fan_in` values from the seeded RNG.
fn uniform(rng: &mut StdRng, n: usize, fan_in: usize) -> Vec<f32> {
    let bound = 1.0 / (fan_in as f32).sqrt();
    (0..n).map(|_| rng.random_range(-bound..bound)).collect()
}

/// A deep copy of a variable (warm start without sharing storage).
fn copy_var(v: &Var) -> candle_core::Result<Var> {
    Var::from_tensor(&v.as_tensor().copy()?)
}

/// A fully connected layer `y = x Wᵀ + b`.
#[derive(Debug, Clone)]
struct Dense {
    w: Var,
    b: Var,
}

impl Dense {
    fn new(fan_in: usize, fan_out: usize, rng: &mut StdRng) -> Result<Self, Ms2lError> {
        let dev = Device::Cpu;
        let w = Tensor::from_vec(
            uniform(rng, fan_in * fan_out, fan_in),
            (fan_out, fan_in),
            &dev,
        )?;
        let b = Tensor::from_vec(uniform(rng, fan_out, fan_in), fan_out, &dev)?;
        Ok(Self {
            w: Var::from_tensor(&w)?,
            b: Var::from_tensor(&b)?,
        })
    }

    fn forward(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        x.matmul(&self.w.as_tensor().t()?)?
            .broadcast_add(self.b.as_tensor())
    }

    fn copy(&self) -> candle_core::Result<Self> {
        Ok(Self {
            w: copy_var(&self.w)?,
            b: copy_var(&self.b)?,
        })
    }
}

/// A convolution `k × k`, stride 2, padding `k / 2`.
#[derive(Debug, Clone)]
struct Conv {
    w: Var,
    b: Var,
    k: usize,
}

impl Conv {
    fn new(c_in: usize, c_out: usize, k: usize, rng: &mut StdRng) -> Result<Self, Ms2lError> {
        let dev = Device::Cpu;
        let fan_in = c_in * k * k;
        let w = Tensor::from_vec(
            uniform(rng, c_out * fan_in, fan_in),
            (c_out, c_in, k, k),
            &dev,
        )?;
        let b = Tensor::from_vec(uniform(rng, c_out, fan_in), (1, c_out, 1, 1), &dev)?;
        Ok(Self {
            w: Var::from_tensor(&w)?,
            b: Var::from_tensor(&b)?,
            k,
        })
    }

    fn forward(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        x.conv2d(self.w.as_tensor(), self.k / 2, 2, 1, 1)?
            .broadcast_add(self.b.as_tensor())?
            .relu()
    }

    fn copy(&self) -> candle_core::Result<Self> {
        Ok(Self {
            w: copy_var(&self.w)?,
            b: copy_var(&self.b)?,
            k: self.k,
        })
    }
}

/// Spatial size after a `k × k` stride-2 convolution with padding `k / 2`.
fn conv_out(n: usize, k: usize) -> usize {
    (n + 2 * (k / 2) - k) / 2 + 1
}

/// A network: optional convolutions on the image part of the input, then
/// ReLU dense layers (linear output). Returns the output and the activations
/// of the last hidden layer.
#[derive(Debug, Clone)]
struct Net {
    convs: Vec<Conv>,
    dense: Vec<Dense>,
    /// `[width, height]` of the image planes (unused without convolutions).
    image: [usize; 2],
    /// The planes the convolutions read.
    input: NetInput,
}

impl Net {
    /// π_p's shape for `p`.
    fn nav(p: &NetParams, rng: &mut StdRng) -> Result<Self, Ms2lError> {
        let [w, h] = p.image;
        let mut convs = Vec::new();
        let (mut cw, mut ch, mut c_in) = (w, h, p.input.planes().1);
        for (i, &c) in p.channels.iter().enumerate() {
            let k = if i == 0 { 5 } else { 3 };
            convs.push(Conv::new(c_in, c, k, rng)?);
            (cw, ch, c_in) = (conv_out(cw, k), conv_out(ch, k), c);
        }
        let flat = cw * ch * c_in + EXTRA;
        let sizes = [flat, p.hidden[0], p.hidden[1], 2];
        Ok(Self {
            convs,
            dense: Self::dense(&sizes, rng)?,
            image: p.image,
            input: p.input,
        })
    }

    /// A plain MLP of `sizes`.
    fn mlp(sizes: &[usize], rng: &mut StdRng) -> Result<Self, Ms2lError> {
        Ok(Self {
            convs: Vec::new(),
            dense: Self::dense(sizes, rng)?,
            image: [0, 0],
            input: NetInput::Grey,
        })
    }

    fn dense(sizes: &[usize], rng: &mut StdRng) -> Result<Vec<Dense>, Ms2lError> {
        sizes
            .windows(2)
            .map(|w| Dense::new(w[0], w[1], rng))
            .collect()
    }

    fn vars(&self) -> Vec<Var> {
        let c = self.convs.iter().flat_map(|c| [c.w.clone(), c.b.clone()]);
        c.chain(self.dense.iter().flat_map(|d| [d.w.clone(), d.b.clone()]))
            .collect()
    }

    /// `Σ w²` over the weights (not the biases).
    fn l2(&self) -> candle_core::Result<Tensor> {
        let mut sum = Tensor::zeros((), DType::F32, &Device::Cpu)?;
        for w in self
            .convs
            .iter()
            .map(|c| &c.w)
            .chain(self.dense.iter().map(|d| &d.w))
        {
            sum = (sum + w.as_tensor().sqr()?.sum_all()?)?;
        }
        Ok(sum)
    }

    fn copy(&self) -> candle_core::Result<Self> {
        Ok(Self {
            convs: self
                .convs
                .iter()
                .map(Conv::copy)
                .collect::<candle_core::Result<_>>()?,
            dense: self
                .dense
                .iter()
                .map(Dense::copy)
                .collect::<candle_core::Result<_>>()?,
            image: self.image,
            input: self.input,
        })
    }

    fn forward(&self, x: &Tensor) -> candle_core::Result<(Tensor, Tensor)> {
        let mut h = if self.convs.is_empty() {
            x.clone()
        } else {
            let n = x.dim(0)?;
            let [w, hh] = self.image;
            let (first, count) = self.input.planes();
            let mut m = x
                .narrow(1, 0, PLANES * w * hh)?
                .reshape((n, PLANES, hh, w))?
                .narrow(1, first, count)?
                .contiguous()?;
            for c in &self.convs {
                m = c.forward(&m)?;
            }
            let img = PLANES * w * hh;
            let extra = x.narrow(1, img, x.dim(1)? - img)?;
            Tensor::cat(&[&m.flatten_from(1)?, &extra], 1)?
        };
        let last = self.dense.len() - 1;
        for l in &self.dense[..last] {
            h = l.forward(&h)?.relu()?;
        }
        let out = self.dense[last].forward(&h)?;
        Ok((out, h))
    }

    /// Forward in chunks (inference on a whole dataset).
    fn forward_all(&self, x: &Tensor) -> candle_core::Result<(Rows, Rows)> {
        let n = x.dim(0)?;
        let (mut outs, mut feats) = (Vec::with_capacity(n), Vec::with_capacity(n));
        let mut start = 0;
        while start < n {
            let len = INFER_CHUNK.min(n - start);
            let (o, h) = self.forward(&x.narrow(0, start, len)?)?;
            outs.extend(o.to_vec2::<f32>()?);
            feats.extend(h.to_vec2::<f32>()?);
            start += len;
        }
        Ok((outs, feats))
    }
}

/// One row per sample.
type Rows = Vec<Vec<f32>>;

/// Samples per inference chunk.
const INFER_CHUNK: usize = 512;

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

/// Mini-batch Adam on `loss(net, xb, yb) + λ‖W‖²`; returns the final
/// full-data loss (without the L2 term).
fn fit(
    net: &Net,
    x: &Tensor,
    y: &Tensor,
    p: &NetParams,
    rng: &mut StdRng,
    loss: impl Fn(&Tensor, &Tensor) -> candle_core::Result<Tensor>,
) -> Result<f64, Ms2lError> {
    let n = x.dim(0)?;
    let mut opt = candle_nn::AdamW::new(
        net.vars(),
        ParamsAdamW {
            lr: p.lr,
            weight_decay: 0.0,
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
            let (out, _) = net.forward(&xb)?;
            let total = (loss(&out, &yb)? + (net.l2()? * p.weight_decay)?)?;
            opt.backward_step(&total)?;
        }
    }
    let (out, _) = net.forward_all(x)?;
    let cols = out.first().map_or(0, Vec::len);
    let out = Tensor::from_vec(out.concat(), (n, cols), &Device::Cpu)?;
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
    net: Net,
    dim: usize,
}

impl NavPolicy {
    /// Train π_p by the imitation loss (Eq. 2) on inputs `xs` and normalised
    /// labels `ys`, from `init`'s weights when given (warm start), else from
    /// a seeded initialisation. Returns the policy and its final training loss.
    pub fn train(
        p: &NetParams,
        (xs, ys): (&[Vec<f32>], &[[f32; 2]]),
        init: Option<&NavPolicy>,
        rng: &mut StdRng,
    ) -> Result<(Self, f64), Ms2lError> {
        p.check()?;
        if xs.is_empty() || xs.len() != ys.len() {
            return Err(Ms2lError::EmptyData("π_p"));
        }
        let dim = p.input_len();
        let x = matrix(xs, dim)?;
        let yflat: Vec<f32> = ys.iter().flatten().copied().collect();
        let y = Tensor::from_vec(yflat, (ys.len(), 2), &Device::Cpu)?;
        let net = match init {
            Some(m) if m.dim == dim => m.net.copy()?,
            _ => Net::nav(p, rng)?,
        };
        // Eq. 2: mean over samples of the squared norm (= 2 × mean over entries).
        let loss = fit(&net, &x, &y, p, rng, |o, t| {
            (o - t)?.sqr()?.sum(1)?.mean_all()
        })?;
        Ok((Self { net, dim }, loss))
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
        let (out, h) = self.net.forward_all(&x)?;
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
    net: Net,
    dim: usize,
}

impl RecordingPolicy {
    /// Train π_r by binary cross-entropy on π_p's features and the labels
    /// `ε_i`, from `init`'s weights when given (warm start). Returns the
    /// policy and its final training loss.
    pub fn train(
        p: &NetParams,
        (feats, eps): (&[Vec<f32>], &[bool]),
        init: Option<&RecordingPolicy>,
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
        let net = match init {
            Some(m) if m.dim == dim => m.net.copy()?,
            _ => Net::mlp(&[dim, p.r_hidden, 1], rng)?,
        };
        let loss = fit(&net, &x, &y, p, rng, bce_logits)?;
        Ok((Self { net, dim }, loss))
    }

    /// `π_r(x)`: the probability that π_p errs, for a batch of features.
    pub fn prob(&self, feats: &[Vec<f32>]) -> Result<Vec<f64>, Ms2lError> {
        if feats.is_empty() {
            return Ok(Vec::new());
        }
        let x = matrix(feats, self.dim)?;
        let (z, _) = self.net.forward_all(&x)?;
        Ok(z.into_iter()
            .map(|r| 1.0 / (1.0 + (-(r[0] as f64)).exp()))
            .collect())
    }

    /// `π_r(x)` for one observation's features.
    pub fn prob_one(&self, feat: &[f32]) -> Result<f64, Ms2lError> {
        Ok(self.prob(&[feat.to_vec()])?.first().copied().unwrap_or(0.0))
    }
}
