//! Errors: the library's one-line messages as the Python exceptions that fit them.

use pyo3::exceptions::{PyMemoryError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use hermite::Error;

/// The library's one-line message as the Python exception that fits it.
pub fn py_err(e: Error) -> PyErr {
    let message = e.to_string();
    match e {
        Error::TooLarge { .. } => PyMemoryError::new_err(message),
        Error::Io { .. } => PyOSError::new_err(message),
        Error::NoAdapter(_) | Error::Gpu { .. } => PyRuntimeError::new_err(message),
        _ => PyValueError::new_err(message),
    }
}

/// A `ValueError` with `message`.
pub fn invalid(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}
