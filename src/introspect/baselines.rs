//! Baseline window classifiers on per-window summary features, trained with linfa:
//! multinomial logistic regression (`linfa-logistic`) and a one-vs-rest RBF SVM
//! (`linfa-svm`).
//!
//! They answer "does the HMM diagnoser beat a standard classifier on the obvious
//! statistics?". Features per channel: mean, standard deviation, minimum, maximum
//! and the least-squares slope against time (units per second), so 5·d features per
//! window, standardised with the training fold's means and standard deviations.
//! Such features ignore the order of events inside the window, which is what the
//! per-type HMMs of the IMP diagnoser (Wu, Rojas et al.) model; they do see level
//! offsets directly (e.g. a constant force bias).

use super::cv::ConfusionReport;
use crate::signal::TimeSeries;
use linfa::prelude::*;
use linfa_logistic::MultiLogisticRegression;
use linfa_svm::Svm;
use ndarray::{Array1, Array2};
use serde::{Deserialize, Serialize};

/// Errors of the baselines.
#[derive(Debug, thiserror::Error)]
pub enum BaselineError {
    /// Logistic regression failed to fit.
    #[error("logistic regression: {0}")]
    Logistic(String),
    /// The SVM failed to fit.
    #[error("SVM: {0}")]
    Svm(String),
    /// Inputs of inconsistent shape.
    #[error("baseline features: {0}")]
    Shape(String),
}

/// Names of the summary features for `columns`, in [`summary_features`] order.
pub fn summary_feature_names(columns: &[String]) -> Vec<String> {
    let mut names = Vec::with_capacity(columns.len() * 5);
    for c in columns {
        for stat in ["mean", "std", "min", "max", "slope"] {
            names.push(format!("{c}.{stat}"));
        }
    }
    names
}

/// Summary features of one window: per channel mean, (population) standard
/// deviation, minimum, maximum and least-squares slope against time in units per
/// second (0 for a single sample).
pub fn summary_features(series: &TimeSeries) -> Vec<f64> {
    let n = series.len();
    let d = series.dim();
    let nf = n.max(1) as f64;
    let t_mean = series.time.iter().sum::<f64>() / nf;
    let stt: f64 = series.time.iter().map(|t| (t - t_mean).powi(2)).sum();
    let mut out = Vec::with_capacity(5 * d);
    for i in 0..d {
        let col = series.column(i);
        let mean = col.iter().sum::<f64>() / nf;
        let var = col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / nf;
        let min = col.iter().copied().fold(f64::INFINITY, f64::min);
        let max = col.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let sty: f64 = col
            .iter()
            .zip(&series.time)
            .map(|(v, t)| (v - mean) * (t - t_mean))
            .sum();
        let slope = if stt > 0.0 { sty / stt } else { 0.0 };
        out.extend_from_slice(&[mean, var.sqrt(), min, max, slope]);
    }
    out
}

/// Which baseline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BaselineKind {
    /// Multinomial logistic regression, L2 penalty α = 1 (linfa's default).
    Logistic,
    /// One-vs-rest C-SVM, Gaussian kernel `exp(−‖x−x'‖² / ε)` with ε = number of
    /// features (scikit-learn's `gamma = "scale"` for standardised features), C = 1.
    Svm,
}

impl BaselineKind {
    /// Display name.
    pub fn name(self) -> &'static str {
        match self {
            BaselineKind::Logistic => "logistic regression (linfa)",
            BaselineKind::Svm => "RBF SVM one-vs-rest (linfa)",
        }
    }
}

fn to_matrix(rows: &[Vec<f64>]) -> Result<Array2<f64>, BaselineError> {
    let nf = rows.first().map_or(0, |r| r.len());
    if rows.iter().any(|r| r.len() != nf) {
        return Err(BaselineError::Shape(
            "windows have different feature counts".into(),
        ));
    }
    Array2::from_shape_vec((rows.len(), nf), rows.concat())
        .map_err(|e| BaselineError::Shape(e.to_string()))
}

/// Standardise columns with the training rows' mean and std (std 0 → 1).
fn standardise(train: &mut Array2<f64>, test: &mut Array2<f64>) {
    for j in 0..train.ncols() {
        let col = train.column(j);
        let n = col.len().max(1) as f64;
        let mean = col.sum() / n;
        let sd = (col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
        let sd = if sd > 0.0 { sd } else { 1.0 };
        train.column_mut(j).mapv_inplace(|v| (v - mean) / sd);
        test.column_mut(j).mapv_inplace(|v| (v - mean) / sd);
    }
}

/// Train `kind` on (`train_x`, `train_y`) and predict the class index of every row
/// of `test_x`. Class indices are `0..n_classes`; a class absent from the training
/// rows is never predicted.
pub fn fit_predict(
    kind: BaselineKind,
    train_x: &[Vec<f64>],
    train_y: &[usize],
    test_x: &[Vec<f64>],
    n_classes: usize,
) -> Result<Vec<usize>, BaselineError> {
    if train_x.len() != train_y.len() || train_x.is_empty() {
        return Err(BaselineError::Shape(format!(
            "{} training rows, {} labels",
            train_x.len(),
            train_y.len()
        )));
    }
    let mut xtr = to_matrix(train_x)?;
    let mut xte = to_matrix(test_x)?;
    if xte.ncols() != xtr.ncols() && !test_x.is_empty() {
        return Err(BaselineError::Shape(
            "training and test features differ in count".into(),
        ));
    }
    standardise(&mut xtr, &mut xte);
    let present: Vec<usize> = (0..n_classes).filter(|c| train_y.contains(c)).collect();
    if present.len() == 1 {
        return Ok(vec![present[0]; test_x.len()]);
    }
    match kind {
        BaselineKind::Logistic => {
            let ds = Dataset::new(xtr, Array1::from(train_y.to_vec()));
            let model = MultiLogisticRegression::default()
                .max_iterations(200)
                .fit(&ds)
                .map_err(|e| BaselineError::Logistic(e.to_string()))?;
            Ok(model.predict(&xte).to_vec())
        }
        BaselineKind::Svm => {
            let eps = xtr.ncols().max(1) as f64;
            let mut scores = vec![vec![f64::NEG_INFINITY; present.len()]; xte.nrows()];
            for (j, &c) in present.iter().enumerate() {
                let y: Array1<bool> = train_y.iter().map(|&t| t == c).collect();
                let ds = Dataset::new(xtr.clone(), y);
                let svm = Svm::<f64, bool>::params()
                    .gaussian_kernel(eps)
                    .pos_neg_weights(1.0, 1.0)
                    .fit(&ds)
                    .map_err(|e| BaselineError::Svm(e.to_string()))?;
                for (r, row) in xte.outer_iter().enumerate() {
                    scores[r][j] = svm.weighted_sum(&row) - svm.rho;
                }
            }
            Ok(scores
                .iter()
                .map(|s| {
                    let j = (0..s.len())
                        .max_by(|&a, &b| s[a].total_cmp(&s[b]))
                        .unwrap_or(0);
                    present[j]
                })
                .collect())
        }
    }
}

/// Cross-validate a baseline on precomputed features and folds: the report and
/// the held-out prediction of every window.
pub fn cross_validate(
    kind: BaselineKind,
    features: &[Vec<f64>],
    labels: &[usize],
    folds: &[usize],
    classes: &[String],
) -> Result<(ConfusionReport, Vec<usize>), BaselineError> {
    let k = folds.iter().copied().max().map_or(0, |m| m + 1);
    let mut predicted = vec![None; labels.len()];
    for f in 0..k {
        let train: Vec<usize> = (0..labels.len()).filter(|&i| folds[i] != f).collect();
        let test: Vec<usize> = (0..labels.len()).filter(|&i| folds[i] == f).collect();
        let tx: Vec<Vec<f64>> = train.iter().map(|&i| features[i].clone()).collect();
        let ty: Vec<usize> = train.iter().map(|&i| labels[i]).collect();
        let ex: Vec<Vec<f64>> = test.iter().map(|&i| features[i].clone()).collect();
        let p = fit_predict(kind, &tx, &ty, &ex, classes.len())?;
        for (&i, c) in test.iter().zip(p) {
            predicted[i] = Some(c);
        }
    }
    let report = ConfusionReport::new(classes, labels, &predicted)
        .map_err(|e| BaselineError::Shape(e.to_string()))?;
    Ok((
        report,
        predicted.into_iter().map(|p| p.unwrap_or(0)).collect(),
    ))
}
