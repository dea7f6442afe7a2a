//! Errors across the FFI boundary: cadent errors as Python exceptions with
//! the CLI's message, and no panic reaching Python.

use cadent::{EnvError, Error};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Mutex, MutexGuard};

/// A cadent error as a Python exception with the CLI's message, after
/// `prefix`: `ValueError` for what the caller supplied (configuration,
/// overrides, actions), `RuntimeError` for the rest.
pub fn py_err_in(prefix: &str, e: Error) -> PyErr {
    let bad_input = e.is_input()
        || matches!(
            e,
            Error::Env(EnvError::InvalidAction { .. } | EnvError::InvalidContinuousAction(_))
        );
    let msg = format!("{prefix}{e}");
    if bad_input {
        PyValueError::new_err(msg)
    } else {
        PyRuntimeError::new_err(msg)
    }
}

pub fn py_err(e: Error) -> PyErr {
    py_err_in("", e)
}

pub fn env_err(e: EnvError) -> PyErr {
    py_err(Error::Env(e))
}

/// The error of sub-environment `i` of a vector env.
pub fn sub_err((i, e): (usize, Error)) -> PyErr {
    py_err_in(&format!("sub-environment {i}: "), e)
}

/// A `ValueError` naming the argument `arg`.
pub fn arg_err(arg: &str, msg: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{arg}: {msg}"))
}

/// Runs `f`, turning a panic into a `RuntimeError` with the panic's message.
pub fn guard<T>(what: &str, f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(PyRuntimeError::new_err(format!(
                "internal error in {what} (a bug in cadent; please report it): {msg}"
            )))
        }
    }
}

/// The lock of an object, or an error if a panic poisoned it.
pub fn lock<T>(m: &Mutex<T>) -> PyResult<MutexGuard<'_, T>> {
    m.lock().map_err(|_| {
        PyRuntimeError::new_err("this object is unusable after an internal error; create a new one")
    })
}
