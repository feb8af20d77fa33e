//! The gradient of a network's output with respect to its input row (for
//! saliency maps): reverse-mode differentiation as in [`Net::backward`], but
//! carried down through the first convolution to the image planes.

use super::super::layers::{check_len, relu_back};
use super::{Acts, Net};
use crate::ms2l::features::PLANES;
use crate::ms2l::Ms2lError;

impl Net {
    /// `∂(dout · o(x))/∂x` for one input `row`: with `dout` the unit vector
    /// `e_k`, the gradient `∂o_k/∂x` of output `k`. The result has the row's
    /// length; entries of image planes the convolutions do not read are 0.
    pub fn input_grad(&self, row: &[f32], dout: &[f32]) -> Result<Vec<f32>, Ms2lError> {
        let mut acts = Acts::default();
        self.forward(&[row], &mut acts)?;
        check_len("output gradient", acts.output().len(), dout.len())?;
        let mut grads = self.zero_grads();
        let nc = self.convs.len();
        let (mut d, mut dx) = (dout.to_vec(), Vec::new());
        for (l, layer) in self.dense.iter().enumerate().rev() {
            let (gw, gb) = grads[2 * (nc + l)..].split_at_mut(1);
            dx.resize(acts.dense[l].len(), 0.0);
            layer.backward(&acts.dense[l], &d, (&mut gw[0], &mut gb[0]), Some(&mut dx))?;
            if l > 0 {
                relu_back(&acts.dense[l], &mut dx);
            }
            std::mem::swap(&mut d, &mut dx);
        }
        if nc == 0 {
            return Ok(d);
        }
        let mut out = vec![0.0; row.len()];
        let plane = self.image[0] * self.image[1];
        let last_len = self.convs[nc - 1].out_len();
        // The sonars pass straight into the first dense layer.
        out[PLANES * plane..].copy_from_slice(&d[last_len..]);
        let (mut da, mut dprev) = (d[..last_len].to_vec(), Vec::new());
        for (i, c) in self.convs.iter().enumerate().rev() {
            relu_back(&acts.conv[i], &mut da);
            let x = match i {
                0 => self.split(row).0,
                _ => &acts.conv[i - 1][..],
            };
            dprev.resize(c.shape.in_len(), 0.0);
            let (gw, gb) = grads[2 * i..].split_at_mut(1);
            c.backward(
                x,
                &da,
                &mut acts.cols,
                (&mut gw[0], &mut gb[0]),
                Some(&mut dprev),
            )?;
            std::mem::swap(&mut da, &mut dprev);
        }
        let (first, count) = self.input.planes();
        out[first * plane..(first + count) * plane].copy_from_slice(&da);
        Ok(out)
    }
}
