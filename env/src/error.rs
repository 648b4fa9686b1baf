//! Errors of configuration and stepping. Every variant names the offending field or value.

use thiserror::Error;

/// A configuration (parameters, scenario, environment) that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConfigError {
    /// A field has a value outside its valid range (negative mass, dt ≤ 0, NaN, ...).
    #[error("invalid value for `{field}`: {reason}")]
    Invalid { field: String, reason: String },
    /// A name (scenario, backend, mode, parameter) that is not known.
    #[error("unknown {kind} `{name}` (expected one of: {expected})")]
    Unknown {
        kind: &'static str,
        name: String,
        expected: String,
    },
    /// A scenario or preset file that could not be read or parsed.
    #[error("cannot read `{path}`: {reason}")]
    File { path: String, reason: String },
}

impl ConfigError {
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

/// A step that cannot be taken.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StepError {
    #[error("action has {got} components, expected {expected}")]
    ActionShape { expected: usize, got: usize },
    #[error("action component {index} is not finite ({value})")]
    NonFiniteAction { index: usize, value: f64 },
    #[error("step() called before reset()")]
    NotReset,
    #[error("step() called after the episode ended ({reason}); call reset()")]
    EpisodeOver { reason: String },
}

/// Checks that `value` is finite and strictly positive.
pub fn positive(field: &str, value: f64) -> Result<(), ConfigError> {
    if !value.is_finite() {
        return Err(ConfigError::invalid(
            field,
            format!("must be finite, got {value}"),
        ));
    }
    if value <= 0.0 {
        return Err(ConfigError::invalid(
            field,
            format!("must be > 0, got {value}"),
        ));
    }
    Ok(())
}

/// Checks that `value` is finite and not negative.
pub fn non_negative(field: &str, value: f64) -> Result<(), ConfigError> {
    if !value.is_finite() {
        return Err(ConfigError::invalid(
            field,
            format!("must be finite, got {value}"),
        ));
    }
    if value < 0.0 {
        return Err(ConfigError::invalid(
            field,
            format!("must be >= 0, got {value}"),
        ));
    }
    Ok(())
}

/// Checks that `value` is finite.
pub fn finite(field: &str, value: f64) -> Result<(), ConfigError> {
    if !value.is_finite() {
        return Err(ConfigError::invalid(
            field,
            format!("must be finite, got {value}"),
        ));
    }
    Ok(())
}
