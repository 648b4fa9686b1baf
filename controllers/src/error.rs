//! Errors of controller configuration. Every variant names the offending field or value.

use quadsmc_env::ConfigError;
use thiserror::Error;

/// A controller, gain set or flight that cannot be built as asked.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ControlError {
    /// A field has a value outside its valid range (negative λ, NaN gain, ε ∉ (0, 1), ...).
    #[error("invalid value for `{field}`: {reason}")]
    Invalid { field: String, reason: String },
    /// A name (reaching law, controller, boundary form) that is not known.
    #[error("unknown {kind} `{name}` (expected one of: {expected})")]
    Unknown {
        kind: &'static str,
        name: String,
        expected: String,
    },
    /// A flat parameter vector of the wrong length.
    #[error("{what} needs {expected} values, got {got}")]
    Length {
        what: String,
        expected: usize,
        got: usize,
    },
    /// A preset or result file that could not be read, parsed or written.
    #[error("cannot use `{path}`: {reason}")]
    File { path: String, reason: String },
    /// The simulator refused its configuration.
    #[error(transparent)]
    Env(#[from] ConfigError),
}

impl ControlError {
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.into(),
            reason: reason.into(),
        }
    }

    pub fn unknown(kind: &'static str, name: impl Into<String>, expected: &[&str]) -> Self {
        Self::Unknown {
            kind,
            name: name.into(),
            expected: expected.join(", "),
        }
    }
}

impl ControlError {
    /// A field check of the env crate, as this crate's own `Invalid` error.
    fn from_check(result: Result<(), ConfigError>) -> Result<(), ControlError> {
        result.map_err(|e| match e {
            ConfigError::Invalid { field, reason } => ControlError::Invalid { field, reason },
            other => ControlError::Env(other),
        })
    }
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(field: &str, value: f64) -> Result<(), ControlError> {
    ControlError::from_check(quadsmc_env::error::positive(field, value))
}

/// Checks that `value` is finite and not negative.
pub(crate) fn non_negative(field: &str, value: f64) -> Result<(), ControlError> {
    ControlError::from_check(quadsmc_env::error::non_negative(field, value))
}
