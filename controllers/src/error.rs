//! Errors of controller configuration. Every variant names the offending field or value.

use quadsmc_env::error::UnknownName;
use quadsmc_env::{ConfigError, FieldError};
use thiserror::Error;

// The env crate's field checks: they return a `FieldError`, which `?` turns into a
// `ControlError`.
pub(crate) use quadsmc_env::error::{non_negative, positive};

/// A controller, gain set or flight that cannot be built as asked.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ControlError {
    /// A field has a value outside its valid range (negative λ, NaN gain, ε ∉ (0, 1), ...).
    #[error(transparent)]
    Invalid(#[from] FieldError),
    /// A name (reaching law, controller, boundary form) that is not known.
    #[error(transparent)]
    Unknown(#[from] UnknownName),
    /// A flat parameter vector of the wrong length.
    #[error("{what} needs {expected} values, got {got}")]
    Length {
        /// What the vector is for.
        what: String,
        /// Values it needs.
        expected: usize,
        /// Values it had.
        got: usize,
    },
    /// A preset or result file that could not be read, parsed or written.
    #[error("cannot use `{path}`: {reason}")]
    File {
        /// The file's path.
        path: String,
        /// Why it could not be used.
        reason: String,
    },
    /// The call was cancelled ([`quadsmc_env::Cancel`]) before it finished.
    #[error("interrupted")]
    Interrupted,
    /// The simulator refused its configuration.
    #[error(transparent)]
    Env(#[from] ConfigError),
}

impl ControlError {
    /// A [`FieldError`]: `field` is wrong for `reason`.
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid(FieldError::new(field, reason))
    }

    /// An unknown `name` of a `kind` whose accepted names are `expected`.
    pub fn unknown(kind: &'static str, name: impl Into<String>, expected: &[&str]) -> Self {
        Self::Unknown(UnknownName::new(kind, name, expected))
    }
}
