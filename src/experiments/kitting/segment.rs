//! Stage 2, segmentation: the sticky HDP-VAR-HMM on the demonstrations' IMP
//! features, scored against the demonstrator's skills.

use super::{stage, KittingError};
use crate::hmm::HdpVarHmmParams;
use crate::segment::{score_against_truth, segment, SegmentOptions, TruthScores};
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
    let mut per_demo = Vec::new();
    let mut all_states = Vec::new();
    let mut all_time = Vec::new();
    let mut all_truth = Vec::new();
    let mut offset = 0.0;
    for (rec, lab) in recs.iter().zip(&seg.labelled) {
        let name = rec.path.file_name().map_or_else(
            || rec.path.display().to_string(),
            |f| f.to_string_lossy().into_owned(),
        );
        per_demo.push(score_against_truth(
            &name,
            lab,
            &rec.labels[0],
            &[],
            0.25,
            &[],
        ));
        all_states.extend_from_slice(&lab.states);
        all_time.extend(lab.time.iter().map(|t| t + offset));
        all_truth.extend_from_slice(&rec.labels[0]);
        offset = all_time.last().copied().unwrap_or(0.0) + 1.0;
    }
    let pooled = crate::segment::Labelled {
        time: all_time,
        states: all_states,
    };
    let overall = score_against_truth("overall", &pooled, &all_truth, &[], 0.25, &[]);
    Ok(SegmentationSummary {
        overall,
        per_demo,
        settings: format!(
            "IMP features, standardised, block average {downsample}, min duration 0.5 s, L = 12, 150 iterations, 2 chains"
        ),
    })
}
