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

use crate::hmm::metrics::{
    boundary_score, boundary_times, many_to_one_accuracy, matched_accuracy, nmi, BoundaryScore,
};
use crate::hmm::{fit_valid, Design, FitResult, HdpVarHmmParams, HmmError, SegmentationModel};
use crate::signal::{Recording, Standardizer, TimeSeries};
use serde::{Deserialize, Serialize};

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

/// A boundary of interest in the ground truth: leaving label `from` and/or
/// entering label `to` (`None` = any).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KeyBoundary {
    /// Label left (None = any).
    pub from: Option<i64>,
    /// Label entered (None = any).
    pub to: Option<i64>,
}

/// Errors parsing a [`KeyBoundary`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KeyBoundaryError {
    /// No `>`.
    #[error("key boundary `{0}`: expected FROM>TO, FROM> or >TO")]
    Syntax(String),
    /// A side is not an integer label.
    #[error("key boundary `{boundary}`: `{label}` is not an integer label")]
    Label {
        /// The boundary as given.
        boundary: String,
        /// The side that does not parse.
        label: String,
    },
}

impl std::str::FromStr for KeyBoundary {
    type Err = KeyBoundaryError;
    /// Parse `FROM>TO`, `FROM>` or `>TO`.
    fn from_str(s: &str) -> Result<Self, KeyBoundaryError> {
        let (a, b) = s
            .split_once('>')
            .ok_or_else(|| KeyBoundaryError::Syntax(s.to_string()))?;
        let parse = |x: &str| -> Result<Option<i64>, KeyBoundaryError> {
            if x.trim().is_empty() {
                Ok(None)
            } else {
                x.trim()
                    .parse()
                    .map(Some)
                    .map_err(|_| KeyBoundaryError::Label {
                        boundary: s.to_string(),
                        label: x.to_string(),
                    })
            }
        };
        Ok(Self {
            from: parse(a)?,
            to: parse(b)?,
        })
    }
}

/// Scores of one recording (or all of them pooled) against ground truth.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TruthScores {
    /// File (or "overall").
    pub file: String,
    /// Hungarian-matched frame accuracy.
    pub accuracy: f64,
    /// Many-to-one frame accuracy (several states may serve one label).
    pub many_to_one: f64,
    /// Normalised mutual information.
    pub nmi: f64,
    /// Boundary precision/recall/F1 against all true boundaries.
    pub boundaries: BoundaryScore,
    /// Boundary F1 against the key boundaries only (if any were given).
    pub key_boundaries: Option<BoundaryScore>,
    /// Predicted segments per recording (mean for "overall").
    pub segments: f64,
    /// Mean predicted segment duration (s).
    pub mean_segment_s: f64,
}

/// Evaluate labels against a truth column. Rows whose truth is `ignore` (e.g. -1)
/// are left out of the frame metrics. `truth_map` rewrites truth labels first
/// (e.g. merge two phases).
pub fn score_against_truth(
    file: &str,
    labelled: &Labelled,
    truth: &[i64],
    truth_map: &[(i64, i64)],
    tolerance: f64,
    keys: &[KeyBoundary],
) -> TruthScores {
    let truth: Vec<i64> = truth
        .iter()
        .map(|t| {
            truth_map
                .iter()
                .find(|(a, _)| a == t)
                .map(|(_, b)| *b)
                .unwrap_or(*t)
        })
        .collect();
    let keep: Vec<usize> = (0..truth.len()).filter(|&i| truth[i] >= 0).collect();
    let tt: Vec<i64> = keep.iter().map(|&i| truth[i]).collect();
    let pp: Vec<usize> = keep.iter().map(|&i| labelled.states[i]).collect();
    let pred_b = boundary_times(&labelled.time, &labelled.states);
    let true_b = boundary_times(&labelled.time, &truth);
    let key_b: Vec<f64> = truth
        .windows(2)
        .enumerate()
        .filter(|(_, w)| {
            w[0] != w[1]
                && keys
                    .iter()
                    .any(|k| k.from.is_none_or(|f| f == w[0]) && k.to.is_none_or(|t| t == w[1]))
        })
        .map(|(i, _)| labelled.time[i + 1])
        .collect();
    let duration = labelled.time.last().copied().unwrap_or(0.0)
        - labelled.time.first().copied().unwrap_or(0.0);
    let segments = pred_b.len() + 1;
    TruthScores {
        file: file.to_string(),
        accuracy: matched_accuracy(&tt, &pp),
        many_to_one: many_to_one_accuracy(&tt, &pp),
        nmi: nmi(&tt, &pp),
        boundaries: boundary_score(&pred_b, &true_b, tolerance),
        key_boundaries: (!keys.is_empty()).then(|| boundary_score(&pred_b, &key_b, tolerance)),
        segments: segments as f64,
        mean_segment_s: duration / segments as f64,
    }
}
