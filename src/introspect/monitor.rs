//! The IMP log-likelihood anomaly monitor (Wu, Rojas et al.): per skill, a sticky
//! HDP-VAR-HMM of nominal executions and a threshold curve
//! `μ(L_t) − c·σ(L_t)` over the time since the skill started; an execution whose
//! cumulative log-likelihood `L_t` falls below it raises an [`Anomaly`].
//!
//! **Calibration by cross-validation.** A model scores the runs it was fitted on
//! higher than new runs, so thresholds from training curves cry wolf. The
//! executions of a skill are split into k folds (seeded); for each fold a model is
//! fitted on the others and the held-out executions' curves are computed. μ and σ
//! come from these held-out curves; the deployed model is then fitted on all
//! executions.
//!
//! **Online.** [`MonitorRunner`] standardises each sample, block-averages it (if the
//! model was trained at a lower rate), pushes it through the skill's
//! [`ForwardFilter`] and compares `L_t` with `θ(t)`: O(L² + L·d²·r) per sample, no
//! allocation except when an alarm is built. One alarm is raised per skill
//! execution (the first crossing); the monitor re-arms when the skill changes.

use super::filter::ForwardFilter;
use super::threshold::ThresholdCurve;
use super::IntrospectError;
use crate::anomaly::{Anomaly, Detector, Observation};
use crate::hmm::{fit, Design, HdpVarHmm, HdpVarHmmParams};
use crate::model_file::ModelFormat;
use crate::segment::block_average;
use crate::signal::{Standardizer, TimeSeries};
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

/// Hyper-parameters of monitor training.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MonitorParams {
    /// Truncation L of each skill's model (IMP: 5).
    pub truncation: usize,
    /// VAR order r.
    pub ar_order: usize,
    /// Threshold width c in μ − c·σ.
    pub c: f64,
    /// Folds for threshold calibration.
    pub folds: usize,
    /// Block-average this many samples (1 = monitor at the input rate).
    pub downsample: usize,
    /// Gibbs iterations per fit.
    pub iterations: usize,
    /// Burn-in per fit.
    pub burn_in: usize,
    /// Chains per fit.
    pub chains: usize,
    /// Seed.
    pub seed: u64,
    /// Samples of recent history an alarm carries (at the input rate).
    pub window: usize,
}

impl Default for MonitorParams {
    fn default() -> Self {
        Self {
            truncation: 5,
            ar_order: 1,
            c: 3.0,
            folds: 3,
            downsample: 1,
            iterations: 100,
            burn_in: 30,
            chains: 1,
            seed: 0,
            window: 50,
        }
    }
}

impl MonitorParams {
    /// Validate.
    pub fn check(&self) -> Result<(), IntrospectError> {
        let bad = |m: &str| Err(IntrospectError::Params(m.to_string()));
        if !(self.c.is_finite() && self.c >= 0.0) {
            return bad("c must be finite and ≥ 0");
        }
        if self.folds < 2 {
            return bad("folds must be ≥ 2");
        }
        if self.downsample < 1 || self.window < 1 {
            return bad("downsample and window must be ≥ 1");
        }
        self.hmm_params(0)
            .check()
            .map_err(|e| IntrospectError::Params(e.to_string()))?;
        Ok(())
    }

    fn hmm_params(&self, salt: u64) -> HdpVarHmmParams {
        HdpVarHmmParams::default()
            .truncation(self.truncation)
            .ar_order(self.ar_order)
            .iterations(self.iterations)
            .burn_in(self.burn_in)
            .chains(self.chains)
            .seed(self.seed.wrapping_add(salt.wrapping_mul(0x9E37_79B9)))
    }
}

/// A recorded run: time, the skill of each row, and the signal columns.
#[derive(Debug, Clone)]
pub struct Run {
    /// Name (file stem).
    pub name: String,
    /// Signals.
    pub series: TimeSeries,
    /// Skill label per row.
    pub skills: Vec<String>,
}

impl Run {
    /// Contiguous executions of each skill: (skill, first row, end row).
    pub fn executions(&self) -> Vec<(String, usize, usize)> {
        let mut out = Vec::new();
        let mut start = 0;
        for i in 1..=self.skills.len() {
            if i == self.skills.len() || self.skills[i] != self.skills[start] {
                out.push((self.skills[start].clone(), start, i));
                start = i;
            }
        }
        out
    }
}

/// The monitor of one skill.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SkillMonitor {
    /// Skill label.
    pub skill: String,
    /// Model fitted on all nominal executions.
    pub hmm: HdpVarHmm,
    /// Threshold statistics from held-out curves.
    pub curve: ThresholdCurve,
    /// Nominal executions used.
    pub executions: usize,
}

/// A trained monitor: one [`SkillMonitor`] per skill with enough nominal data.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MonitorModel {
    /// Signal columns.
    pub columns: Vec<String>,
    /// Standardisation fitted on all training rows.
    pub standardizer: Standardizer,
    /// Training parameters (c, downsample, window, …).
    pub params: MonitorParams,
    /// Per-skill monitors.
    pub skills: Vec<SkillMonitor>,
    /// Skills seen in training but not monitored, with the reason.
    pub unmonitored: Vec<(String, String)>,
}

impl ModelFormat for MonitorModel {
    const FORMAT: &'static str = "spair.monitor";
    const VERSION: u32 = 1;

    /// Refuse a file whose parts disagree (it would fail or panic when run).
    fn validate(&self) -> Result<(), String> {
        self.params.check().map_err(|e| e.to_string())?;
        let d = self.columns.len();
        let st = &self.standardizer;
        if d == 0 || st.columns != self.columns || st.mean.len() != d || st.std.len() != d {
            return Err(format!("standardizer does not match the {d} columns"));
        }
        if !st.mean.iter().chain(&st.std).all(|v| v.is_finite()) || st.std.iter().any(|s| *s <= 0.0)
        {
            return Err("standardizer has a non-finite mean or a non-positive std".into());
        }
        for s in &self.skills {
            let bad = |m: String| Err(format!("skill `{}`: {m}", s.skill));
            if s.hmm.d != d || s.hmm.ar_order != self.params.ar_order {
                return bad(format!("model of dimension {} for {d} columns", s.hmm.d));
            }
            s.hmm
                .validate()
                .map_err(|e| format!("skill `{}`: {e}", s.skill))?;
            let c = &s.curve;
            if c.mean.is_empty() || c.mean.len() != c.std.len() {
                return bad("threshold curve is empty or its mean and std differ in length".into());
            }
            if !c
                .mean
                .iter()
                .chain(&c.std)
                .chain([&c.rate])
                .all(|v| v.is_finite())
            {
                return bad("threshold curve has non-finite values".into());
            }
        }
        Ok(())
    }
}

/// Standardise, block-average and build the VAR design of one execution, as training does.
pub fn design_of(std: &Standardizer, s: &TimeSeries, p: &MonitorParams) -> Result<Design, String> {
    let ds = block_average(&std.apply(s)?, p.downsample);
    Design::new(&ds, p.ar_order, true)
}

/// Cumulative log-likelihood curve `L_0, L_1, …` of a design under `model`.
pub fn loglik_curve(
    model: &HdpVarHmm,
    design: &Design,
    d: usize,
) -> Result<Vec<f64>, IntrospectError> {
    let mut f = ForwardFilter::new(model)?;
    let mut out = Vec::with_capacity(design.n);
    // Feed the r conditioning samples, then the targets.
    for lag in (1..=design.ar_order).rev() {
        let x0 = design.x(0);
        f.push(&x0[(lag - 1) * d..lag * d]);
    }
    for t in 0..design.n {
        if f.push(design.y(t)).is_some() {
            out.push(f.cumulative());
        }
    }
    Ok(out)
}

/// Train a monitor on nominal runs.
pub fn train(runs: &[Run], params: &MonitorParams) -> Result<MonitorModel, IntrospectError> {
    params.check()?;
    let first = runs
        .first()
        .ok_or_else(|| IntrospectError::Data("no training run".into()))?;
    let series: Vec<TimeSeries> = runs.iter().map(|r| r.series.clone()).collect();
    let standardizer = Standardizer::fit(&series).map_err(IntrospectError::Data)?;
    let d = first.series.dim();
    // Executions per skill, in order of first appearance.
    let mut skills: Vec<(String, Vec<TimeSeries>)> = Vec::new();
    for r in runs {
        for (skill, a, b) in r.executions() {
            let s = TimeSeries {
                time: r.series.time[a..b].to_vec(),
                columns: r.series.columns.clone(),
                data: r.series.data[a * d..b * d].to_vec(),
            };
            match skills.iter_mut().find(|(k, _)| *k == skill) {
                Some((_, v)) => v.push(s),
                None => skills.push((skill, vec![s])),
            }
        }
    }
    let min_len = (params.ar_order + 2) * params.downsample;
    let mut out = Vec::new();
    let mut unmonitored = Vec::new();
    for (si, (skill, execs)) in skills.into_iter().enumerate() {
        let usable: Vec<&TimeSeries> = execs.iter().filter(|s| s.len() >= min_len).collect();
        if usable.len() < params.folds.max(super::threshold::MIN_RUNS) {
            unmonitored.push((
                skill,
                format!(
                    "{} executions of at least {min_len} samples; {} needed",
                    usable.len(),
                    params.folds.max(super::threshold::MIN_RUNS)
                ),
            ));
            continue;
        }
        let designs: Vec<Design> = usable
            .iter()
            .map(|s| design_of(&standardizer, s, params))
            .collect::<Result<_, _>>()
            .map_err(IntrospectError::Data)?;
        let mut order: Vec<usize> = (0..designs.len()).collect();
        order.shuffle(&mut StdRng::seed_from_u64(params.seed ^ si as u64));
        let mut curves = Vec::new();
        for fold in 0..params.folds {
            let held: Vec<usize> = order
                .iter()
                .copied()
                .skip(fold)
                .step_by(params.folds)
                .collect();
            let train_set: Vec<Design> = (0..designs.len())
                .filter(|i| !held.contains(i))
                .map(|i| designs[i].clone())
                .collect();
            let salt = (si * 100 + fold + 1) as u64;
            let fitted = fit(&train_set, &params.hmm_params(salt), || {})?;
            for &i in &held {
                curves.push(loglik_curve(&fitted.model, &designs[i], d)?);
            }
        }
        let curve = ThresholdCurve::fit(&curves)
            .map_err(|e| IntrospectError::Data(format!("skill `{skill}`: {e}")))?;
        let fitted = fit(&designs, &params.hmm_params((si * 100) as u64), || {})?;
        out.push(SkillMonitor {
            skill,
            hmm: fitted.model,
            curve,
            executions: designs.len(),
        });
    }
    if out.is_empty() {
        return Err(IntrospectError::Data(format!(
            "no skill has enough nominal executions to be monitored: {unmonitored:?}"
        )));
    }
    Ok(MonitorModel {
        columns: first.series.columns.clone(),
        standardizer,
        params: params.clone(),
        skills: out,
        unmonitored,
    })
}

/// The monitor's view of the latest sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonitorStatus {
    /// Index of the skill in the model.
    pub skill: usize,
    /// Modelled steps since the skill started.
    pub step: usize,
    /// Cumulative log-likelihood L_t.
    pub loglik: f64,
    /// θ(t).
    pub threshold: f64,
}

/// Online monitor over a stream of observations.
pub struct MonitorRunner<'m> {
    model: &'m MonitorModel,
    filters: Vec<ForwardFilter>,
    current: Option<usize>,
    current_label: String,
    active: bool,
    skill_start: f64,
    alarmed: bool,
    block: Vec<f64>,
    block_n: usize,
    row: Vec<f64>,
    ring: Vec<f64>,
    ring_head: usize,
    ring_len: usize,
    status: Option<MonitorStatus>,
}

impl<'m> MonitorRunner<'m> {
    /// Prepare filters for every monitored skill.
    pub fn new(model: &'m MonitorModel) -> Result<Self, IntrospectError> {
        let d = model.columns.len();
        Ok(Self {
            filters: model
                .skills
                .iter()
                .map(|s| ForwardFilter::new(&s.hmm))
                .collect::<Result<_, _>>()?,
            model,
            current: None,
            current_label: String::new(),
            active: false,
            skill_start: 0.0,
            alarmed: false,
            block: vec![0.0; d],
            block_n: 0,
            row: vec![0.0; d],
            ring: vec![0.0; d * model.params.window],
            ring_head: 0,
            ring_len: 0,
            status: None,
        })
    }

    /// Status after the latest modelled sample of a monitored skill.
    pub fn status(&self) -> Option<MonitorStatus> {
        self.status
    }

    fn switch_skill(&mut self, skill: &str, time: f64) {
        self.current_label.clear();
        self.current_label.push_str(skill);
        self.active = true;
        self.current = self.model.skills.iter().position(|s| s.skill == skill);
        if let Some(i) = self.current {
            self.filters[i].reset();
        }
        self.skill_start = time;
        self.alarmed = false;
        self.block_n = 0;
        self.status = None;
    }

    fn window(&self) -> Vec<Vec<f64>> {
        let d = self.model.columns.len();
        let w = self.model.params.window;
        (0..self.ring_len)
            .map(|i| {
                let idx = (self.ring_head + w - self.ring_len + i) % w;
                self.ring[idx * d..(idx + 1) * d].to_vec()
            })
            .collect()
    }
}

impl Detector for MonitorRunner<'_> {
    fn observe(&mut self, obs: Observation<'_>) -> Option<Anomaly> {
        let d = self.model.columns.len();
        if obs.values.len() != d {
            return None;
        }
        if !self.active || self.current_label != obs.skill {
            self.switch_skill(obs.skill, obs.time);
        }
        // Recent raw history for the diagnoser.
        let w = self.model.params.window;
        self.ring[self.ring_head * d..(self.ring_head + 1) * d].copy_from_slice(obs.values);
        self.ring_head = (self.ring_head + 1) % w;
        self.ring_len = (self.ring_len + 1).min(w);
        let si = self.current?;
        self.row.copy_from_slice(obs.values);
        self.model.standardizer.apply_row(&mut self.row);
        for (b, v) in self.block.iter_mut().zip(&self.row) {
            *b = if self.block_n == 0 { *v } else { *b + v };
        }
        self.block_n += 1;
        if self.block_n < self.model.params.downsample {
            return None;
        }
        let k = self.block_n as f64;
        self.block.iter_mut().for_each(|b| *b /= k);
        self.block_n = 0;
        let filter = &mut self.filters[si];
        filter.push(&self.block)?;
        let step = filter.steps() - 1;
        let loglik = filter.cumulative();
        let threshold = self.model.skills[si]
            .curve
            .threshold(step, self.model.params.c);
        self.status = Some(MonitorStatus {
            skill: si,
            step,
            loglik,
            threshold,
        });
        if self.alarmed || loglik >= threshold {
            return None;
        }
        self.alarmed = true;
        Some(Anomaly {
            time: obs.time,
            skill: self.current_label.clone(),
            skill_time: obs.time - self.skill_start,
            score: loglik,
            threshold,
            margin: loglik - threshold,
            columns: self.model.columns.clone(),
            window: self.window(),
            source: crate::anomaly::AnomalySource::Detector,
        })
    }

    fn reset(&mut self) {
        self.current = None;
        self.active = false;
        self.current_label.clear();
        self.ring_len = 0;
        self.status = None;
    }
}
