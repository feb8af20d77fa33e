//! Segmentation quality against ground truth.
//!
//! - **Hungarian-matched frame accuracy**: the fraction of frames whose predicted
//!   state maps to the true label under the one-to-one state↔label assignment that
//!   maximises agreement (Kuhn–Munkres on the contingency table; surplus predicted
//!   states match nothing and count as errors).
//! - **NMI**: mutual information normalised by the arithmetic mean of the two
//!   entropies (scikit-learn's default), `I(T;P) / ((H(T) + H(P))/2)`.
//! - **Boundary F1**: a predicted boundary (a sample whose label differs from the
//!   previous one) is a hit if it lies within a tolerance of a true boundary not yet
//!   matched; greedy matching in order of distance; precision, recall, F1.

use pathfinding::prelude::{kuhn_munkres, Matrix};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Precision, recall and F1 of boundary detection.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoundaryScore {
    /// Matched predicted boundaries / predicted boundaries.
    pub precision: f64,
    /// Matched true boundaries / true boundaries.
    pub recall: f64,
    /// Harmonic mean.
    pub f1: f64,
    /// Number of predicted boundaries.
    pub predicted: usize,
    /// Number of true boundaries.
    pub truth: usize,
    /// Number matched.
    pub matched: usize,
}

fn dense_ids<T: Ord + Copy>(v: &[T]) -> (Vec<usize>, usize) {
    let mut map = BTreeMap::new();
    let ids = v
        .iter()
        .map(|x| {
            let n = map.len();
            *map.entry(*x).or_insert(n)
        })
        .collect();
    (ids, map.len())
}

/// Contingency table `c[t][p]` of true vs predicted labels.
fn contingency(truth: &[i64], pred: &[usize]) -> (Vec<Vec<i64>>, usize, usize) {
    let (ti, nt) = dense_ids(truth);
    let (pi, np) = dense_ids(pred);
    let mut c = vec![vec![0i64; np]; nt];
    for (a, b) in ti.iter().zip(&pi) {
        c[*a][*b] += 1;
    }
    (c, nt, np)
}

/// Hungarian-matched frame accuracy (0 for empty input or mismatched lengths).
pub fn matched_accuracy(truth: &[i64], pred: &[usize]) -> f64 {
    if truth.is_empty() || truth.len() != pred.len() {
        return 0.0;
    }
    let (c, nt, np) = contingency(truth, pred);
    let n = nt.max(np);
    let mut m = Matrix::new(n, n, 0i64);
    for (i, row) in c.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            m[(i, j)] = *v;
        }
    }
    let (total, _) = kuhn_munkres(&m);
    total as f64 / truth.len() as f64
}

/// Many-to-one frame accuracy: every predicted state takes the truth label it
/// overlaps most, so several states may serve one label (0 for empty input or
/// mismatched lengths).
pub fn many_to_one_accuracy(truth: &[i64], pred: &[usize]) -> f64 {
    if truth.is_empty() || truth.len() != pred.len() {
        return 0.0;
    }
    let (c, _, np) = contingency(truth, pred);
    let best: i64 = (0..np)
        .map(|j| c.iter().map(|row| row[j]).max().unwrap_or(0))
        .sum();
    best as f64 / truth.len() as f64
}

/// Normalised mutual information (arithmetic-mean normalisation); 1 when both
/// labelings are a single constant label.
pub fn nmi(truth: &[i64], pred: &[usize]) -> f64 {
    if truth.is_empty() || truth.len() != pred.len() {
        return 0.0;
    }
    let (c, nt, np) = contingency(truth, pred);
    let n = truth.len() as f64;
    let rt: Vec<f64> = c.iter().map(|r| r.iter().sum::<i64>() as f64).collect();
    let rp: Vec<f64> = (0..np)
        .map(|j| c.iter().map(|r| r[j]).sum::<i64>() as f64)
        .collect();
    let h = |v: &[f64]| {
        -v.iter()
            .filter(|x| **x > 0.0)
            .map(|x| x / n * (x / n).ln())
            .sum::<f64>()
    };
    let (ht, hp) = (h(&rt), h(&rp));
    let mut mi = 0.0;
    for i in 0..nt {
        for j in 0..np {
            let nij = c[i][j] as f64;
            if nij > 0.0 {
                mi += nij / n * (n * nij / (rt[i] * rp[j])).ln();
            }
        }
    }
    let denom = 0.5 * (ht + hp);
    if denom <= 0.0 {
        1.0
    } else {
        (mi / denom).clamp(0.0, 1.0)
    }
}

/// Times at which the label changes (time of the first sample of each new label).
pub fn boundary_times<T: PartialEq>(time: &[f64], labels: &[T]) -> Vec<f64> {
    labels
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[0] != w[1])
        .map(|(i, _)| time[i + 1])
        .collect()
}

/// Boundary precision/recall/F1 within `tolerance` seconds.
pub fn boundary_score(predicted: &[f64], truth: &[f64], tolerance: f64) -> BoundaryScore {
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (i, p) in predicted.iter().enumerate() {
        for (j, t) in truth.iter().enumerate() {
            let dist = (p - t).abs();
            if dist <= tolerance {
                pairs.push((dist, i, j));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut used_p, mut used_t) = (vec![false; predicted.len()], vec![false; truth.len()]);
    let mut matched = 0;
    for (_, i, j) in pairs {
        if !used_p[i] && !used_t[j] {
            used_p[i] = true;
            used_t[j] = true;
            matched += 1;
        }
    }
    let precision = if predicted.is_empty() {
        if truth.is_empty() {
            1.0
        } else {
            0.0
        }
    } else {
        matched as f64 / predicted.len() as f64
    };
    let recall = if truth.is_empty() {
        1.0
    } else {
        matched as f64 / truth.len() as f64
    };
    let f1 = if precision + recall > 0.0 {
        2.0 * precision * recall / (precision + recall)
    } else {
        0.0
    };
    BoundaryScore {
        precision,
        recall,
        f1,
        predicted: predicted.len(),
        truth: truth.len(),
        matched,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn many_to_one_lets_two_states_serve_one_label() {
        let truth = [0, 0, 0, 0, 1, 1];
        assert_eq!(many_to_one_accuracy(&truth, &[0, 0, 1, 1, 2, 2]), 1.0);
        // One-to-one matching must leave one of the two states unmatched.
        assert!((matched_accuracy(&truth, &[0, 0, 1, 1, 2, 2]) - 4.0 / 6.0).abs() < 1e-12);
        assert!((many_to_one_accuracy(&truth, &[0, 0, 0, 0, 0, 1]) - 5.0 / 6.0).abs() < 1e-12);
        assert_eq!(many_to_one_accuracy(&[], &[]), 0.0);
    }
}
