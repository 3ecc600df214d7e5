//! The exceptions: the CLI's three kinds of failure as Python exceptions with the CLI's messages.
//!
//! | CLI exit | Python                                   |
//! |----------|------------------------------------------|
//! | 2        | `shareguard.InputError` (a `ValueError`) |
//! | 3        | `shareguard.LogRejected` (an `InputError`: fly that log again) |
//! | 1        | `RuntimeError` (numerics), `OSError` (files) |

use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    shareguard,
    InputError,
    PyValueError,
    "Bad input: a value, array, file or setting that the message names, with what would fix it."
);
pyo3::create_exception!(
    shareguard,
    LogRejected,
    InputError,
    "A flight log that cannot be used (cut short, saturated, not linear, …): fly that experiment again."
);

pub fn register(module: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = module.py();
    module.add("InputError", py.get_type::<InputError>())?;
    module.add("LogRejected", py.get_type::<LogRejected>())?;
    Ok(())
}

pub fn input(message: impl Into<String>) -> PyErr {
    InputError::new_err(message.into())
}

pub fn log_rejected(message: impl Into<String>) -> PyErr {
    LogRejected::new_err(message.into())
}

pub fn runtime(message: impl Into<String>) -> PyErr {
    PyRuntimeError::new_err(message.into())
}

pub fn io(message: impl Into<String>) -> PyErr {
    PyOSError::new_err(message.into())
}
