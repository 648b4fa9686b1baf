//! Rust errors and panics as Python exceptions.
//!
//! * [`ConfigError`] and [`StepError`] become `ValueError` (their messages name the field, the
//!   value or the call that was wrong).
//! * A panic inside the core is a bug; [`guard`] turns it into a `RuntimeError` instead of letting
//!   pyo3's `PanicException` (a `BaseException`) escape.

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::PyErr;
use quadsmc_env::{ConfigError, FieldError, StepError};

pub fn config_error(e: ConfigError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

pub fn step_error(e: StepError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// `ValueError("invalid `field`: reason")`.
pub fn invalid(field: &str, reason: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(FieldError::new(field, reason.to_string()).to_string())
}

/// The message of a panic payload.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// Runs `f`, turning a panic into `Err(message)`.
pub fn catch<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| panic_message(&*p))
}

/// The `RuntimeError` of a caught panic in `what`.
pub fn panic_error(what: &str, message: &str) -> PyErr {
    PyRuntimeError::new_err(format!(
        "internal error in {what}: {message} (a bug in quadsmc; the environment must be reset)"
    ))
}

/// Runs `f`, turning a panic into a `RuntimeError` that names `what`.
pub fn guard<T>(what: &str, f: impl FnOnce() -> Result<T, PyErr>) -> Result<T, PyErr> {
    catch(f).unwrap_or_else(|m| Err(panic_error(what, &m)))
}
