//! A network: optional convolutions on the image planes of the input (each
//! with a ReLU), their flattened maps concatenated with the remaining inputs
//! (the sonars), then fully connected layers, ReLU on every hidden one and a
//! linear output. Forward keeps every activation of the batch; backward is
//! reverse-mode differentiation through them.

use super::kernels::ConvShape;
use super::layers::{Conv, Dense};
use super::NetInput;
use crate::ms2l::features::{EXTRA, PLANES};
use rand::rngs::StdRng;

#[derive(Debug, Clone, PartialEq)]
pub(super) struct Net {
    pub convs: Vec<Conv>,
    pub dense: Vec<Dense>,
    /// `[width, height]` of the image planes (unused without convolutions).
    pub image: [usize; 2],
    /// The planes the convolutions read.
    pub input: NetInput,
}

/// The activations of a batch of `n` samples.
#[derive(Debug, Default)]
pub(super) struct Acts {
    pub n: usize,
    /// Per convolution, its ReLU outputs (`n × out_len`).
    pub conv: Vec<Vec<f32>>,
    /// `dense[0]` the input of the first dense layer, `dense[l + 1]` the
    /// output of dense layer `l` (ReLU'd but for the last).
    pub dense: Vec<Vec<f32>>,
    /// The im2col scratch buffer.
    pub cols: Vec<f32>,
}

impl Acts {
    /// The network's outputs (`n × outputs`).
    pub fn output(&self) -> &[f32] {
        self.dense.last().map_or(&[], Vec::as_slice)
    }

    /// The last hidden layer (`n × width`).
    pub fn hidden(&self) -> &[f32] {
        let k = self.dense.len();
        self.dense.get(k.wrapping_sub(2)).map_or(&[], Vec::as_slice)
    }
}

/// Per convolution its shape and output channels; the dense layer sizes.
pub(super) type NavLayout = (Vec<(ConvShape, usize)>, Vec<usize>);

/// The geometry of π_p: per convolution its shape and output channels
/// (5×5 then 3×3, stride 2, on the `input` planes of a `[w, h]` image), and
/// the dense layer sizes `[flattened maps + sonars, hidden…, 2]`.
pub(super) fn nav_layout(
    image: [usize; 2],
    input: NetInput,
    channels: &[usize],
    hidden: &[usize],
) -> NavLayout {
    let [w, h] = image;
    let mut convs = Vec::with_capacity(channels.len());
    let (mut cw, mut ch, mut c_in) = (w, h, input.planes().1);
    for (i, &c) in channels.iter().enumerate() {
        let k = if i == 0 { 5 } else { 3 };
        let shape = ConvShape::new(c_in, ch, cw, k);
        convs.push((shape, c));
        (cw, ch, c_in) = (shape.ow, shape.oh, c);
    }
    let mut sizes = vec![cw * ch * c_in + EXTRA];
    sizes.extend_from_slice(hidden);
    sizes.push(2);
    (convs, sizes)
}

impl Net {
    /// π_p's shape: convolutions 5×5 then 3×3 of `channels` on the
    /// `input` planes of a `[w, h]` image, then dense `hidden` and 2 outputs.
    pub fn nav(
        image: [usize; 2],
        input: NetInput,
        channels: &[usize],
        hidden: &[usize],
        rng: &mut StdRng,
    ) -> Self {
        let (shapes, sizes) = nav_layout(image, input, channels, hidden);
        let convs = shapes
            .into_iter()
            .map(|(shape, c)| Conv::new(shape, c, rng))
            .collect();
        Self {
            convs,
            dense: Self::dense(&sizes, rng),
            image,
            input,
        }
    }

    /// A plain MLP of `sizes`.
    pub fn mlp(sizes: &[usize], rng: &mut StdRng) -> Self {
        Self {
            convs: Vec::new(),
            dense: Self::dense(sizes, rng),
            image: [0, 0],
            input: NetInput::Grey,
        }
    }

    fn dense(sizes: &[usize], rng: &mut StdRng) -> Vec<Dense> {
        sizes
            .windows(2)
            .map(|w| Dense::new(w[0], w[1], rng))
            .collect()
    }

    /// Every parameter tensor: `[W, b]` per convolution, then per dense layer.
    pub fn tensors(&self) -> Vec<&[f32]> {
        let c = self.convs.iter().flat_map(|c| [&c.w[..], &c.b[..]]);
        c.chain(self.dense.iter().flat_map(|d| [&d.w[..], &d.b[..]]))
            .collect()
    }

    /// [`Self::tensors`], mutable.
    pub fn tensors_mut(&mut self) -> Vec<&mut [f32]> {
        let c = self
            .convs
            .iter_mut()
            .flat_map(|c| [&mut c.w[..], &mut c.b[..]]);
        c.chain(
            self.dense
                .iter_mut()
                .flat_map(|d| [&mut d.w[..], &mut d.b[..]]),
        )
        .collect()
    }

    /// Zeros shaped like [`Self::tensors`].
    pub fn zero_grads(&self) -> Vec<Vec<f32>> {
        self.tensors().iter().map(|t| vec![0.0; t.len()]).collect()
    }

    /// Whether tensor `i` of [`Self::tensors`] is a weight (even) rather
    /// than a bias (odd).
    pub fn is_weight(i: usize) -> bool {
        i % 2 == 0
    }

    /// `Σ w²` over the weights (not the biases), in f64.
    #[cfg(test)]
    pub fn l2(&self) -> f64 {
        let t = self.tensors();
        t.iter()
            .enumerate()
            .filter(|(i, _)| Self::is_weight(*i))
            .flat_map(|(_, w)| w.iter())
            .map(|&w| w as f64 * w as f64)
            .sum()
    }

    /// The input length the network reads.
    pub fn input_len(&self) -> usize {
        if self.convs.is_empty() {
            self.dense.first().map_or(0, |d| d.fan_in)
        } else {
            PLANES * self.image[0] * self.image[1] + EXTRA
        }
    }

    /// The image planes and the remaining inputs of one row.
    fn split<'a>(&self, row: &'a [f32]) -> (&'a [f32], &'a [f32]) {
        let plane = self.image[0] * self.image[1];
        let (first, count) = self.input.planes();
        let img = &row[first * plane..(first + count) * plane];
        (img, &row[PLANES * plane..])
    }
}

mod grad;
mod pass;
