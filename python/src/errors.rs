//! Python exceptions: `spair.SpairError` and one subclass per library module
//! whose errors cross the binding. The message of every exception is the
//! library error's own `Display` text, unchanged.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    _spair,
    SpairError,
    PyException,
    "Base class of every error spair raises."
);
create_exception!(
    _spair,
    SeriesError,
    SpairError,
    "Arrays that do not form a time series (shape, non-finite values, time order)."
);
create_exception!(
    _spair,
    ModelFileError,
    SpairError,
    "A model file that cannot be read or written (I/O, corrupt, wrong kind or version)."
);
create_exception!(
    _spair,
    SegmentationError,
    SpairError,
    "Errors of the sticky HDP-VAR-HMM (parameters, data, numerics)."
);
create_exception!(
    _spair,
    MonitorError,
    SpairError,
    "Errors of the log-likelihood monitor (parameters, data, training)."
);
create_exception!(
    _spair,
    DiagnoserError,
    SpairError,
    "Errors of the anomaly diagnoser."
);
create_exception!(
    _spair,
    PrimitiveError,
    SpairError,
    "Errors of DMP fitting and rollout."
);
create_exception!(
    _spair,
    RobotError,
    SpairError,
    "Errors of URDF loading, chains and kinematics."
);

/// A library error as the Python exception of its module (same message).
pub trait ToPyErr {
    /// The exception.
    fn py_err(self) -> PyErr;
}

macro_rules! to_py_err {
    ($($ty:ty => $exc:ident),* $(,)?) => {
        $(impl ToPyErr for $ty {
            fn py_err(self) -> PyErr {
                $exc::new_err(self.to_string())
            }
        })*
    };
}

to_py_err!(
    spair::signal::SeriesError => SeriesError,
    spair::model_file::ModelFileError => ModelFileError,
    spair::hmm::HmmError => SegmentationError,
    spair::hmm::ParamError => SegmentationError,
    spair::introspect::IntrospectError => MonitorError,
    spair::introspect::ThresholdError => MonitorError,
    spair::introspect::diagnoser::DiagnoserError => DiagnoserError,
    spair::primitive::PrimitiveError => PrimitiveError,
    spair::primitive::DemoError => PrimitiveError,
    spair::robot::RobotError => RobotError,
);

/// `Result<T, E>` with `E` a library error, into a `PyResult`.
pub trait OrRaise<T> {
    /// Raise the error's Python exception.
    fn or_raise(self) -> PyResult<T>;
}

impl<T, E: ToPyErr> OrRaise<T> for Result<T, E> {
    fn or_raise(self) -> PyResult<T> {
        self.map_err(ToPyErr::py_err)
    }
}

/// Register the exception classes in the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("SpairError", py.get_type::<SpairError>())?;
    m.add("SeriesError", py.get_type::<SeriesError>())?;
    m.add("ModelFileError", py.get_type::<ModelFileError>())?;
    m.add("SegmentationError", py.get_type::<SegmentationError>())?;
    m.add("MonitorError", py.get_type::<MonitorError>())?;
    m.add("DiagnoserError", py.get_type::<DiagnoserError>())?;
    m.add("PrimitiveError", py.get_type::<PrimitiveError>())?;
    m.add("RobotError", py.get_type::<RobotError>())?;
    Ok(())
}
