//! Gaussian basis functions `ψ_i(x) = exp(−h_i (x − c_i)²)` of the forcing term
//! (Ijspeert 2013 eq. 2.3).
//!
//! The centres are spaced evenly in *time* over the movement, `c_i = exp(−α_x i/(N−1))`,
//! so that every part of the movement gets the same number of basis functions even
//! though the phase decays exponentially. Each width comes from the spacing to the
//! next centre, `h_i = 1 / (c_{i+1} − c_i)²` (the last reuses its neighbour's), so that
//! neighbouring functions overlap at `exp(−1)` of their peak.

use serde::{Deserialize, Serialize};

/// Centres and widths of `N` Gaussian basis functions on the phase.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaussianBasis {
    /// Centres `c_i` in phase units, decreasing from 1 to `exp(−α_x)`.
    pub centres: Vec<f64>,
    /// Widths `h_i` (inverse squared length scales).
    pub widths: Vec<f64>,
}

impl GaussianBasis {
    /// `n ≥ 2` basis functions spaced evenly in time for a phase gain `alpha_x`.
    pub fn new(n: usize, alpha_x: f64) -> Self {
        let n = n.max(2);
        let centres: Vec<f64> = (0..n)
            .map(|i| (-alpha_x * i as f64 / (n - 1) as f64).exp())
            .collect();
        let mut widths: Vec<f64> = centres
            .windows(2)
            .map(|w| 1.0 / ((w[0] - w[1]) * (w[0] - w[1])))
            .collect();
        let last = widths[widths.len() - 1];
        widths.push(last);
        Self { centres, widths }
    }

    /// Number of basis functions.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// True when there is no basis function.
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// Raw activations `ψ_i(x)` written into `out` (length [`len`](Self::len)).
    pub fn activations(&self, x: f64, out: &mut [f64]) {
        for ((o, c), h) in out.iter_mut().zip(&self.centres).zip(&self.widths) {
            *o = (-h * (x - c) * (x - c)).exp();
        }
    }

    /// Regression features of the forcing term, `φ_i(x) = ψ_i(x) / Σ_j ψ_j(x) · x`
    /// (Ijspeert 2013 eq. 2.3 without the amplitude), written into `out`.
    ///
    /// The normalisation is done in log space (the largest exponent is subtracted
    /// first), so it stays finite even far outside the centres.
    pub fn features(&self, x: f64, out: &mut [f64]) {
        let mut max = f64::NEG_INFINITY;
        for ((o, c), h) in out.iter_mut().zip(&self.centres).zip(&self.widths) {
            *o = -h * (x - c) * (x - c);
            max = max.max(*o);
        }
        let mut sum = 0.0;
        for o in out.iter_mut() {
            *o = (*o - max).exp();
            sum += *o;
        }
        let scale = if sum > 0.0 { x / sum } else { 0.0 };
        for o in out.iter_mut() {
            *o *= scale;
        }
    }
}
