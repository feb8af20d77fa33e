//! Stage 2, segmentation: the sticky HDP-VAR-HMM on the demonstrations' IMP
//! features, scored against the demonstrator's skills.

use super::{stage, KittingError};
use crate::hmm::HdpVarHmmParams;
use crate::segment::{score_recordings, segment, Labelled, SegmentOptions, TruthScores};
use crate::signal::{read_csv, CsvSpec, IMP_FEATURE_NAMES};
use serde::Serialize;
use std::path::PathBuf;

/// Segmentation of the demonstrations against the demonstrator's skills.
#[derive(Debug, Clone, Serialize)]
pub struct SegmentationSummary {
    /// Pooled scores.
    pub overall: TruthScores,
    /// Per demonstration.
    pub per_demo: Vec<TruthScores>,
    /// Settings used.
    pub settings: String,
}

/// Boundary tolerance of the scores (s), as the segmentation issue's targets.
const BOUNDARY_TOLERANCE_S: f64 = 0.25;

/// Segment the demonstrations' IMP features (standardised, 10 Hz block
/// averages, 0.5 s minimum duration, truncation 12) and score against `skill_id`.
pub fn segment_demos(files: &[PathBuf], seed: u64) -> Result<SegmentationSummary, KittingError> {
    let spec = CsvSpec {
        columns: Some(IMP_FEATURE_NAMES.iter().map(|s| s.to_string()).collect()),
        time_column: "time".into(),
        label_columns: vec!["skill_id".into()],
        text_columns: vec![],
    };
    let recs = files
        .iter()
        .map(|f| read_csv(f, &spec).map_err(stage("segmentation")))
        .collect::<Result<Vec<_>, _>>()?;
    let period = recs
        .first()
        .map(|r| r.series.sample_period())
        .unwrap_or(0.02);
    let downsample = ((0.1 / period).round() as usize).max(1);
    let opts = SegmentOptions {
        standardize: true,
        downsample,
        min_duration_s: 0.5,
    };
    let params = HdpVarHmmParams::default()
        .truncation(12)
        .iterations(150)
        .burn_in(50)
        .chains(2)
        .seed(seed);
    let seg = segment(&recs, "time", &params, &opts, || {}).map_err(stage("segmentation"))?;
    let names: Vec<String> = recs
        .iter()
        .map(|r| {
            r.path.file_name().map_or_else(
                || r.path.display().to_string(),
                |f| f.to_string_lossy().into_owned(),
            )
        })
        .collect();
    let inputs: Vec<(String, &Labelled, &[i64])> = names
        .into_iter()
        .zip(recs.iter().zip(&seg.labelled))
        .map(|(n, (r, l))| (n, l, r.labels[0].as_slice()))
        .collect();
    let scored = score_recordings(&inputs, &[], BOUNDARY_TOLERANCE_S, &[]);
    let (overall, per_demo) = (scored.overall, scored.per_file);
    Ok(SegmentationSummary {
        overall,
        per_demo,
        settings: format!(
            "IMP features, standardised, block average {downsample}, min duration 0.5 s, L = 12, 150 iterations, 2 chains"
        ),
    })
}
