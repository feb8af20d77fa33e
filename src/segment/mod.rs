//! Segmenting demonstrations: recordings → (standardise, block-average) → sticky
//! HDP-VAR-HMM → one state label per input row, plus the evaluation against a
//! ground-truth column.
//!
//! **Time scale.** Force/torque is logged at 100–1000 Hz, but the phases of a
//! task last seconds. At the logging rate a VAR(1) mostly models sensor noise and
//! the sampler splits phases wherever the noise changes character (the
//! over-segmentation seen with off-the-shelf HDP-AR-HMMs: a boundary every
//! ~0.25 s). `downsample = k` averages non-overlapping blocks of k samples (a
//! boxcar anti-aliasing filter followed by decimation) before fitting, so that
//! the VAR dynamics describe the motion. Every input row gets the label of its
//! block, so the output still has one label per row.
//!
//! [`score`]: the labels against a ground-truth column, per recording and pooled.

use crate::hmm::{fit_valid, Design, FitResult, HdpVarHmmParams, HmmError, SegmentationModel};
use crate::signal::{Recording, Standardizer, TimeSeries};
use serde::{Deserialize, Serialize};

mod report;
mod score;
pub use report::{SegmentReport, TruthReport};
pub use score::{
    score_against_truth, score_recordings, KeyBoundary, KeyBoundaryError, ScoredSegmentation,
    TruthScores,
};

/// Options of a segmentation run besides the sampler's hyper-parameters.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SegmentOptions {
    /// Standardise each column on the training data.
    pub standardize: bool,
    /// Average non-overlapping blocks of this many samples before fitting (1 = off).
    pub downsample: usize,
    /// Minimum duration of a segment in seconds (0 = none); converted to the
    /// sampler's minimum dwell D = max(1, round(min_duration / (period · downsample))),
    /// with the period the median sampling period of the first recording.
    pub min_duration_s: f64,
}

/// A labelled recording: one state per input row, numbered 0.. in order of first
/// appearance over all recordings.
#[derive(Debug, Clone)]
pub struct Labelled {
    /// Input time stamps.
    pub time: Vec<f64>,
    /// State per input row.
    pub states: Vec<usize>,
}

/// Output of [`segment`].
#[derive(Debug)]
pub struct Segmentation {
    /// The stored model.
    pub model: SegmentationModel,
    /// Labels per recording.
    pub labelled: Vec<Labelled>,
    /// The sampler's raw result (traces, best chain).
    pub fit: FitResult,
    /// Number of distinct states in the labels.
    pub states_used: usize,
}

/// Average non-overlapping blocks of `k` rows (the last, shorter block too).
pub fn block_average(series: &TimeSeries, k: usize) -> TimeSeries {
    if k <= 1 {
        return series.clone();
    }
    let d = series.dim();
    let mut time = Vec::new();
    let mut data = Vec::new();
    for start in (0..series.len()).step_by(k) {
        let end = (start + k).min(series.len());
        let m = (end - start) as f64;
        time.push(series.time[start..end].iter().sum::<f64>() / m);
        for i in 0..d {
            data.push((start..end).map(|t| series.row(t)[i]).sum::<f64>() / m);
        }
    }
    TimeSeries {
        time,
        columns: series.columns.clone(),
        data,
    }
}

/// Fit the segmentation model on `recordings` and label every row.
pub fn segment<F: Fn() + Sync>(
    recordings: &[Recording],
    time_column: &str,
    params: &HdpVarHmmParams,
    opts: &SegmentOptions,
    on_iteration: F,
) -> Result<Segmentation, HmmError> {
    let params = &params.checked().map_err(HmmError::Param)?;
    let series: Vec<TimeSeries> = recordings.iter().map(|r| r.series.clone()).collect();
    let standardizer = if opts.standardize {
        Standardizer::fit(&series)?
    } else {
        Standardizer::identity(
            &series
                .first()
                .ok_or_else(|| HmmError::Data("no input".into()))?
                .columns,
        )
    };
    let k = opts.downsample.max(1);
    let mut designs = Vec::new();
    for (r, s) in recordings.iter().zip(&series) {
        let st = standardizer
            .apply(s)
            .map_err(|e| HmmError::Data(format!("{}: {e}", r.path.display())))?;
        let ds = block_average(&st, k);
        let design = Design::new(&ds, params.ar_order(), params.affine())
            .map_err(|e| HmmError::Data(format!("{}: {e}", r.path.display())))?;
        designs.push(design);
    }
    let period = recordings[0].series.sample_period() * k as f64;
    let mut builder = HdpVarHmmParams::from(params.clone());
    if opts.min_duration_s > 0.0 && period > 0.0 {
        builder = builder.min_dwell(((opts.min_duration_s / period).round() as usize).max(1));
    }
    let params = &builder.check().map_err(HmmError::Param)?;
    let result = fit_valid(&designs, params, on_iteration)?;
    // Relabel in order of first appearance.
    let mut order: Vec<Option<usize>> = vec![None; params.truncation()];
    let mut next = 0;
    let mut labelled = Vec::new();
    for (r, z) in recordings.iter().zip(&result.states) {
        let n_rows = r.series.len();
        let mut states = Vec::with_capacity(n_rows);
        for row in 0..n_rows {
            let block = row / k;
            // Blocks before the AR order take the state of the first modelled block.
            let idx = block.saturating_sub(params.ar_order()).min(z.len() - 1);
            let raw = z[idx];
            let lab = *order[raw].get_or_insert_with(|| {
                next += 1;
                next - 1
            });
            states.push(lab);
        }
        labelled.push(Labelled {
            time: r.series.time.clone(),
            states,
        });
    }
    let model = SegmentationModel {
        columns: standardizer.columns.clone(),
        time_column: time_column.to_string(),
        standardizer,
        downsample: k,
        hmm: result.model.clone(),
        training_files: recordings
            .iter()
            .map(|r| r.path.display().to_string())
            .collect(),
    };
    Ok(Segmentation {
        model,
        labelled,
        fit: result,
        states_used: next,
    })
}
