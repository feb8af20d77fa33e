//! The two layer types with their forward and backward passes (the chain
//! rule written out): a fully connected layer `y = W x + b` and a
//! convolution `k × k` stride 2 padding `k / 2` as `Y = W · im2col(x) + b`
//! followed by a ReLU. Parameters start uniform in `±1/√fan_in` (PyTorch's
//! default), weights drawn before biases.

use super::kernels::{axpy, col2im, dot, im2col, ConvShape};
use crate::ms2l::Ms2lError;
use rand::rngs::StdRng;
use rand::RngExt;

/// Uniform `±1/√fan_in` values from the seeded RNG.
fn uniform(rng: &mut StdRng, n: usize, fan_in: usize) -> Vec<f32> {
    let bound = 1.0 / (fan_in as f32).sqrt();
    (0..n).map(|_| rng.random_range(-bound..bound)).collect()
}

/// `Err` unless `found == expected`.
pub(super) fn check_len(
    what: &'static str,
    expected: usize,
    found: usize,
) -> Result<(), Ms2lError> {
    if found == expected {
        Ok(())
    } else {
        Err(Ms2lError::Shape {
            what,
            expected,
            found,
        })
    }
}

/// `y ← max(y, 0)`.
pub(super) fn relu(y: &mut [f32]) {
    y.iter_mut().for_each(|v| *v = v.max(0.0));
}

/// `d ← d ⊙ [a > 0]`: the ReLU's derivative from its output `a`.
pub(super) fn relu_back(a: &[f32], d: &mut [f32]) {
    for (d, &a) in d.iter_mut().zip(a) {
        if a <= 0.0 {
            *d = 0.0;
        }
    }
}

/// The gradients of one layer: `(∂L/∂W, ∂L/∂b)`.
pub(super) type LayerGrad<'a> = (&'a mut [f32], &'a mut [f32]);

/// A fully connected layer `y = W x + b`, `W` row-major `fan_out × fan_in`.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Dense {
    pub w: Vec<f32>,
    pub b: Vec<f32>,
    pub fan_in: usize,
    pub fan_out: usize,
}

impl Dense {
    pub fn new(fan_in: usize, fan_out: usize, rng: &mut StdRng) -> Self {
        let w = uniform(rng, fan_in * fan_out, fan_in);
        let b = uniform(rng, fan_out, fan_in);
        Self {
            w,
            b,
            fan_in,
            fan_out,
        }
    }

    /// `y_n = W x_n + b` for the `n` rows of `x` (`n × fan_in`) into `y`
    /// (`n × fan_out`).
    pub fn forward(&self, x: &[f32], y: &mut [f32]) -> Result<(), Ms2lError> {
        let n = y.len() / self.fan_out;
        check_len("dense output", n * self.fan_out, y.len())?;
        check_len("dense input", n * self.fan_in, x.len())?;
        for (xn, yn) in x
            .chunks_exact(self.fan_in)
            .zip(y.chunks_exact_mut(self.fan_out))
        {
            for ((y, w), &b) in yn
                .iter_mut()
                .zip(self.w.chunks_exact(self.fan_in))
                .zip(&self.b)
            {
                *y = b + dot(w, xn);
            }
        }
        Ok(())
    }

    /// Given `δ = ∂L/∂y` (`n × fan_out`): `∂L/∂W += Σ_n δ_n x_nᵀ`,
    /// `∂L/∂b += Σ_n δ_n` and, when asked, `∂L/∂x = δ W` (overwritten).
    pub fn backward(
        &self,
        x: &[f32],
        dy: &[f32],
        (dw, db): LayerGrad,
        dx: Option<&mut [f32]>,
    ) -> Result<(), Ms2lError> {
        let n = dy.len() / self.fan_out;
        check_len("dense gradient", n * self.fan_out, dy.len())?;
        check_len("dense input", n * self.fan_in, x.len())?;
        check_len("dense weight gradient", self.w.len(), dw.len())?;
        check_len("dense bias gradient", self.b.len(), db.len())?;
        for (xn, dn) in x
            .chunks_exact(self.fan_in)
            .zip(dy.chunks_exact(self.fan_out))
        {
            for ((dw, &d), db) in dw.chunks_exact_mut(self.fan_in).zip(dn).zip(db.iter_mut()) {
                axpy(d, xn, dw);
                *db += d;
            }
        }
        if let Some(dx) = dx {
            check_len("dense input gradient", x.len(), dx.len())?;
            dx.fill(0.0);
            for (dxn, dn) in dx
                .chunks_exact_mut(self.fan_in)
                .zip(dy.chunks_exact(self.fan_out))
            {
                for (w, &d) in self.w.chunks_exact(self.fan_in).zip(dn) {
                    axpy(d, w, dxn);
                }
            }
        }
        Ok(())
    }
}

/// A convolution `k × k`, stride 2, padding `k / 2`, then a ReLU; `W` is
/// `c_out × (c_in · k · k)` (PyTorch's `(c_out, c_in, k, k)` layout).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Conv {
    pub w: Vec<f32>,
    pub b: Vec<f32>,
    pub c_out: usize,
    pub shape: ConvShape,
}

impl Conv {
    pub fn new(shape: ConvShape, c_out: usize, rng: &mut StdRng) -> Self {
        let fan_in = shape.rows();
        let w = uniform(rng, c_out * fan_in, fan_in);
        let b = uniform(rng, c_out, fan_in);
        Self { w, b, c_out, shape }
    }

    /// Output length `c_out · oh · ow` of one sample.
    pub fn out_len(&self) -> usize {
        self.c_out * self.shape.positions()
    }

    /// One sample: `y = max(W · im2col(x) + b, 0)`, `cols` a scratch buffer.
    pub fn forward(&self, x: &[f32], cols: &mut Vec<f32>, y: &mut [f32]) -> Result<(), Ms2lError> {
        let s = &self.shape;
        check_len("convolution input", s.in_len(), x.len())?;
        check_len("convolution output", self.out_len(), y.len())?;
        let (rows, p) = (s.rows(), s.positions());
        cols.resize(rows * p, 0.0);
        im2col(s, x, cols);
        for ((yc, w), &b) in y
            .chunks_exact_mut(p)
            .zip(self.w.chunks_exact(rows))
            .zip(&self.b)
        {
            yc.fill(b);
            for (&wk, col) in w.iter().zip(cols.chunks_exact(p)) {
                axpy(wk, col, yc);
            }
        }
        relu(y);
        Ok(())
    }

    /// One sample, given `δ = ∂L/∂(W · im2col(x) + b)` (the ReLU already
    /// applied): `∂L/∂W += δ · im2col(x)ᵀ`, `∂L/∂b += Σ_pos δ` and, when
    /// asked, `∂L/∂x = col2im(Wᵀ δ)` (overwritten).
    pub fn backward(
        &self,
        x: &[f32],
        dz: &[f32],
        cols: &mut Vec<f32>,
        (dw, db): LayerGrad,
        dx: Option<&mut [f32]>,
    ) -> Result<(), Ms2lError> {
        let s = &self.shape;
        check_len("convolution input", s.in_len(), x.len())?;
        check_len("convolution gradient", self.out_len(), dz.len())?;
        check_len("convolution weight gradient", self.w.len(), dw.len())?;
        check_len("convolution bias gradient", self.b.len(), db.len())?;
        let (rows, p) = (s.rows(), s.positions());
        cols.resize(rows * p, 0.0);
        im2col(s, x, cols);
        for ((d, dw), db) in dz
            .chunks_exact(p)
            .zip(dw.chunks_exact_mut(rows))
            .zip(db.iter_mut())
        {
            *db += d.iter().sum::<f32>();
            for (dwk, col) in dw.iter_mut().zip(cols.chunks_exact(p)) {
                *dwk += dot(d, col);
            }
        }
        if let Some(dx) = dx {
            check_len("convolution input gradient", s.in_len(), dx.len())?;
            // cols ← Wᵀ δ, then scattered back.
            cols.fill(0.0);
            for (d, w) in dz.chunks_exact(p).zip(self.w.chunks_exact(rows)) {
                for (&wk, dcol) in w.iter().zip(cols.chunks_exact_mut(p)) {
                    axpy(wk, d, dcol);
                }
            }
            dx.fill(0.0);
            col2im(s, cols, dx);
        }
        Ok(())
    }
}
