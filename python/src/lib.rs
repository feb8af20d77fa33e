//! Python bindings of spair (pyo3, abi3): the module `spair._spair`, which the
//! `spair` package re-exports. numpy arrays in and out; library errors become
//! `spair.SpairError` subclasses with the library's messages; model files are
//! the ones the `spair` command line reads and writes.

mod convert;
mod diagnose;
mod dmp;
mod errors;
mod monitor;
mod robot;
mod segment;

use pyo3::prelude::*;

/// The compiled part of the `spair` package.
#[pymodule]
fn _spair(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<monitor::Monitor>()?;
    m.add_class::<monitor::Alarm>()?;
    m.add_function(wrap_pyfunction!(segment::segment, m)?)?;
    m.add_class::<segment::SegmentationModel>()?;
    m.add_class::<diagnose::Diagnoser>()?;
    m.add_class::<diagnose::Diagnosis>()?;
    m.add_class::<dmp::Dmp>()?;
    m.add_class::<robot::Robot>()?;
    m.add_class::<robot::Chain>()?;
    m.add_class::<robot::IkSolution>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
