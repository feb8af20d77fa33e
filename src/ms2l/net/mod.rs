//! The two learned policies, small networks written out here (f32, one
//! thread, the same bytes for the same seed):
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
//!
//! * [`kernels`] — dot products, `y += αx`, im2col and its adjoint;
//! * [`layers`] — dense and convolution layers, forward and backward;
//! * [`model`] — the stacked network and its passes over a batch;
//! * [`adam`] — Adam and the cosine decay;
//! * [`train`] — the losses and the mini-batch loop;
//! * [`stored`] — the policies as architecture and weight tensors (model
//!   files), and the input gradient of π_p's outputs (saliency).

mod adam;
mod kernels;
mod layers;
mod model;
mod stored;
#[cfg(test)]
mod tests;
mod train;

pub use stored::NavArch;

use super::features::{EXTRA, PLANES};
use super::{invalid, Ms2lError};
use layers::check_len;
use model::Net;
use rand::rngs::StdRng;
use serde::{Deserialize, Serialize};
use train::{fit, forward_all, Loss, Rows};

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

/// The rows as one `n × dim` matrix; every row must have length `dim`.
fn matrix(rows: &[Vec<f32>], dim: usize) -> Result<Vec<f32>, Ms2lError> {
    let mut flat = Vec::with_capacity(rows.len() * dim);
    for r in rows {
        check_len("features row", dim, r.len())?;
        flat.extend_from_slice(r);
    }
    Ok(flat)
}

/// Normalised commands and last-hidden-layer features of a batch.
pub type Prediction = (Vec<[f32; 2]>, Vec<Vec<f32>>);

/// The navigation policy π_p.
#[derive(Debug, Clone, PartialEq)]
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
        let y: Vec<f32> = ys.iter().flatten().copied().collect();
        let mut net = match init {
            Some(m) if m.dim == dim => m.net.clone(),
            _ => Net::nav(p.image, p.input, &p.channels, &p.hidden, rng),
        };
        let rows = Rows { data: &x, dim };
        let loss = fit(&mut net, (&rows, &y), p, rng, Loss::Imitation)?;
        Ok((Self { net, dim }, loss))
    }

    /// Input length.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Normalised commands and last-hidden-layer features for a batch.
    pub fn predict(&self, xs: &[Vec<f32>]) -> Result<Prediction, Ms2lError> {
        let x = matrix(xs, self.dim)?;
        let (out, h) = forward_all(
            &self.net,
            &Rows {
                data: &x,
                dim: self.dim,
            },
        )?;
        let width = h.len() / xs.len().max(1);
        let cmds = out.chunks_exact(2).map(|r| [r[0], r[1]]).collect();
        Ok((
            cmds,
            h.chunks_exact(width.max(1)).map(<[f32]>::to_vec).collect(),
        ))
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
#[derive(Debug, Clone, PartialEq)]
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
        let mut net = match init {
            Some(m) if m.dim == dim => m.net.clone(),
            _ => Net::mlp(&[dim, p.r_hidden, 1], rng),
        };
        let loss = fit(&mut net, (&Rows { data: &x, dim }, &y), p, rng, Loss::Bce)?;
        Ok((Self { net, dim }, loss))
    }

    /// `π_r(x)`: the probability that π_p errs, for a batch of features.
    pub fn prob(&self, feats: &[Vec<f32>]) -> Result<Vec<f64>, Ms2lError> {
        let x = matrix(feats, self.dim)?;
        let (z, _) = forward_all(
            &self.net,
            &Rows {
                data: &x,
                dim: self.dim,
            },
        )?;
        Ok(z.iter()
            .map(|&z| 1.0 / (1.0 + (-(z as f64)).exp()))
            .collect())
    }

    /// `π_r(x)` for one observation's features.
    pub fn prob_one(&self, feat: &[f32]) -> Result<f64, Ms2lError> {
        Ok(self.prob(&[feat.to_vec()])?.first().copied().unwrap_or(0.0))
    }
}
