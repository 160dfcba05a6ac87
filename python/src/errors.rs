//! drmap's error as a Python exception, with the command line's message.

use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// The crate's error as a Python exception: `RuntimeError` for the GPU device and the
/// adapter (and a simulation that diverged), `KeyboardInterrupt` for an interrupt, `ValueError`
/// for everything else (bad arguments, files, slices, arms), each with the command line's
/// message.
pub fn py_err(e: drmap::Error) -> PyErr {
    use drmap::Error as E;
    match e {
        E::NoAdapter(_) | E::Device(_) | E::Simulation(_) | E::Accuracy(_) => {
            PyRuntimeError::new_err(e.to_string())
        }
        E::Interrupted => PyKeyboardInterrupt::new_err("interrupted"),
        other => PyValueError::new_err(other.to_string()),
    }
}

/// A `ValueError` with `message`.
pub fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// A `RuntimeError` for what should not happen (an array whose shape does not hold its values,
/// a map.json that does not serialise): `internal: ` and the reason.
pub fn internal(reason: impl std::fmt::Display) -> PyErr {
    PyRuntimeError::new_err(format!("internal: {reason}"))
}
