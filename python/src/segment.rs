//! `spair.segment` and `spair.SegmentationModel`: demonstrations into states
//! with the sticky HDP-VAR-HMM (Fox et al. 2011), as `spair segment`.

use crate::convert::{self, nth};
use crate::errors::OrRaise;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use spair::hmm::{Design, HdpVarHmmParams, HmmError, SegmentationModel as Model};
use spair::model_file;
use spair::segment::{block_average, segment as fit, SegmentOptions};
use spair::signal::Recording;
use std::path::PathBuf;

/// A fitted segmentation model (`spair::hmm::SegmentationModel`): the HMM
/// with the columns, standardisation and downsampling it was fitted with; the
/// file `spair segment` writes.
#[pyclass(module = "spair", frozen)]
pub struct SegmentationModel {
    model: Model,
}

#[pymethods]
impl SegmentationModel {
    /// Read a model file written by `save` or `spair segment`.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Ok(Self {
            model: model_file::load(&path).or_raise()?,
        })
    }

    /// Write the model file (atomically).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        model_file::save(&path, &self.model).or_raise()
    }

    /// Signal columns, in order.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.model.columns.clone()
    }

    /// Block-average factor applied before fitting.
    #[getter]
    fn downsample(&self) -> usize {
        self.model.downsample
    }

    /// Number of states L (the weak-limit truncation; some may be unused).
    #[getter]
    fn num_states(&self) -> usize {
        self.model.hmm.num_states()
    }

    /// VAR order r.
    #[getter]
    fn ar_order(&self) -> usize {
        self.model.hmm.ar_order
    }

    /// Transition probabilities π (L × L, rows sum to 1).
    #[getter]
    fn transition_matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let l = self.model.hmm.num_states();
        let pi: Vec<f64> = self.model.hmm.log_pi.iter().map(|v| v.exp()).collect();
        pi.into_pyarray(py).reshape([l, l])
    }

    /// `log p(y_{r+1:T} | y_{1:r}, θ)` of a recording (`samples × columns`),
    /// standardised and block-averaged as in training.
    #[pyo3(signature = (data, time=None))]
    fn log_likelihood(
        &self,
        data: &Bound<'_, PyAny>,
        time: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<f64> {
        let m = &self.model;
        let s = convert::series(data, time, Some(&m.columns), "data")?;
        let st = m.standardizer.apply(&s).or_raise()?;
        let ds = block_average(&st, m.downsample);
        let design = Design::new(&ds, m.hmm.ar_order, m.hmm.affine)
            .map_err(HmmError::from)
            .or_raise()?;
        m.hmm.log_likelihood(&design).or_raise()
    }

    fn __repr__(&self) -> String {
        format!(
            "SegmentationModel(columns={:?}, states={}, ar_order={}, downsample={})",
            self.model.columns,
            self.model.hmm.num_states(),
            self.model.hmm.ar_order,
            self.model.downsample
        )
    }
}

/// The sampler parameters: the segmentation preset with the options given.
#[allow(clippy::too_many_arguments)]
fn hmm_params(
    truncation: Option<usize>,
    ar_order: Option<usize>,
    iterations: Option<usize>,
    burn_in: Option<usize>,
    chains: Option<usize>,
    seed: Option<u64>,
    kappa: Option<f64>,
    affine: Option<bool>,
) -> PyResult<HdpVarHmmParams> {
    let mut p = HdpVarHmmParams::segmentation();
    macro_rules! set {
        ($($name:ident),*) => {$(if let Some(v) = $name { p = p.$name(v); })*};
    }
    set!(truncation, ar_order, iterations, burn_in, chains, seed, affine);
    if let Some(k) = kappa {
        p = p.kappa_init(k);
    }
    p.checked().or_raise()?;
    Ok(p)
}

/// Segment recordings (`samples × columns` arrays) with the sticky
/// HDP-VAR-HMM (`spair::segment::segment`). Returns one array of state
/// labels per recording (one per row, numbered in order of first
/// appearance) and the fitted `SegmentationModel`. Unset sampler options
/// take `spair segment`'s defaults.
#[pyfunction]
#[pyo3(signature = (recordings, *, times=None, columns=None, standardize=false, downsample=1,
    min_duration=0.0, truncation=None, ar_order=None, iterations=None, burn_in=None,
    chains=None, seed=None, kappa=None, affine=None))]
#[allow(clippy::too_many_arguments)]
pub fn segment<'py>(
    py: Python<'py>,
    recordings: Vec<Bound<'py, PyAny>>,
    times: Option<Vec<Bound<'py, PyAny>>>,
    columns: Option<Vec<String>>,
    standardize: bool,
    downsample: usize,
    min_duration: f64,
    truncation: Option<usize>,
    ar_order: Option<usize>,
    iterations: Option<usize>,
    burn_in: Option<usize>,
    chains: Option<usize>,
    seed: Option<u64>,
    kappa: Option<f64>,
    affine: Option<bool>,
) -> PyResult<(Vec<Bound<'py, PyArray1<i64>>>, SegmentationModel)> {
    let params = hmm_params(
        truncation, ar_order, iterations, burn_in, chains, seed, kappa, affine,
    )?;
    let n = recordings.len();
    let recs = recordings
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let what = format!("recordings[{i}]");
            let t = nth(times.as_ref(), i, n, "times")?;
            Ok(Recording {
                series: convert::series(a, t.as_ref(), columns.as_deref(), &what)?,
                path: PathBuf::from(what),
                labels: Vec::new(),
                texts: Vec::new(),
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    if recs.is_empty() {
        return Err(HmmError::Data("no input".into())).or_raise();
    }
    let opts = SegmentOptions {
        standardize,
        downsample,
        min_duration_s: min_duration,
        // The rest rule (`spair segment --rest-columns`) is not exposed here.
        rest: None,
    };
    let out = py
        .detach(|| fit(&recs, "time", &params, &opts, || {}))
        .or_raise()?;
    let labels = out
        .labelled
        .iter()
        .map(|l| {
            let v: Vec<i64> = l.states.iter().map(|&s| s as i64).collect();
            v.into_pyarray(py)
        })
        .collect();
    Ok((labels, SegmentationModel { model: out.model }))
}
