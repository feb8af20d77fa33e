//! VAR(r) regressors: for each sample `t ≥ r` the target `y_t` and the lagged
//! regressor `ȳ_t = [y_{t−1}; …; y_{t−r}; 1]` (the trailing 1 only with an affine
//! term), so that `y_t = A ȳ_t + e_t` with `A = [A_1 … A_r b]` (d×p).

use super::NumericsError;
use crate::signal::TimeSeries;

/// Targets and regressors of one sequence, row-major.
#[derive(Debug, Clone)]
pub struct Design {
    /// Output dimension d.
    pub d: usize,
    /// Regressor dimension p = d·r (+1 with an affine term).
    pub p: usize,
    /// AR order r: the first r samples of the sequence are conditioning only.
    pub ar_order: usize,
    /// Number of modelled samples n = T − r.
    pub n: usize,
    /// Targets, n×d.
    pub y: Vec<f64>,
    /// Regressors, n×p.
    pub x: Vec<f64>,
}

impl Design {
    /// Regressor dimension for `d` outputs, order `r`, optional affine term.
    pub fn regressor_dim(d: usize, r: usize, affine: bool) -> usize {
        d * r + usize::from(affine)
    }

    /// Build from a series; needs more than `r` samples.
    pub fn new(series: &TimeSeries, ar_order: usize, affine: bool) -> Result<Self, NumericsError> {
        Self::from_rows(&series.data, series.dim(), ar_order, affine)
    }

    /// Build from row-major samples with `d` channels.
    pub fn from_rows(
        data: &[f64],
        d: usize,
        ar_order: usize,
        affine: bool,
    ) -> Result<Self, NumericsError> {
        let t_len = data.len() / d.max(1);
        if t_len <= ar_order {
            return Err(NumericsError::TooShort {
                samples: t_len,
                order: ar_order,
            });
        }
        let p = Self::regressor_dim(d, ar_order, affine);
        let n = t_len - ar_order;
        let mut y = Vec::with_capacity(n * d);
        let mut x = Vec::with_capacity(n * p);
        for t in ar_order..t_len {
            y.extend_from_slice(&data[t * d..(t + 1) * d]);
            for lag in 1..=ar_order {
                x.extend_from_slice(&data[(t - lag) * d..(t - lag + 1) * d]);
            }
            if affine {
                x.push(1.0);
            }
        }
        Ok(Self {
            d,
            p,
            ar_order,
            n,
            y,
            x,
        })
    }

    /// Target of modelled sample `t`.
    #[inline]
    pub fn y(&self, t: usize) -> &[f64] {
        &self.y[t * self.d..(t + 1) * self.d]
    }

    /// Regressor of modelled sample `t`.
    #[inline]
    pub fn x(&self, t: usize) -> &[f64] {
        &self.x[t * self.p..(t + 1) * self.p]
    }
}
