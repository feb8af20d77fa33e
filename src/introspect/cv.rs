//! Evaluation of window classifiers: seeded stratified k-fold splits and the
//! confusion-matrix report (accuracy, per-class precision / recall / F1).
//!
//! The IMP diagnosis papers (Wu, Rojas et al.) report per-type accuracy and the
//! confusion matrix of the anomaly classifier under k-fold cross-validation; this
//! module computes exactly those quantities, plus precision, recall and F1 in the
//! usual definitions (Manning, Raghavan, Schütze 2008, §8.3):
//! `precision_c = TP_c / (TP_c + FP_c)`, `recall_c = TP_c / (TP_c + FN_c)`,
//! `F1_c = 2 P R / (P + R)`; a ratio whose denominator is zero is reported as 0
//! (scikit-learn's `zero_division=0`).
//!
//! A classifier may abstain (the diagnoser's `unknown`): the confusion matrix then
//! has one extra **predicted** column `unknown`. An abstention is a false negative
//! of the true class (it lowers recall and accuracy) but a false positive of no
//! class (precision is unaffected).

use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

/// Errors of fold splitting and scoring.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CvError {
    /// k is smaller than 2.
    #[error("--cv {0}: k-fold cross-validation needs k ≥ 2")]
    TooFewFolds(usize),
    /// A class has fewer items than folds, so some test fold would miss it and some
    /// training set could lose it entirely.
    #[error("class `{class}` has {count} window(s), fewer than the {k} folds asked for; use --cv {count} or fewer (stratified k-fold needs k ≤ the smallest class size)")]
    ClassTooSmall {
        /// The class.
        class: String,
        /// Its number of items.
        count: usize,
        /// Folds asked for.
        k: usize,
    },
    /// Truth and predictions differ in length, or a class index is out of range.
    #[error("scoring: {0}")]
    Shape(String),
}

/// Assign each item to one of `k` folds so that every class is spread as evenly
/// as possible over the folds (stratified k-fold).
///
/// Items of each class are shuffled with a `StdRng` seeded by `seed`, then dealt
/// round-robin; the dealing of each class starts where the previous class stopped
/// so that fold sizes stay balanced too. `labels[i]` is the class index of item i;
/// `class_names` is used in errors only. Returns the fold (0..k) of every item.
pub fn stratified_folds(
    labels: &[usize],
    class_names: &[String],
    k: usize,
    seed: u64,
) -> Result<Vec<usize>, CvError> {
    if k < 2 {
        return Err(CvError::TooFewFolds(k));
    }
    let n_classes = labels.iter().copied().max().map_or(0, |m| m + 1);
    let mut rng = StdRng::seed_from_u64(seed);
    let mut fold = vec![0usize; labels.len()];
    let mut next = 0usize;
    for c in 0..n_classes {
        let mut items: Vec<usize> = (0..labels.len()).filter(|&i| labels[i] == c).collect();
        if items.is_empty() {
            continue;
        }
        if items.len() < k {
            return Err(CvError::ClassTooSmall {
                class: class_names
                    .get(c)
                    .cloned()
                    .unwrap_or_else(|| format!("#{c}")),
                count: items.len(),
                k,
            });
        }
        items.shuffle(&mut rng);
        for i in items {
            fold[i] = next % k;
            next += 1;
        }
    }
    Ok(fold)
}

/// Precision, recall and F1 of one class.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassScores {
    /// Class name.
    pub class: String,
    /// TP / (TP + FP), 0 when nothing was predicted as this class.
    pub precision: f64,
    /// TP / (TP + FN), 0 when the class has no item.
    pub recall: f64,
    /// Harmonic mean of precision and recall, 0 when both are 0.
    pub f1: f64,
    /// Number of items of this class (row sum).
    pub support: usize,
}

/// A confusion matrix with an optional abstention column, and the scores derived
/// from it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConfusionReport {
    /// Class names (rows and the first columns, in this order).
    pub classes: Vec<String>,
    /// `counts[true][predicted]`; column `classes.len()` counts abstentions
    /// (`unknown`).
    pub counts: Vec<Vec<usize>>,
    /// Correct / all items (an abstention is wrong).
    pub accuracy: f64,
    /// Per-class scores, in `classes` order.
    pub per_class: Vec<ClassScores>,
    /// Unweighted mean of the per-class F1 (macro F1).
    pub macro_f1: f64,
    /// Items predicted `unknown`.
    pub abstained: usize,
}

fn ratio(a: usize, b: usize) -> f64 {
    if b == 0 {
        0.0
    } else {
        a as f64 / b as f64
    }
}

impl ConfusionReport {
    /// Build the report from true class indices and predictions (`None` =
    /// abstained / unknown).
    pub fn new(
        classes: &[String],
        truth: &[usize],
        predicted: &[Option<usize>],
    ) -> Result<Self, CvError> {
        if truth.len() != predicted.len() {
            return Err(CvError::Shape(format!(
                "{} true labels but {} predictions",
                truth.len(),
                predicted.len()
            )));
        }
        let c = classes.len();
        let mut counts = vec![vec![0usize; c + 1]; c];
        for (&t, &p) in truth.iter().zip(predicted) {
            let col = p.unwrap_or(c);
            if t >= c || col > c {
                return Err(CvError::Shape(format!(
                    "class index out of range ({t} or {col} with {c} classes)"
                )));
            }
            counts[t][col] += 1;
        }
        let correct: usize = (0..c).map(|i| counts[i][i]).sum();
        let per_class: Vec<ClassScores> = (0..c)
            .map(|i| {
                let tp = counts[i][i];
                let predicted_as: usize = (0..c).map(|r| counts[r][i]).sum();
                let support: usize = counts[i].iter().sum();
                let precision = ratio(tp, predicted_as);
                let recall = ratio(tp, support);
                let f1 = if precision + recall > 0.0 {
                    2.0 * precision * recall / (precision + recall)
                } else {
                    0.0
                };
                ClassScores {
                    class: classes[i].clone(),
                    precision,
                    recall,
                    f1,
                    support,
                }
            })
            .collect();
        let macro_f1 = if c == 0 {
            0.0
        } else {
            per_class.iter().map(|s| s.f1).sum::<f64>() / c as f64
        };
        Ok(Self {
            classes: classes.to_vec(),
            accuracy: ratio(correct, truth.len()),
            abstained: counts.iter().map(|r| r[c]).sum(),
            counts,
            per_class,
            macro_f1,
        })
    }

    /// The matrix as text: one row per true class, one column per predicted class
    /// and a last `unknown` column.
    pub fn matrix_table(&self) -> String {
        let w = self
            .classes
            .iter()
            .map(|c| c.len())
            .chain([7, 10])
            .max()
            .unwrap_or(10);
        let mut s = format!("{:<w$}", "true \\ pred");
        for c in self.classes.iter().map(String::as_str).chain(["unknown"]) {
            s.push_str(&format!(" {c:>w$}"));
        }
        s.push('\n');
        for (name, row) in self.classes.iter().zip(&self.counts) {
            s.push_str(&format!("{name:<w$}"));
            for v in row {
                s.push_str(&format!(" {v:>w$}"));
            }
            s.push('\n');
        }
        s
    }
}
