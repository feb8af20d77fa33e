//! `spair.Monitor` and `spair.Alarm`: the IMP log-likelihood monitor
//! (`spair::introspect`), trained from arrays or loaded from a model file that
//! `spair monitor train` wrote, observing one sample at a time.

use crate::convert::{self, nth};
use crate::errors::{MonitorError, OrRaise};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use self_cell::self_cell;
use spair::anomaly::{Anomaly, Detector, Observation};
use spair::hmm::HdpVarHmmParams;
use spair::introspect::{
    train, Band, Detection, MonitorModel, MonitorParams, MonitorRunner, MonitorValidParams, Run,
    SamplePeriodWatch, ThresholdKind,
};
use spair::model_file;
use spair::signal::SeriesError;
use std::path::PathBuf;

self_cell!(
    /// A monitor model and the online runner that reads it.
    struct Live {
        owner: MonitorModel,
        #[covariant]
        dependent: MonitorRunner,
    }
);

/// An anomaly the monitor raised ([`Anomaly`]), with the row of the batch
/// that raised it when it came from `observe_many`.
#[pyclass(module = "spair", frozen)]
pub struct Alarm {
    /// Time of the sample that raised it (s).
    #[pyo3(get)]
    time: f64,
    /// Skill running at that time.
    #[pyo3(get)]
    skill: String,
    /// Time since the skill started (s).
    #[pyo3(get)]
    skill_time: f64,
    /// The tested score (cumulative log-likelihood, or the latent-state score).
    #[pyo3(get)]
    score: f64,
    /// The threshold it fell below.
    #[pyo3(get)]
    threshold: f64,
    /// `score − threshold` (negative).
    #[pyo3(get)]
    margin: f64,
    /// The monitor's columns (of `window`).
    #[pyo3(get)]
    columns: Vec<String>,
    /// Row of the `observe_many` batch (`None` from `observe`).
    #[pyo3(get)]
    index: Option<usize>,
    /// The window's values, row-major.
    samples: Vec<f64>,
}

impl Alarm {
    fn new(a: Anomaly, index: Option<usize>) -> Self {
        Self {
            time: a.time,
            skill: a.skill,
            skill_time: a.skill_time,
            score: a.score,
            threshold: a.threshold,
            margin: a.margin,
            columns: a.columns,
            index,
            samples: a.window.concat(),
        }
    }
}

#[pymethods]
impl Alarm {
    /// The most recent raw samples (oldest first), `samples × columns`.
    #[getter]
    fn window<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let d = self.columns.len().max(1);
        PyArray1::from_slice(py, &self.samples).reshape([self.samples.len() / d, d])
    }

    fn __repr__(&self) -> String {
        format!(
            "Alarm(time={}, skill={:?}, skill_time={}, score={:.3}, threshold={:.3})",
            self.time, self.skill, self.skill_time, self.score, self.threshold
        )
    }
}

/// The IMP log-likelihood monitor: one sticky HDP-VAR-HMM and threshold
/// curve per skill; `observe` feeds one sample and returns an `Alarm` when
/// the skill's cumulative log-likelihood falls below its threshold.
#[pyclass(module = "spair")]
pub struct Monitor {
    live: Live,
    /// Samples observed since creation or `reset` (the default time).
    count: u64,
    /// The check of given times against the model's sampling period.
    period: SamplePeriodWatch,
}

fn band_name(b: Band) -> &'static str {
    match b {
        Band::Gaussian => "gaussian",
        Band::Student => "student",
    }
}

impl Monitor {
    fn with(model: MonitorModel, detection: Detection) -> PyResult<Self> {
        let live =
            Live::try_new(model, |m| MonitorRunner::with_detection(m, detection)).or_raise()?;
        Ok(Self {
            live,
            count: 0,
            period: SamplePeriodWatch::default(),
        })
    }

    fn model(&self) -> &MonitorModel {
        self.live.borrow_owner()
    }

    /// The time of the next sample: the one given, or the sample count.
    fn time(&self, time: Option<f64>) -> PyResult<f64> {
        match time {
            Some(t) => Ok(t),
            None => {
                let p = self.live.borrow_dependent().detection().persistence;
                if p > 0.0 {
                    return Err(MonitorError::new_err(format!(
                        "this monitor waits {p} s below its threshold before an alarm: \
                         give each sample's time (seconds)"
                    )));
                }
                let dt = self.model().sample_period_s;
                Ok(self.count as f64 * if dt > 0.0 { dt } else { 1.0 })
            }
        }
    }

    /// A given time stamp: its stream's sampling period must be the model's
    /// (checked once, on the median of the first intervals, as `spair monitor run`).
    fn check_time(&mut self, time: Option<f64>) -> PyResult<()> {
        if let Some(t) = time {
            let model = self.live.borrow_owner();
            self.period.push(model, "", t).or_raise()?;
        }
        Ok(())
    }

    /// One sample through the runner, checking its length and values.
    fn step(&mut self, values: &[f64], time: f64, skill: &str) -> PyResult<Option<Anomaly>> {
        let columns = &self.model().columns;
        if values.len() != columns.len() {
            return Err(SeriesError::Shape {
                values: values.len(),
                samples: 1,
                columns: columns.len(),
            })
            .or_raise();
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(SeriesError::NonFinite {
                sample: 0,
                column: columns[i].clone(),
            })
            .or_raise();
        }
        self.count += 1;
        let obs = Observation {
            time,
            skill,
            values,
        };
        Ok(self.live.with_dependent_mut(|_, r| r.observe(obs)))
    }
}

/// The sampler and monitor parameters of `Monitor.train`, built as
/// `spair monitor train` builds them (burn-in: a third of the iterations).
#[allow(clippy::too_many_arguments)]
fn train_params(
    truncation: Option<usize>,
    ar_order: Option<usize>,
    iterations: Option<usize>,
    burn_in: Option<usize>,
    seed: Option<u64>,
    c: Option<f64>,
    folds: Option<usize>,
    downsample: Option<usize>,
    detection: (Option<&str>, Option<&str>, Option<f64>),
    latent_window: Option<usize>,
) -> PyResult<MonitorParams> {
    let d = MonitorValidParams::default();
    let iterations = iterations.unwrap_or(d.hmm().iterations());
    let hmm = HdpVarHmmParams::monitoring()
        .truncation(truncation.unwrap_or(d.hmm().truncation()))
        .ar_order(ar_order.unwrap_or(d.hmm().ar_order()))
        .iterations(iterations)
        .burn_in(burn_in.unwrap_or(iterations / 3))
        .seed(seed.unwrap_or(d.hmm().seed()))
        .check()
        .or_raise()?;
    let (threshold, band, persistence) = detection;
    let p = MonitorParams::default()
        .hmm(hmm)
        .c(c.unwrap_or(d.c()))
        .folds(folds.unwrap_or(d.folds()))
        .downsample(downsample.unwrap_or(d.downsample()))
        .threshold(threshold.map_or(Ok(d.threshold()), str::parse).or_raise()?)
        .band(band.map_or(Ok(d.band()), str::parse).or_raise()?)
        .persistence(persistence.unwrap_or(d.persistence()))
        .latent_window(latent_window.unwrap_or(d.latent_window()));
    p.checked().or_raise()?;
    Ok(p)
}

/// Per-row skill labels of a run of `n` rows: a string for the whole run, a
/// sequence of `n` strings, or `None` (one unnamed skill).
fn skill_labels(labels: Option<&Bound<'_, PyAny>>, n: usize, what: &str) -> PyResult<Vec<String>> {
    match labels {
        None => Ok(vec![String::new(); n]),
        Some(s) if s.is_instance_of::<PyString>() => Ok(vec![s.extract()?; n]),
        Some(s) => {
            let v: Vec<String> = s.extract()?;
            if v.len() != n {
                return Err(PyValueError::new_err(format!(
                    "{what}: {} skill labels for {n} samples",
                    v.len()
                )));
            }
            Ok(v)
        }
    }
}

/// Training runs from arrays, per-run skill labels and times.
fn runs(
    arrays: &[Bound<'_, PyAny>],
    skills: Option<&Vec<Bound<'_, PyAny>>>,
    times: Option<&Vec<Bound<'_, PyAny>>>,
    columns: Option<&[String]>,
) -> PyResult<Vec<Run>> {
    let n = arrays.len();
    arrays
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let what = format!("runs[{i}]");
            let t = nth(times, i, n, "times")?;
            let series = convert::series(a, t.as_ref(), columns, &what)?;
            let s = nth(skills, i, n, "skills")?;
            let skills = skill_labels(s.as_ref(), series.len(), &what)?;
            Ok(Run {
                name: what,
                series,
                skills,
            })
        })
        .collect()
}

#[pymethods]
impl Monitor {
    /// Train on nominal runs (`spair::introspect::train`): per skill, a sticky
    /// HDP-VAR-HMM of its executions and thresholds calibrated by k-fold
    /// cross-validation. Unset options take `spair monitor train`'s defaults.
    #[staticmethod]
    #[pyo3(signature = (runs, skills=None, *, times=None, columns=None, skill_column="skill",
        c=None, folds=None, downsample=None, truncation=None, ar_order=None, iterations=None,
        burn_in=None, seed=None, threshold=None, band=None, persistence=None, latent_window=None))]
    #[allow(clippy::too_many_arguments)]
    fn train(
        py: Python<'_>,
        runs: Vec<Bound<'_, PyAny>>,
        skills: Option<Vec<Bound<'_, PyAny>>>,
        times: Option<Vec<Bound<'_, PyAny>>>,
        columns: Option<Vec<String>>,
        skill_column: Option<&str>,
        c: Option<f64>,
        folds: Option<usize>,
        downsample: Option<usize>,
        truncation: Option<usize>,
        ar_order: Option<usize>,
        iterations: Option<usize>,
        burn_in: Option<usize>,
        seed: Option<u64>,
        threshold: Option<&str>,
        band: Option<&str>,
        persistence: Option<f64>,
        latent_window: Option<usize>,
    ) -> PyResult<Self> {
        let params = train_params(
            truncation,
            ar_order,
            iterations,
            burn_in,
            seed,
            c,
            folds,
            downsample,
            (threshold, band, persistence),
            latent_window,
        )?;
        let runs = self::runs(&runs, skills.as_ref(), times.as_ref(), columns.as_deref())?;
        let mut model = py.detach(|| train(&runs, &params)).or_raise()?;
        model.time_column = Some(spair::signal::DEFAULT_TIME_COLUMN.to_string());
        let per_skill = model.per_skill();
        model.skill_column = skill_column.filter(|_| per_skill).map(str::to_string);
        let detection = model.params.detection();
        Self::with(model, detection)
    }

    /// Read a model file written by `Monitor.save` or `spair monitor train`.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let model: MonitorModel = model_file::load(&path).or_raise()?;
        let detection = model.params.detection();
        Self::with(model, detection)
    }

    /// Write the model file (atomically), readable by `spair monitor run|eval`.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        model_file::save(&path, self.model()).or_raise()
    }

    /// A new monitor on the same model deciding by another rule (unset: as
    /// now): `threshold` `"cumulative"` or `"latent"`, `band` `"student"` or
    /// `"gaussian"`, width `c`, `persistence` (s), as `spair monitor run` options.
    #[pyo3(signature = (*, threshold=None, band=None, c=None, persistence=None))]
    fn with_detection(
        &self,
        threshold: Option<&str>,
        band: Option<&str>,
        c: Option<f64>,
        persistence: Option<f64>,
    ) -> PyResult<Self> {
        let mut d = *self.live.borrow_dependent().detection();
        if let Some(t) = threshold {
            d.threshold = t.parse::<ThresholdKind>().or_raise()?;
        }
        if let Some(b) = band {
            d.band = b.parse::<Band>().or_raise()?;
        }
        d.c = c.unwrap_or(d.c);
        d.persistence = persistence.unwrap_or(d.persistence);
        Self::with(self.model().clone(), d)
    }

    /// Feed one sample (one value per column). `time` (s) defaults to the
    /// number of samples observed so far times the model's sampling period;
    /// given times must be at the model's rate (the median of the first 20
    /// intervals within 5 %, else `MonitorError`); `skill` names the running skill
    /// (empty for a model trained without skills). Returns an `Alarm` on the
    /// first threshold crossing of a skill execution, else `None`.
    #[pyo3(signature = (sample, time=None, skill=""))]
    fn observe(
        &mut self,
        sample: &Bound<'_, PyAny>,
        time: Option<f64>,
        skill: &str,
    ) -> PyResult<Option<Alarm>> {
        let t = self.time(time)?;
        self.check_time(time)?;
        let alarm = match sample.cast::<PyArray1<f64>>() {
            Ok(a) if a.is_c_contiguous() => self.step(a.readonly().as_slice()?, t, skill)?,
            _ => {
                let v: Vec<f64> = sample.extract()?;
                self.step(&v, t, skill)?
            }
        };
        Ok(alarm.map(|a| Alarm::new(a, None)))
    }

    /// Feed a batch, `samples × columns` (rows in order), with optional
    /// `times` (one per row) and `skills` (one string for all rows, or one per
    /// row). Returns the alarms raised, each with its row in `index`.
    #[pyo3(signature = (samples, times=None, skills=None))]
    fn observe_many(
        &mut self,
        samples: &Bound<'_, PyAny>,
        times: Option<&Bound<'_, PyAny>>,
        skills: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Vec<Alarm>> {
        let (values, n, d) = convert::rows(samples, "samples")?;
        let times = times.map(|t| convert::values(t, "times")).transpose()?;
        if let Some(t) = times.as_ref().filter(|t| t.len() != n) {
            return Err(PyValueError::new_err(format!(
                "times: {} values for {n} samples",
                t.len()
            )));
        }
        let one = skills.filter(|s| s.is_instance_of::<PyString>());
        let labels = match one {
            Some(_) => Vec::new(),
            None => skill_labels(skills, n, "skills")?,
        };
        let one: String = one.map(|s| s.extract()).transpose()?.unwrap_or_default();
        let mut out = Vec::new();
        for i in 0..n {
            let given = times.as_ref().map(|t| t[i]);
            let t = self.time(given)?;
            self.check_time(given)?;
            let skill = labels.get(i).unwrap_or(&one);
            if let Some(a) = self.step(&values[i * d..(i + 1) * d], t, skill)? {
                out.push(Alarm::new(a, Some(i)));
            }
        }
        Ok(out)
    }

    /// Forget the current execution (a new run starts); the default time
    /// restarts at 0.
    fn reset(&mut self) {
        self.count = 0;
        self.period = SamplePeriodWatch::default();
        self.live.with_dependent_mut(|_, r| r.reset());
    }

    /// The monitor's view of the latest modelled sample: `skill`, `step`,
    /// `score` and `threshold`, or `None` before any.
    fn status<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(s) = self.live.borrow_dependent().status() else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("skill", &self.model().skills[s.skill].skill)?;
        d.set_item("step", s.step)?;
        d.set_item("score", s.loglik)?;
        d.set_item("threshold", s.threshold)?;
        Ok(Some(d))
    }

    /// Signal columns, in the order `observe` expects.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.model().columns.clone()
    }

    /// The monitored skills.
    #[getter]
    fn skills(&self) -> Vec<String> {
        self.model()
            .skills
            .iter()
            .map(|s| s.skill.clone())
            .collect()
    }

    /// Skills seen in training but not monitored, with the reason.
    #[getter]
    fn unmonitored(&self) -> Vec<(String, String)> {
        self.model().unmonitored.clone()
    }

    /// The column naming each row's skill in the data (`None`: the model
    /// watches each recording as one skill).
    #[getter]
    fn skill_column(&self) -> Option<String> {
        self.model().skill_column.clone()
    }

    /// The detection rule in use: `threshold`, `band`, `c`, `persistence`.
    #[getter]
    fn detection<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let det = self.live.borrow_dependent().detection();
        let d = PyDict::new(py);
        d.set_item("threshold", det.threshold.to_string())?;
        d.set_item("band", band_name(det.band))?;
        d.set_item("c", det.c)?;
        d.set_item("persistence", det.persistence)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Monitor(columns={:?}, skills={:?}, {})",
            self.model().columns,
            self.skills(),
            self.live.borrow_dependent().detection()
        )
    }
}
