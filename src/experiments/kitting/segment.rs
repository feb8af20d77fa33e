//! Stage 2, segmentation: the sticky HDP-VAR-HMM on signals of the
//! demonstrations, scored against the demonstrator's skills.
//!
//! Settings ([`SegmentSignals`]): the six IMP features (scored only, when the
//! primitives come from the labels), and the signals the robot learns its
//! primitives from — the signed tool velocity `ee_v{x,y,z}`, what a user of
//! this robot records anyway (the arm's twist). Signed motion separates the
//! directions (down to the object, up with it, across to the container) that
//! the IMP magnitudes confuse; a Gaussian emission per state keeps the sign a
//! VAR(1) loses, and every skill's final dwell joins its motion, so boundaries
//! fall where motions start ([`SegmentSignals::Motion`]). The earlier setting
//! with the gripper command ([`SegmentSignals::MotionAndGripper`]) is kept for
//! comparison (docs/results-segmentation.md measures all three).

use super::{stage, KittingError};
use crate::hmm::HdpVarHmmParams;
use crate::segment::{score_recordings, segment, Labelled, RestRule, SegmentOptions, TruthScores};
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

/// Which signals of the demonstrations are segmented.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SegmentSignals {
    /// The six IMP features; 150 iterations.
    ImpFeatures,
    /// Tool velocity and gripper command; 300 iterations (chosen on one
    /// data set, measured on two others: docs/results-segmentation.md).
    MotionAndGripper,
    /// Tool velocity alone, a Gaussian emission per state (VAR order 0),
    /// E[Σ_k] = 0.05 Cov(y), rest segments joined to the motion before them
    /// ([`crate::segment::RestRule`]), L = 20, 400 iterations (chosen on one
    /// data set, measured on three others: docs/results-segmentation.md).
    Motion,
}

/// Rest threshold of [`SegmentSignals::Motion`]: mean tool speed, m/s.
const REST_SPEED_M_S: f64 = 0.05;

impl SegmentSignals {
    /// The CSV columns.
    pub fn columns(self) -> Vec<String> {
        match self {
            Self::ImpFeatures => IMP_FEATURE_NAMES.iter().map(|s| s.to_string()).collect(),
            Self::MotionAndGripper => ["ee_vx", "ee_vy", "ee_vz", "gripper_closed"]
                .map(String::from)
                .to_vec(),
            Self::Motion => ["ee_vx", "ee_vy", "ee_vz"].map(String::from).to_vec(),
        }
    }

    fn iterations(self) -> usize {
        match self {
            Self::ImpFeatures => 150,
            Self::MotionAndGripper => 300,
            Self::Motion => 400,
        }
    }

    /// The sampler's model settings (truncation, VAR order, s_F).
    fn params(self) -> HdpVarHmmParams {
        match self {
            Self::ImpFeatures | Self::MotionAndGripper => HdpVarHmmParams::default().truncation(12),
            Self::Motion => HdpVarHmmParams::default()
                .truncation(20)
                .ar_order(0)
                .s_f(0.05),
        }
    }

    /// Which segments are rests joined to the motion before them.
    fn rest(self) -> Option<RestRule> {
        match self {
            Self::ImpFeatures | Self::MotionAndGripper => None,
            Self::Motion => Some(RestRule {
                columns: vec![0, 1, 2],
                speed: REST_SPEED_M_S,
            }),
        }
    }

    fn name(self) -> &'static str {
        match self {
            Self::ImpFeatures => "IMP features",
            Self::MotionAndGripper => "tool velocity and gripper command",
            Self::Motion => "tool velocity, VAR(0), s_F 0.05, rests joined to their motion",
        }
    }
}

/// Segment the demonstrations' IMP features and score against `skill_id`
/// ([`segment_demos_with`]).
pub fn segment_demos(files: &[PathBuf], seed: u64) -> Result<SegmentationSummary, KittingError> {
    segment_demos_with(files, seed, SegmentSignals::ImpFeatures).map(|s| s.0)
}

/// Segment `signals` of the demonstrations (standardised, 10 Hz block
/// averages, 0.5 s minimum duration, 2 chains, the model of
/// [`SegmentSignals`]) and score
/// against `skill_id`; also returns the labels per row.
pub fn segment_demos_with(
    files: &[PathBuf],
    seed: u64,
    signals: SegmentSignals,
) -> Result<(SegmentationSummary, Vec<Labelled>), KittingError> {
    let iterations = signals.iterations();
    let spec = CsvSpec {
        columns: Some(signals.columns()),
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
        rest: signals.rest(),
    };
    let params = signals
        .params()
        .iterations(iterations)
        .burn_in(iterations / 3)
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
    let summary = SegmentationSummary {
        overall,
        per_demo,
        settings: format!(
            "{}, standardised, block average {downsample}, min duration 0.5 s, L = {}, {iterations} iterations, 2 chains",
            signals.name(),
            params.checked().map_or(0, |p| p.truncation())
        ),
    };
    Ok((summary, seg.labelled))
}
