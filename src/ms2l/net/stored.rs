//! The policies as architecture plus weight tensors (what a model file
//! holds, [`crate::ms2l::saved`]), rebuilt with every length checked against
//! the architecture before anything is allocated from it; a digest of π_p's
//! weights (to pair π_r with the π_p whose features it reads); and the input
//! gradient of π_p's outputs (saliency).

use super::kernels::ConvShape;
use super::layers::{Conv, Dense};
use super::model::{nav_layout, NavLayout, Net};
use super::{NavPolicy, NetInput, NetParams, RecordingPolicy};
use crate::ms2l::Ms2lError;
use serde::{Deserialize, Serialize};

/// Largest image side a stored π_p may declare.
const MAX_SIDE: usize = 1024;
/// Largest layer width (channels or units) a stored network may declare.
const MAX_WIDTH: usize = 4096;

/// π_p's architecture: what fixes the shapes of its weights and the input it
/// reads. Stored without defaults: a file missing a field is refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NavArch {
    /// Image size `[width, height]` of each input plane.
    pub image: [usize; 2],
    /// The planes the convolutions read.
    pub input: NetInput,
    /// Channels of the three convolutions.
    pub channels: [usize; 3],
    /// Widths of the two hidden layers (the second is π_r's input).
    pub hidden: [usize; 2],
}

impl NavArch {
    /// The architecture `p` trains.
    pub fn of(p: &NetParams) -> Self {
        Self {
            image: p.image,
            input: p.input,
            channels: p.channels,
            hidden: p.hidden,
        }
    }

    /// The convolution shapes and dense sizes, or why the sizes are refused.
    fn layout(&self) -> Result<NavLayout, String> {
        let [w, h] = self.image;
        if !(8..=MAX_SIDE).contains(&w) || !(8..=MAX_SIDE).contains(&h) {
            return Err(format!("image {w} × {h} is outside 8…{MAX_SIDE} pixels"));
        }
        let widths = self.channels.iter().chain(&self.hidden);
        if let Some(&c) = widths.clone().find(|&&c| c == 0 || c > MAX_WIDTH) {
            return Err(format!("layer width {c} is outside 1…{MAX_WIDTH}"));
        }
        Ok(nav_layout(
            self.image,
            self.input,
            &self.channels,
            &self.hidden,
        ))
    }
}

/// Take the next tensor of `len` values from `it`, or say which is wrong.
fn take(
    it: &mut impl Iterator<Item = Vec<f32>>,
    len: usize,
    what: &str,
) -> Result<Vec<f32>, String> {
    let t = it.next().ok_or_else(|| format!("{what} is missing"))?;
    if t.len() != len {
        return Err(format!("{what} has {} values, expected {len}", t.len()));
    }
    Ok(t)
}

/// The layers of `convs` and dense `sizes` from `tensors` in
/// [`Net::tensors`] order, every length and value checked.
fn layers(
    convs: &[(ConvShape, usize)],
    sizes: &[usize],
    tensors: Vec<Vec<f32>>,
) -> Result<(Vec<Conv>, Vec<Dense>), String> {
    let want = 2 * (convs.len() + sizes.len().saturating_sub(1));
    if tensors.len() != want {
        return Err(format!("{} weight tensors, expected {want}", tensors.len()));
    }
    if let Some(i) = tensors
        .iter()
        .position(|t| t.iter().any(|v| !v.is_finite()))
    {
        return Err(format!("weight tensor {i} holds a non-finite value"));
    }
    let mut it = tensors.into_iter();
    let mut cs = Vec::with_capacity(convs.len());
    for (i, &(shape, c_out)) in convs.iter().enumerate() {
        let w = take(
            &mut it,
            c_out * shape.rows(),
            &format!("convolution {i} weights"),
        )?;
        let b = take(&mut it, c_out, &format!("convolution {i} biases"))?;
        cs.push(Conv { w, b, c_out, shape });
    }
    let mut ds = Vec::with_capacity(sizes.len());
    for (l, s) in sizes.windows(2).enumerate() {
        let (fan_in, fan_out) = (s[0], s[1]);
        let w = take(
            &mut it,
            fan_in * fan_out,
            &format!("dense layer {l} weights"),
        )?;
        let b = take(&mut it, fan_out, &format!("dense layer {l} biases"))?;
        ds.push(Dense {
            w,
            b,
            fan_in,
            fan_out,
        });
    }
    Ok((cs, ds))
}

/// FNV-1a (64 bit) over the tensors' lengths and values' bits, in hex.
fn digest(net: &Net) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h = (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for t in net.tensors() {
        eat(&(t.len() as u64).to_le_bytes());
        t.iter().for_each(|v| eat(&v.to_bits().to_le_bytes()));
    }
    format!("{h:016x}")
}

impl NavPolicy {
    /// The architecture of this policy.
    pub fn arch(&self) -> NavArch {
        let c = |i: usize| self.net.convs.get(i).map_or(0, |c| c.c_out);
        let h = |i: usize| self.net.dense.get(i).map_or(0, |d| d.fan_out);
        NavArch {
            image: self.net.image,
            input: self.net.input,
            channels: [c(0), c(1), c(2)],
            hidden: [h(0), h(1)],
        }
    }

    /// The weight tensors: `[W, b]` per convolution, then per dense layer.
    pub fn tensors(&self) -> Vec<Vec<f32>> {
        self.net.tensors().iter().map(|t| t.to_vec()).collect()
    }

    /// The policy of architecture `arch` with weights `tensors` (as
    /// [`Self::tensors`]), or what does not fit.
    pub fn from_tensors(arch: &NavArch, tensors: Vec<Vec<f32>>) -> Result<Self, String> {
        let (shapes, sizes) = arch.layout()?;
        let (convs, dense) = layers(&shapes, &sizes, tensors)?;
        let net = Net {
            convs,
            dense,
            image: arch.image,
            input: arch.input,
        };
        let dim = net.input_len();
        Ok(Self { net, dim })
    }

    /// A digest of the weights (FNV-1a over their bits).
    pub fn digest(&self) -> String {
        digest(&self.net)
    }

    /// `∂o_k/∂x`: the gradient of normalised output `k` (0: `v/V_MAX`,
    /// 1: `ω/W_MAX`, before the base's clamping) with respect to the input
    /// `x` ([`crate::ms2l::features`]), by reverse-mode differentiation.
    pub fn input_gradient(&self, x: &[f32], k: usize) -> Result<Vec<f32>, Ms2lError> {
        if k > 1 {
            return Err(Ms2lError::Shape {
                what: "π_p output index",
                expected: 2,
                found: k,
            });
        }
        let mut dout = [0.0; 2];
        dout[k] = 1.0;
        self.net.input_grad(x, &dout)
    }
}

impl RecordingPolicy {
    /// Input width (π_p's last hidden layer).
    pub fn input_len(&self) -> usize {
        self.dim
    }

    /// Hidden width.
    pub fn hidden(&self) -> usize {
        self.net.dense.first().map_or(0, |d| d.fan_out)
    }

    /// The weight tensors: `[W, b]` per dense layer.
    pub fn tensors(&self) -> Vec<Vec<f32>> {
        self.net.tensors().iter().map(|t| t.to_vec()).collect()
    }

    /// The policy `input → ReLU(hidden) → logit` with weights `tensors`, or
    /// what does not fit.
    pub fn from_tensors(
        input: usize,
        hidden: usize,
        tensors: Vec<Vec<f32>>,
    ) -> Result<Self, String> {
        if let Some(w) = [input, hidden]
            .into_iter()
            .find(|&w| w == 0 || w > MAX_WIDTH)
        {
            return Err(format!("layer width {w} is outside 1…{MAX_WIDTH}"));
        }
        let (_, dense) = layers(&[], &[input, hidden, 1], tensors)?;
        let net = Net {
            convs: Vec::new(),
            dense,
            image: [0, 0],
            input: NetInput::Grey,
        };
        Ok(Self { net, dim: input })
    }
}
