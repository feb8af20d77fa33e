//! Scoring a segmentation against a ground-truth label column: frame metrics
//! (Hungarian and many-to-one accuracy, NMI), boundary precision / recall / F1
//! within a tolerance, and key boundaries; per recording and pooled.

use super::Labelled;
use crate::hmm::metrics::{
    boundary_score, boundary_times, many_to_one_accuracy, matched_accuracy, nmi, BoundaryScore,
};
use serde::{Deserialize, Serialize};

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

/// Scores of every recording and of all of them pooled.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ScoredSegmentation {
    /// One per recording, in order.
    pub per_file: Vec<TruthScores>,
    /// Pooled: frame metrics on the concatenation (states are shared across
    /// recordings), boundary counts summed over recordings (no boundary at a
    /// join), segments and segment duration averaged per recording.
    pub overall: TruthScores,
}

/// Score each recording `(name, labels, truth)` and all of them pooled (see
/// [`ScoredSegmentation::overall`]), with [`score_against_truth`]'s options.
pub fn score_recordings(
    recordings: &[(String, &Labelled, &[i64])],
    truth_map: &[(i64, i64)],
    tolerance: f64,
    keys: &[KeyBoundary],
) -> ScoredSegmentation {
    let per_file: Vec<TruthScores> = recordings
        .iter()
        .map(|(name, l, truth)| score_against_truth(name, l, truth, truth_map, tolerance, keys))
        .collect();
    let (mut time, mut states, mut truth) = (Vec::new(), Vec::new(), Vec::new());
    let mut offset = 0.0;
    for (_, l, t) in recordings {
        // Shift each recording's clock so the pooled series stays increasing.
        let t0 = l.time.first().copied().unwrap_or(0.0);
        time.extend(l.time.iter().map(|t| t - t0 + offset));
        offset = time.last().copied().unwrap_or(0.0) + 1e6;
        states.extend_from_slice(&l.states);
        truth.extend_from_slice(t);
    }
    let pooled = Labelled { time, states };
    let mut overall = score_against_truth("overall", &pooled, &truth, truth_map, tolerance, &[]);
    overall.boundaries = summed(per_file.iter().map(|s| Some(s.boundaries)));
    overall.key_boundaries =
        (!keys.is_empty()).then(|| summed(per_file.iter().map(|s| s.key_boundaries)));
    let n = per_file.len().max(1) as f64;
    overall.segments = per_file.iter().map(|s| s.segments).sum::<f64>() / n;
    overall.mean_segment_s = per_file.iter().map(|s| s.mean_segment_s).sum::<f64>() / n;
    ScoredSegmentation { per_file, overall }
}

/// Boundary precision / recall / F1 of summed counts.
fn summed(scores: impl Iterator<Item = Option<BoundaryScore>>) -> BoundaryScore {
    let (mut p, mut t, mut m) = (0, 0, 0);
    for b in scores.flatten() {
        p += b.predicted;
        t += b.truth;
        m += b.matched;
    }
    let ratio = |a: usize, b: usize| if b > 0 { a as f64 / b as f64 } else { 0.0 };
    let (precision, recall) = (ratio(m, p), ratio(m, t));
    BoundaryScore {
        precision,
        recall,
        f1: if precision + recall > 0.0 {
            2.0 * precision * recall / (precision + recall)
        } else {
            0.0
        },
        predicted: p,
        truth: t,
        matched: m,
    }
}
