//! Repeated cross-validation of the diagnoser beside the baselines: the spread
//! of every method's scores over fold seeds (small data sets swing by whole
//! windows from one split to the next), and the `spair diagnose eval` report.

use super::compare::EvalReport;
use super::cv::ConfusionReport;
use super::diagnoser::DiagnoserOptions;
use crate::hmm::HdpVarHmmParams;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::PathBuf;

impl EvalReport {
    /// Every method's report with its display name, in table order.
    pub fn methods(&self) -> [(&'static str, &ConfusionReport); 4] {
        [
            ("HMM diagnoser (unknown rule)", &self.hmm),
            ("HMM diagnoser (forced choice)", &self.hmm_forced),
            ("logistic regression (linfa)", &self.logistic),
            ("RBF SVM one-vs-rest (linfa)", &self.svm),
        ]
    }
}

/// Mean, sample standard deviation, minimum and maximum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (0 for one value).
    pub sd: f64,
    /// Minimum.
    pub min: f64,
    /// Maximum.
    pub max: f64,
}

impl Spread {
    /// The spread of `v`.
    pub fn of(v: &[f64]) -> Self {
        let n = v.len().max(1) as f64;
        let mean = v.iter().sum::<f64>() / n;
        let sd = if v.len() > 1 {
            (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
        } else {
            0.0
        };
        Self {
            mean,
            sd,
            min: v.iter().copied().fold(f64::INFINITY, f64::min),
            max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

/// One method's accuracy and macro F1 over the repeats.
#[derive(Debug, Clone, Serialize)]
pub struct MethodSpread {
    /// Accuracy per repeat.
    pub accuracy: Vec<f64>,
    /// Macro F1 per repeat.
    pub macro_f1: Vec<f64>,
    /// Mean accuracy.
    pub accuracy_mean: f64,
    /// Its sample standard deviation.
    pub accuracy_sd: f64,
    /// Mean macro F1.
    pub macro_f1_mean: f64,
    /// Its sample standard deviation.
    pub macro_f1_sd: f64,
}

/// Every method's [`MethodSpread`] over `reports`, by method name.
pub fn spread_by_method(reports: &[EvalReport]) -> BTreeMap<String, MethodSpread> {
    let mut out = BTreeMap::new();
    let Some(first) = reports.first() else {
        return out;
    };
    for (i, (name, _)) in first.methods().iter().enumerate() {
        let pick = |f: fn(&ConfusionReport) -> f64| -> Vec<f64> {
            reports.iter().map(|r| f(r.methods()[i].1)).collect()
        };
        let (accuracy, macro_f1) = (pick(|c| c.accuracy), pick(|c| c.macro_f1));
        let (a, f) = (Spread::of(&accuracy), Spread::of(&macro_f1));
        out.insert(
            name.to_string(),
            MethodSpread {
                accuracy,
                macro_f1,
                accuracy_mean: a.mean,
                accuracy_sd: a.sd,
                macro_f1_mean: f.mean,
                macro_f1_sd: f.sd,
            },
        );
    }
    out
}

/// The report `spair diagnose eval --out` writes.
#[derive(Debug, Clone, Serialize)]
pub struct DiagnoseEvalReport {
    /// The spair version that wrote it.
    pub spair_version: &'static str,
    /// Always `diagnose eval`.
    pub command: &'static str,
    /// The windows' files.
    pub files: Vec<PathBuf>,
    /// Signal columns.
    pub columns: Vec<String>,
    /// Seed of the first repeat.
    pub seed: u64,
    /// HMM hyper-parameters.
    pub params: HdpVarHmmParams,
    /// Diagnoser options.
    pub options: DiagnoserOptions,
    /// Wall-clock time of all repeats (s).
    pub wall_seconds: f64,
    /// Repeats.
    pub repeats: usize,
    /// The first repeat.
    pub report: EvalReport,
    /// Spread per method (empty for one repeat).
    pub repeat_summary: BTreeMap<String, MethodSpread>,
    /// The other repeats.
    pub repeat_reports: Vec<EvalReport>,
}
