//! The forward and backward passes of a [`Net`] over a batch of rows.

use super::super::layers::{check_len, relu, relu_back};
use super::{Acts, Net};
use crate::ms2l::Ms2lError;

impl Net {
    /// Forward the batch `rows` (each of [`Net::input_len`]), keeping the
    /// activations in `acts`.
    pub fn forward(&self, rows: &[&[f32]], acts: &mut Acts) -> Result<(), Ms2lError> {
        let n = rows.len();
        let dim = self.input_len();
        for r in rows {
            check_len("network input row", dim, r.len())?;
        }
        acts.n = n;
        acts.conv.resize(self.convs.len(), Vec::new());
        acts.dense.resize(self.dense.len() + 1, Vec::new());
        let flat = self.dense.first().map_or(0, |d| d.fan_in);
        let mut h0 = std::mem::take(&mut acts.dense[0]);
        h0.clear();
        h0.reserve(n * flat);
        if self.convs.is_empty() {
            rows.iter().for_each(|r| h0.extend_from_slice(r));
        } else {
            self.forward_convs(rows, acts)?;
            let last = acts.conv.last().map_or(&[][..], Vec::as_slice);
            let len = self.convs.last().map_or(0, |c| c.out_len());
            for (r, maps) in rows.iter().zip(last.chunks_exact(len.max(1))) {
                h0.extend_from_slice(maps);
                h0.extend_from_slice(self.split(r).1);
            }
        }
        check_len("dense input", n * flat, h0.len())?;
        acts.dense[0] = h0;
        let last = self.dense.len().saturating_sub(1);
        for (l, d) in self.dense.iter().enumerate() {
            let (done, rest) = acts.dense.split_at_mut(l + 1);
            let y = &mut rest[0];
            y.resize(n * d.fan_out, 0.0);
            d.forward(&done[l], y)?;
            if l < last {
                relu(y);
            }
        }
        Ok(())
    }

    /// The convolutions of every sample.
    fn forward_convs(&self, rows: &[&[f32]], acts: &mut Acts) -> Result<(), Ms2lError> {
        for (i, c) in self.convs.iter().enumerate() {
            let len = c.out_len();
            let (done, rest) = acts.conv.split_at_mut(i);
            let y = &mut rest[0];
            y.resize(rows.len() * len, 0.0);
            for (s, (r, ys)) in rows.iter().zip(y.chunks_exact_mut(len)).enumerate() {
                let x = match i {
                    0 => self.split(r).0,
                    _ => {
                        let prev = c.shape.in_len();
                        &done[i - 1][s * prev..(s + 1) * prev]
                    }
                };
                c.forward(x, &mut acts.cols, ys)?;
            }
        }
        Ok(())
    }

    /// Accumulate `∂L/∂θ` into `grads` (shaped as [`Net::tensors`]) given the
    /// batch's activations and `dout = ∂L/∂output` (`n × outputs`).
    pub fn backward(
        &self,
        rows: &[&[f32]],
        acts: &mut Acts,
        dout: &[f32],
        grads: &mut [Vec<f32>],
    ) -> Result<(), Ms2lError> {
        check_len("parameter gradients", self.tensors().len(), grads.len())?;
        check_len("batch", acts.n, rows.len())?;
        let nc = self.convs.len();
        let mut d = dout.to_vec();
        let mut dx = Vec::new();
        for (l, layer) in self.dense.iter().enumerate().rev() {
            let (gw, gb) = grads[2 * (nc + l)..].split_at_mut(1);
            let want = l > 0 || nc > 0;
            dx.resize(if want { acts.dense[l].len() } else { 0 }, 0.0);
            let dxo = want.then_some(&mut dx[..]);
            layer.backward(&acts.dense[l], &d, (&mut gw[0], &mut gb[0]), dxo)?;
            if l > 0 {
                relu_back(&acts.dense[l], &mut dx);
            }
            std::mem::swap(&mut d, &mut dx);
        }
        if nc > 0 {
            self.backward_convs(rows, acts, &d, grads)?;
        }
        Ok(())
    }

    /// The convolutions' part of [`Net::backward`], sample by sample, from
    /// `dflat = ∂L/∂(first dense input)`.
    fn backward_convs(
        &self,
        rows: &[&[f32]],
        acts: &mut Acts,
        dflat: &[f32],
        grads: &mut [Vec<f32>],
    ) -> Result<(), Ms2lError> {
        let flat = self.dense.first().map_or(0, |d| d.fan_in);
        let nc = self.convs.len();
        let (mut da, mut dprev) = (Vec::new(), Vec::new());
        for (s, r) in rows.iter().enumerate() {
            let last_len = self.convs[nc - 1].out_len();
            da.clear();
            da.extend_from_slice(&dflat[s * flat..][..last_len]);
            for (i, c) in self.convs.iter().enumerate().rev() {
                let len = c.out_len();
                relu_back(&acts.conv[i][s * len..][..len], &mut da);
                let x = match i {
                    0 => self.split(r).0,
                    _ => &acts.conv[i - 1][s * c.shape.in_len()..][..c.shape.in_len()],
                };
                dprev.resize(if i > 0 { c.shape.in_len() } else { 0 }, 0.0);
                let dx = (i > 0).then_some(&mut dprev[..]);
                let (gw, gb) = grads[2 * i..].split_at_mut(1);
                c.backward(x, &da, &mut acts.cols, (&mut gw[0], &mut gb[0]), dx)?;
                std::mem::swap(&mut da, &mut dprev);
            }
        }
        Ok(())
    }
}
