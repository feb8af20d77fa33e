//! Per-column standardisation `x' = (x - mean) / std`, fitted on training data and
//! stored with a model so that live data is transformed exactly as training data.

use super::{SeriesError, TimeSeries};
use serde::{Deserialize, Serialize};

/// Column means and standard deviations fitted on a training set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Standardizer {
    /// Column names the transform applies to, in order.
    pub columns: Vec<String>,
    /// Per-column mean.
    pub mean: Vec<f64>,
    /// Per-column standard deviation. A constant column keeps std 1 (it is only
    /// centred), so that it is never divided by zero.
    pub std: Vec<f64>,
}

impl Standardizer {
    /// Fit on all samples of all `series` (which must share columns).
    pub fn fit(series: &[TimeSeries]) -> Result<Self, SeriesError> {
        let first = series.first().ok_or(SeriesError::NoSeries)?;
        let d = first.dim();
        let mut n = 0usize;
        let mut sum = vec![0.0; d];
        let mut sq = vec![0.0; d];
        for s in series {
            if s.columns != first.columns {
                return Err(SeriesError::ColumnsDiffer {
                    first: first.columns.clone(),
                    other: s.columns.clone(),
                });
            }
            for t in 0..s.len() {
                for (i, v) in s.row(t).iter().enumerate() {
                    sum[i] += v;
                }
            }
            n += s.len();
        }
        if n == 0 {
            return Err(SeriesError::NoSample);
        }
        let mean: Vec<f64> = sum.iter().map(|s| s / n as f64).collect();
        for s in series {
            for t in 0..s.len() {
                for (i, v) in s.row(t).iter().enumerate() {
                    sq[i] += (v - mean[i]) * (v - mean[i]);
                }
            }
        }
        let std = sq
            .iter()
            .map(|q| {
                let sd = (q / n as f64).sqrt();
                if sd > 0.0 {
                    sd
                } else {
                    1.0
                }
            })
            .collect();
        Ok(Self {
            columns: first.columns.clone(),
            mean,
            std,
        })
    }

    /// The identity transform for `columns`.
    pub fn identity(columns: &[String]) -> Self {
        Self {
            columns: columns.to_vec(),
            mean: vec![0.0; columns.len()],
            std: vec![1.0; columns.len()],
        }
    }

    /// Transform one sample in place.
    pub fn apply_row(&self, row: &mut [f64]) {
        for ((v, m), s) in row.iter_mut().zip(&self.mean).zip(&self.std) {
            *v = (*v - m) / s;
        }
    }

    /// Transform a series (its columns must match).
    pub fn apply(&self, series: &TimeSeries) -> Result<TimeSeries, SeriesError> {
        if series.columns != self.columns {
            return Err(SeriesError::Columns {
                found: series.columns.clone(),
                expected: self.columns.clone(),
            });
        }
        let mut out = series.clone();
        let d = out.dim();
        for row in out.data.chunks_mut(d) {
            self.apply_row(row);
        }
        Ok(out)
    }
}
