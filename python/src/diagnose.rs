//! `spair.Diagnoser` and `spair.Diagnosis`: one sticky HDP-VAR-HMM per anomaly
//! type, calibrated window likelihoods (`spair::introspect::diagnoser`), as
//! `spair diagnose`.

use crate::convert::{self, nth};
use crate::errors::OrRaise;
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use spair::hmm::HdpVarHmmParams;
use spair::introspect::diagnoser::{DiagnoserOptions, HmmDiagnoser, LabelledWindow};
use spair::model_file;
use std::path::PathBuf;

/// The diagnosis of one window.
#[pyclass(module = "spair", frozen)]
pub struct Diagnosis {
    /// The anomaly type, or `None` for unknown (the best class rejected it).
    #[pyo3(get)]
    label: Option<String>,
    /// The best-scoring class (also when the label is unknown).
    #[pyo3(get)]
    best_class: String,
    /// Calibrated probability of `best_class` among the known types.
    #[pyo3(get)]
    confidence: f64,
    /// Modelled samples of the window.
    #[pyo3(get)]
    samples: usize,
    /// Class names, in model order (of `probabilities` and `scores`).
    #[pyo3(get)]
    classes: Vec<String>,
    probabilities: Vec<f64>,
    scores: Vec<f64>,
}

#[pymethods]
impl Diagnosis {
    /// Calibrated probabilities of every class, in `classes` order.
    #[getter]
    fn probabilities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.probabilities.clone().into_pyarray(py)
    }

    /// Per-sample log-likelihood of the window under each class model.
    #[getter]
    fn scores<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.scores.clone().into_pyarray(py)
    }

    fn __repr__(&self) -> String {
        format!(
            "Diagnosis(label={:?}, best_class={:?}, confidence={:.3})",
            self.label, self.best_class, self.confidence
        )
    }
}

/// A trained anomaly diagnoser (`spair::introspect::diagnoser::HmmDiagnoser`),
/// the model file `spair diagnose train` writes.
#[pyclass(module = "spair", frozen)]
pub struct Diagnoser {
    model: HmmDiagnoser,
}

/// The per-class HMM parameters: the diagnosis preset with the options given.
fn hmm_params(
    truncation: Option<usize>,
    ar_order: Option<usize>,
    iterations: Option<usize>,
    burn_in: Option<usize>,
    seed: Option<u64>,
) -> PyResult<HdpVarHmmParams> {
    let mut p = HdpVarHmmParams::diagnosis();
    macro_rules! set {
        ($($name:ident),*) => {$(if let Some(v) = $name { p = p.$name(v); })*};
    }
    set!(truncation, ar_order, iterations, burn_in, seed);
    p.checked().or_raise()?;
    Ok(p)
}

#[pymethods]
impl Diagnoser {
    /// Train on labelled windows (`samples × columns` arrays, one label
    /// each): one sticky HDP-VAR-HMM per label, calibrated confidence and
    /// unknown thresholds. Unset options take `spair diagnose train`'s defaults.
    #[staticmethod]
    #[pyo3(signature = (windows, labels, *, times=None, columns=None, standardize=None,
        downsample=None, tare=None, truncation=None, ar_order=None, iterations=None,
        burn_in=None, seed=None))]
    #[allow(clippy::too_many_arguments)]
    fn train(
        py: Python<'_>,
        windows: Vec<Bound<'_, PyAny>>,
        labels: Vec<String>,
        times: Option<Vec<Bound<'_, PyAny>>>,
        columns: Option<Vec<String>>,
        standardize: Option<bool>,
        downsample: Option<usize>,
        tare: Option<f64>,
        truncation: Option<usize>,
        ar_order: Option<usize>,
        iterations: Option<usize>,
        burn_in: Option<usize>,
        seed: Option<u64>,
    ) -> PyResult<Self> {
        let n = windows.len();
        if labels.len() != n {
            return Err(PyValueError::new_err(format!(
                "labels: {} labels for {n} windows",
                labels.len()
            )));
        }
        let params = hmm_params(truncation, ar_order, iterations, burn_in, seed)?;
        let d = DiagnoserOptions::default();
        let options = DiagnoserOptions {
            standardize: standardize.unwrap_or(d.standardize),
            downsample: downsample.unwrap_or(d.downsample),
            tare_s: tare.unwrap_or(d.tare_s),
            ..d
        };
        let windows = windows
            .iter()
            .zip(labels)
            .enumerate()
            .map(|(i, (w, label))| {
                let name = format!("windows[{i}]");
                let t = nth(times.as_ref(), i, n, "times")?;
                Ok(LabelledWindow {
                    series: convert::series(w, t.as_ref(), columns.as_deref(), &name)?,
                    name,
                    label,
                })
            })
            .collect::<PyResult<Vec<_>>>()?;
        let model = py
            .detach(|| HmmDiagnoser::train(&windows, "time", &params, &options))
            .or_raise()?;
        Ok(Self { model })
    }

    /// Read a model file written by `save` or `spair diagnose train`.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let model: HmmDiagnoser = model_file::load(&path).or_raise()?;
        model.validate().or_raise()?;
        Ok(Self { model })
    }

    /// Write the model file (atomically).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        model_file::save(&path, &self.model).or_raise()
    }

    /// Diagnose one window (`samples × columns`, the diagnoser's columns in
    /// order; `time` in s, default 0, 1, 2, …, must match the training
    /// sampling period).
    #[pyo3(signature = (window, time=None))]
    fn diagnose(
        &self,
        window: &Bound<'_, PyAny>,
        time: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Diagnosis> {
        let m = &self.model;
        let s = convert::series(window, time, Some(&m.columns), "window")?;
        let d = m.diagnose("window", &s).or_raise()?;
        Ok(Diagnosis {
            label: d.label,
            best_class: d.best_class,
            confidence: d.confidence,
            samples: d.samples,
            classes: m.class_names(),
            probabilities: d.probabilities,
            scores: d.scores,
        })
    }

    /// Anomaly types, in model order.
    #[getter]
    fn classes(&self) -> Vec<String> {
        self.model.class_names()
    }

    /// Signal columns, in order.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.model.columns.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "Diagnoser(columns={:?}, classes={:?})",
            self.model.columns,
            self.model.class_names()
        )
    }
}
