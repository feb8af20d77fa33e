//! Skill-outcome check: did a skill end where its nominal executions end?
//!
//! A likelihood monitor ([`super::monitor`]) flags data the skill's model does
//! not explain. It cannot flag an *absent* event: after a missed grasp the
//! gripper closes on air and the stream is clean free motion, which the model
//! explains very well, so `L_t` stays high. The IMP task graph guards against
//! this with milestones — the state a skill must leave for its successors. This
//! detector is that check on the signals.
//!
//! For every skill it keeps the *end vectors* of the nominal executions — the
//! mean of each feature over the last `tail` samples, by default in log space
//! (`ln(v + LOG_GUARD)`: the features are non-negative magnitudes, and an absent
//! contact differs from a light one by the ratio of their values, 0.001 against
//! 0.36 in tactile spread, not by their difference) — scaled per feature by
//! their spread across executions (floored at `floor` times the feature's
//! spread over all training data, so that a feature constant at every nominal
//! end does not turn noise into alarms). The novelty of an end vector is its
//! Euclidean distance to the *nearest* nominal end vector: several objects give
//! several nominal end states (a thin bar and a tall bottle load the pads
//! differently), and a nearest-neighbour distance respects that where a single
//! Gaussian would not. The threshold is calibrated like the monitor's, on
//! nominal data only: `μ + k·σ` of the leave-one-out nearest-neighbour
//! distances of the nominal executions (default `k = 6`: log-space distances of
//! nominal ends are heavy-tailed, and an absent grasp lies tens of spreads
//! away), and never below [`MIN_THRESHOLD`].

use super::{IntrospectError, Run};
use crate::anomaly::{Anomaly, AnomalySource, Detector, Observation};
use serde::{Deserialize, Serialize};

/// Smallest threshold: an end state less than one spread unit from a nominal
/// one is never novel (when every nominal end is nearly identical, `μ + kσ`
/// of their distances would otherwise be a fraction of the sensor noise).
pub const MIN_THRESHOLD: f64 = 1.0;

crate::checked_params! {
    /// Parameters of the outcome check, unchecked: set values, then
    /// [`OutcomeParams::check`]. Defaults: `tail = 10`, `k = 6`, `floor = 0.1`,
    /// `window = 25`, `log_magnitudes = true`.
    pub struct OutcomeParams;
    /// Validated parameters of the outcome check (from [`OutcomeParams::check`];
    /// a model file is checked when read).
    pub struct OutcomeValidParams;
    values OutcomeValues, error IntrospectError;
    tail: usize = "samples at the end of a skill that are averaged (≥ 1).",
    k: f64 = "threshold width: `μ + k·σ` of the nominal leave-one-out distances (> 0).",
    floor: f64 = "floor of the spread as a fraction of the feature's overall spread (≥ 0).",
    window: usize = "samples of history an alarm carries (≥ 1).",
    log_magnitudes: bool = "compare end states in log space, `ln(v + LOG_GUARD)` per feature \
        (for non-negative magnitudes: a noise floor and a contact differ by their ratio).",
}

/// Added to a magnitude before its logarithm, below every sensor's noise floor.
pub const LOG_GUARD: f64 = 1e-9;

/// A feature value as the outcome check compares it.
fn magnitude(v: f64, log: bool) -> f64 {
    if log {
        (v.max(0.0) + LOG_GUARD).ln()
    } else {
        v
    }
}

impl Default for OutcomeValues {
    fn default() -> Self {
        Self {
            tail: 10,
            k: 6.0,
            floor: 0.1,
            window: 25,
            log_magnitudes: true,
        }
    }
}

impl OutcomeValues {
    fn validate(&self) -> Result<(), IntrospectError> {
        let bad = |m: &str| Err(IntrospectError::Params(m.to_string()));
        if self.tail == 0 || self.window == 0 {
            return bad("outcome: tail and window must be ≥ 1");
        }
        if !(self.k.is_finite() && self.k > 0.0) {
            return bad("outcome: k must be finite and > 0");
        }
        if !(self.floor.is_finite() && self.floor >= 0.0) {
            return bad("outcome: floor must be finite and ≥ 0");
        }
        Ok(())
    }
}

/// The nominal end states of one skill.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SkillOutcome {
    /// Skill label.
    pub skill: String,
    /// Per-feature scale (spread across executions, with the floor).
    pub scale: Vec<f64>,
    /// Scaled end vectors of the nominal executions.
    pub ends: Vec<Vec<f64>>,
    /// Alarm when the nearest-neighbour distance exceeds this.
    pub threshold: f64,
    /// Nominal executions used.
    pub executions: usize,
}

fn nearest(ends: &[Vec<f64>], x: &[f64], skip: Option<usize>) -> f64 {
    ends.iter()
        .enumerate()
        .filter(|(i, _)| Some(*i) != skip)
        .map(|(_, e)| {
            e.iter()
                .zip(x)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

/// A trained outcome check.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct OutcomeModel {
    /// Feature columns.
    pub columns: Vec<String>,
    /// Parameters.
    pub params: OutcomeValidParams,
    /// Per skill.
    pub skills: Vec<SkillOutcome>,
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (m, var.sqrt())
}

/// Learn the nominal end states from nominal runs (skills with ≥ 3 executions
/// of at least `tail` samples).
pub fn train_outcome(
    runs: &[Run],
    params: &OutcomeValidParams,
) -> Result<OutcomeModel, IntrospectError> {
    let first = runs
        .first()
        .ok_or_else(|| IntrospectError::Data("no training run".into()))?;
    let d = first.series.dim();
    let columns = first.series.columns.clone();
    let mut all: Vec<Vec<f64>> = vec![Vec::new(); d];
    let mut tails: Vec<(String, Vec<Vec<f64>>)> = Vec::new();
    let log = params.log_magnitudes();
    for r in runs {
        if r.series.columns != columns {
            return Err(IntrospectError::Data(format!(
                "run `{}` has columns {:?}, expected {columns:?}",
                r.name, r.series.columns
            )));
        }
        for (j, col) in all.iter_mut().enumerate() {
            col.extend((0..r.series.len()).map(|t| magnitude(r.series.data[t * d + j], log)));
        }
        for (skill, mut avg) in end_states(r, params.tail()) {
            avg.iter_mut().for_each(|v| *v = magnitude(*v, log));
            match tails.iter_mut().find(|(s, _)| *s == skill) {
                Some((_, v)) => v.push(avg),
                None => tails.push((skill, vec![avg])),
            }
        }
    }
    let overall: Vec<f64> = all.iter().map(|c| mean_sd(c).1).collect();
    let skills = tails
        .into_iter()
        .filter(|(_, v)| v.len() >= 3)
        .map(|(skill, v)| skill_outcome(skill, &v, &overall, params))
        .collect::<Vec<_>>();
    if skills.is_empty() {
        return Err(IntrospectError::Data(
            "no skill has 3 nominal executions for the outcome check".into(),
        ));
    }
    Ok(OutcomeModel {
        columns,
        params: params.clone(),
        skills,
    })
}

/// Every execution of `run` at least `tail` samples long: its skill and the
/// mean of its last `tail` samples per feature.
fn end_states(run: &Run, tail: usize) -> Vec<(String, Vec<f64>)> {
    let d = run.series.dim();
    run.executions()
        .into_iter()
        .filter(|(_, a, b)| b - a >= tail)
        .map(|(skill, _, b)| {
            let avg = (0..d)
                .map(|j| {
                    (b - tail..b)
                        .map(|t| run.series.data[t * d + j])
                        .sum::<f64>()
                        / tail as f64
                })
                .collect();
            (skill, avg)
        })
        .collect()
}

/// The nominal end states of one skill: per-feature scale (spread across
/// executions, floored by `floor` × the feature's overall spread), the scaled
/// ends, and the threshold μ + k·σ of their leave-one-out nearest distances.
fn skill_outcome(
    skill: String,
    ends: &[Vec<f64>],
    overall: &[f64],
    params: &OutcomeValidParams,
) -> SkillOutcome {
    let scale: Vec<f64> = (0..overall.len())
        .map(|j| {
            let col: Vec<f64> = ends.iter().map(|x| x[j]).collect();
            let s = mean_sd(&col).1;
            (s * s + (params.floor() * overall[j]).powi(2))
                .sqrt()
                .max(f64::MIN_POSITIVE)
        })
        .collect();
    let ends: Vec<Vec<f64>> = ends
        .iter()
        .map(|x| x.iter().zip(&scale).map(|(a, s)| a / s).collect())
        .collect();
    let loo: Vec<f64> = (0..ends.len())
        .map(|i| nearest(&ends, &ends[i], Some(i)))
        .collect();
    let (m, sd) = mean_sd(&loo);
    SkillOutcome {
        skill,
        scale,
        threshold: (m + params.k() * sd).max(MIN_THRESHOLD),
        executions: ends.len(),
        ends,
    }
}

/// The online outcome check (a [`Detector`]): constant work per sample, no
/// allocation except when an alarm is built.
pub struct OutcomeChecker<'m> {
    model: &'m OutcomeModel,
    current: Option<usize>,
    label: String,
    active: bool,
    start: f64,
    n: usize,
    ring: Vec<f64>,
    head: usize,
    len: usize,
    end: Vec<f64>,
}

impl<'m> OutcomeChecker<'m> {
    /// A checker for `model`.
    pub fn new(model: &'m OutcomeModel) -> Self {
        let cap = model.params.window().max(model.params.tail());
        Self {
            model,
            current: None,
            label: String::new(),
            active: false,
            start: 0.0,
            n: 0,
            ring: vec![0.0; cap * model.columns.len()],
            head: 0,
            len: 0,
            end: vec![0.0; model.columns.len()],
        }
    }

    fn row(&self, back: usize) -> &[f64] {
        let d = self.model.columns.len();
        let cap = self.ring.len() / d.max(1);
        let idx = (self.head + cap - 1 - back) % cap;
        &self.ring[idx * d..(idx + 1) * d]
    }

    /// Nearest-neighbour distance and threshold of the skill that just ended,
    /// if it is checked and long enough.
    fn end_score(&mut self) -> Option<(f64, f64)> {
        let si = self.current?;
        let tail = self.model.params.tail();
        if self.n < tail {
            return None;
        }
        let d = self.model.columns.len();
        for j in 0..d {
            let avg = (0..tail).map(|b| self.row(b)[j]).sum::<f64>() / tail as f64;
            let v = magnitude(avg, self.model.params.log_magnitudes());
            self.end[j] = v / self.model.skills[si].scale[j];
        }
        let so = &self.model.skills[si];
        Some((nearest(&so.ends, &self.end, None), so.threshold))
    }
}

impl Detector for OutcomeChecker<'_> {
    fn observe(&mut self, obs: Observation<'_>) -> Option<Anomaly> {
        let d = self.model.columns.len();
        if obs.values.len() != d || obs.values.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let mut alarm = None;
        if !self.active || obs.skill != self.label {
            if let Some((score, k)) = self.end_score() {
                if score > k {
                    let w = self.model.params.window().min(self.len);
                    alarm = Some(Anomaly {
                        time: obs.time,
                        skill: self.label.clone(),
                        skill_time: obs.time - self.start,
                        score,
                        threshold: k,
                        margin: k - score,
                        columns: self.model.columns.clone(),
                        window: (0..w).rev().map(|b| self.row(b).to_vec()).collect(),
                        source: AnomalySource::Detector,
                    });
                }
            }
            self.label.clear();
            self.label.push_str(obs.skill);
            self.active = true;
            self.current = self.model.skills.iter().position(|s| s.skill == obs.skill);
            self.start = obs.time;
            self.n = 0;
        }
        let cap = self.ring.len() / d.max(1);
        self.ring[self.head * d..(self.head + 1) * d].copy_from_slice(obs.values);
        self.head = (self.head + 1) % cap;
        self.len = (self.len + 1).min(cap);
        self.n += 1;
        alarm
    }

    fn reset(&mut self) {
        self.current = None;
        self.active = false;
        self.label.clear();
        self.n = 0;
        self.len = 0;
    }

    /// A skill's end state is judged on the first sample of the next skill.
    fn settle_steps(&self) -> usize {
        1
    }
}

#[cfg(test)]
mod params_tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() {
        assert_eq!(
            OutcomeParams::default().check().ok(),
            Some(OutcomeValidParams::default())
        );
        for (p, word) in [
            (OutcomeParams::default().tail(0), "tail"),
            (OutcomeParams::default().k(f64::NAN), "k must"),
            (OutcomeParams::default().floor(-1.0), "floor"),
        ] {
            let e = p.check().unwrap_err().to_string();
            assert!(e.contains(word), "{e}");
        }
        let mut json = serde_json::to_value(OutcomeValidParams::default()).unwrap();
        json["window"] = serde_json::json!(0);
        assert!(serde_json::from_value::<OutcomeValidParams>(json).is_err());
    }
}
