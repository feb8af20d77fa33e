//! Run-level k-fold cross-validation of the whole monitor training procedure, and
//! model selection over a grid of truncation L, VAR order r and feature columns
//! by the accuracy of anomaly monitoring on the held-out folds (the IMP papers
//! choose their models by k-fold CV in the same way).
//!
//! **Folds.** Nominal run i belongs to fold `i mod k` (file order, so a fold mixes
//! the recording sessions when files are sorted by date). For each fold a monitor
//! is trained — including its own inner calibration folds — on the other runs;
//! it scores the held-out nominal runs (any alarm is a false alarm) and every
//! anomalous run (any alarm is a detection; anomalous runs are never trained on).
//!
//! **Criterion.** Balanced accuracy `(1 − FAR + DR) / 2` with FAR the fraction of
//! held-out nominal runs with an alarm and DR the fraction of (fold, anomalous
//! run) pairs with one; ties go to the lower FAR, then to the earlier grid entry
//! (list the simpler settings first). c and the detection rule stay fixed. The
//! winning row's figures are an optimistic estimate of its accuracy (it was
//! chosen on them); an unbiased one needs nested CV.

use super::monitor::{train, Detection, MonitorParams, Run};
use super::IntrospectError;
use crate::hmm::HdpVarHmmParams;
use serde::{Deserialize, Serialize};

/// A nominal run that raised an alarm in cross-validation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FalseAlarm {
    /// Run name.
    pub run: String,
    /// Fold it was held out in.
    pub fold: usize,
    /// Skill of the first alarm.
    pub skill: String,
    /// Time of the first alarm (s).
    pub time: f64,
    /// Time since that skill started (s).
    pub skill_time: f64,
}

/// Cross-validated figures of one detection rule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CvResult {
    /// The rule.
    pub detection: Detection,
    /// Folds k.
    pub folds: usize,
    /// Held-out nominal runs scored.
    pub nominal_runs: usize,
    /// Of which with an alarm.
    pub false_alarms: usize,
    /// (fold, anomalous run) pairs scored.
    pub anomalous_runs: usize,
    /// Of which with an alarm.
    pub detected: usize,
    /// false_alarms / nominal_runs.
    pub false_alarm_rate: f64,
    /// detected / anomalous_runs (0 without anomalous runs).
    pub detection_rate: f64,
    /// (1 − FAR + DR) / 2.
    pub balanced_accuracy: f64,
    /// Where the false alarms fired.
    pub false_alarm_details: Vec<FalseAlarm>,
    /// First alarm on each (fold, anomalous run): run, skill and skill time, or
    /// `None` when missed.
    pub anomalous_first_alarms: Vec<(String, Option<(String, f64)>)>,
}

/// Cross-validate `params`' training procedure with k run-level folds and score
/// every rule of `detections` with the same fold models.
pub fn cross_validate(
    runs: &[Run],
    anomalous: &[Run],
    params: &MonitorParams,
    k: usize,
    detections: &[Detection],
) -> Result<Vec<CvResult>, IntrospectError> {
    if k < 2 || k > runs.len() {
        return Err(IntrospectError::Params(format!(
            "cross-validation with {k} folds needs 2 ≤ k ≤ {} (the number of nominal runs)",
            runs.len()
        )));
    }
    let mut out: Vec<CvResult> = detections
        .iter()
        .map(|d| CvResult {
            detection: *d,
            folds: k,
            nominal_runs: 0,
            false_alarms: 0,
            anomalous_runs: 0,
            detected: 0,
            false_alarm_rate: 0.0,
            detection_rate: 0.0,
            balanced_accuracy: 0.0,
            false_alarm_details: Vec::new(),
            anomalous_first_alarms: Vec::new(),
        })
        .collect();
    for fold in 0..k {
        let train_runs: Vec<Run> = runs
            .iter()
            .enumerate()
            .filter(|(i, _)| i % k != fold)
            .map(|(_, r)| r.clone())
            .collect();
        let model = train(&train_runs, params)?;
        for (res, det) in out.iter_mut().zip(detections) {
            for r in runs.iter().skip(fold).step_by(k) {
                res.nominal_runs += 1;
                if let Some(a) = model.alarms(r, det)?.first() {
                    res.false_alarms += 1;
                    res.false_alarm_details.push(FalseAlarm {
                        run: r.name.clone(),
                        fold,
                        skill: a.skill.clone(),
                        time: a.time,
                        skill_time: a.skill_time,
                    });
                }
            }
            for r in anomalous {
                res.anomalous_runs += 1;
                let first = model.alarms(r, det)?.into_iter().next();
                if first.is_some() {
                    res.detected += 1;
                }
                res.anomalous_first_alarms
                    .push((r.name.clone(), first.map(|a| (a.skill, a.skill_time))));
            }
        }
    }
    for r in &mut out {
        r.false_alarm_rate = r.false_alarms as f64 / r.nominal_runs.max(1) as f64;
        r.detection_rate = r.detected as f64 / r.anomalous_runs.max(1) as f64;
        r.balanced_accuracy = (1.0 - r.false_alarm_rate + r.detection_rate) / 2.0;
    }
    Ok(out)
}

/// One point of the selection grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Setting {
    /// Truncation L.
    pub truncation: usize,
    /// VAR order r.
    pub ar_order: usize,
    /// Feature columns.
    pub columns: Vec<String>,
}

/// A grid point and its cross-validated figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SelectionRow {
    /// The setting.
    pub setting: Setting,
    /// Its figures under the fixed detection rule.
    pub result: CvResult,
}

/// The model-selection table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SelectionReport {
    /// Folds k.
    pub folds: usize,
    /// What was maximised.
    pub criterion: String,
    /// One row per grid point, in grid order.
    pub rows: Vec<SelectionRow>,
    /// Index of the chosen row.
    pub best: usize,
}

/// The full grid `truncations × ar_orders × column_sets`, in that nesting order
/// (columns innermost).
pub fn grid(
    truncations: &[usize],
    ar_orders: &[usize],
    column_sets: &[Vec<String>],
) -> Vec<Setting> {
    let mut out = Vec::new();
    for &truncation in truncations {
        for &ar_order in ar_orders {
            for columns in column_sets {
                out.push(Setting {
                    truncation,
                    ar_order,
                    columns: columns.clone(),
                });
            }
        }
    }
    out
}

/// Cross-validate every setting of `grid` (runs must hold every column a setting
/// names) with `base`'s other parameters and detection rule, and pick the best
/// (module docs). `progress` sees each row as it is finished.
pub fn select(
    runs: &[Run],
    anomalous: &[Run],
    base: &MonitorParams,
    grid: &[Setting],
    k: usize,
    mut progress: impl FnMut(&SelectionRow),
) -> Result<SelectionReport, IntrospectError> {
    if grid.is_empty() {
        return Err(IntrospectError::Params("empty selection grid".into()));
    }
    if anomalous.is_empty() {
        return Err(IntrospectError::Params(
            "model selection scores detection too: give anomalous runs".into(),
        ));
    }
    let mut rows = Vec::new();
    for s in grid {
        if s.columns.is_empty() {
            return Err(IntrospectError::Params("a grid column set is empty".into()));
        }
        let hmm = HdpVarHmmParams::from(base.checked()?.hmm())
            .truncation(s.truncation)
            .ar_order(s.ar_order)
            .check()
            .map_err(|e| IntrospectError::Params(e.to_string()))?;
        let params = base.clone().hmm(hmm);
        let detection = params.checked()?.detection();
        let sub = |rs: &[Run]| -> Result<Vec<Run>, IntrospectError> {
            rs.iter().map(|r| r.with_columns(&s.columns)).collect()
        };
        let (nr, ar) = (sub(runs)?, sub(anomalous)?);
        let mut res = cross_validate(&nr, &ar, &params, k, &[detection])?;
        let row = SelectionRow {
            setting: s.clone(),
            result: res.remove(0),
        };
        progress(&row);
        rows.push(row);
    }
    let mut best = 0;
    for (i, r) in rows.iter().enumerate() {
        let (a, b) = (&r.result, &rows[best].result);
        if a.balanced_accuracy > b.balanced_accuracy
            || (a.balanced_accuracy == b.balanced_accuracy
                && a.false_alarm_rate < b.false_alarm_rate)
        {
            best = i;
        }
    }
    Ok(SelectionReport {
        folds: k,
        criterion: "balanced accuracy (1 − false-alarm rate + detection rate) / 2 on held-out folds; ties: lower false-alarm rate, then earlier grid entry".into(),
        rows,
        best,
    })
}
