//! numpy arrays (or anything `numpy.asarray` accepts) into the library's
//! series, and back.

use crate::errors::OrRaise;
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use spair::signal::TimeSeries;

/// `obj` as a float64 array of `ndim` dimensions (converted by
/// `numpy.asarray` when it is not one already); `what` names it in errors.
fn as_float_array<'py>(
    obj: &Bound<'py, PyAny>,
    ndim: usize,
    what: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let np = obj.py().import("numpy")?;
    let a = np.call_method1("asarray", (obj, "float64"))?;
    let found: usize = a.getattr("ndim")?.extract()?;
    if found != ndim {
        let shape = if ndim == 2 {
            "samples × columns"
        } else {
            "one value per sample"
        };
        return Err(PyValueError::new_err(format!(
            "{what}: expected a {ndim}-D array ({shape}), got {found}-D"
        )));
    }
    Ok(a)
}

/// A 2-D float64 array, row-major values, and its (rows, columns).
pub fn rows(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<(Vec<f64>, usize, usize)> {
    let a = as_float_array(obj, 2, what)?;
    let a: PyReadonlyArray2<f64> = a.extract()?;
    let (n, d) = (a.shape()[0], a.shape()[1]);
    Ok((a.as_array().iter().copied().collect(), n, d))
}

/// A 1-D float64 array as a vector.
pub fn values(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    let a = as_float_array(obj, 1, what)?;
    let a: PyReadonlyArray1<f64> = a.extract()?;
    Ok(a.as_array().to_vec())
}

/// Column names `x0, x1, …` for `d` unnamed columns.
pub fn default_columns(d: usize) -> Vec<String> {
    (0..d).map(|i| format!("x{i}")).collect()
}

/// A time series from a `samples × columns` array, optional time stamps
/// (default 0, 1, 2, … s) and optional column names (default `x0, x1, …`).
pub fn series(
    data: &Bound<'_, PyAny>,
    time: Option<&Bound<'_, PyAny>>,
    columns: Option<&[String]>,
    what: &str,
) -> PyResult<TimeSeries> {
    let (values, n, d) = rows(data, what)?;
    let time = match time {
        Some(t) => self::values(t, &format!("{what} time"))?,
        None => (0..n).map(|t| t as f64).collect(),
    };
    let columns = columns.map_or_else(|| default_columns(d), <[String]>::to_vec);
    TimeSeries::new(time, columns, values).or_raise()
}

/// The `i`-th entry of an optional list of per-item arguments (times of each
/// run, say), checking the list's length against `n` items.
pub fn nth<'py>(
    list: Option<&Vec<Bound<'py, PyAny>>>,
    i: usize,
    n: usize,
    what: &str,
) -> PyResult<Option<Bound<'py, PyAny>>> {
    match list {
        None => Ok(None),
        Some(l) if l.len() != n => Err(PyValueError::new_err(format!(
            "{what}: {} entries for {n} arrays",
            l.len()
        ))),
        Some(l) => Ok(Some(l[i].clone())),
    }
}
