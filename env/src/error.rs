//! Errors of configuration and stepping. Every variant names the offending field or value.
//!
//! A field outside its valid range is a [`FieldError`] everywhere in the workspace: the env's
//! [`ConfigError`], the controllers' and the tuner's errors each wrap it in one variant, so the
//! checks below ([`positive`], [`non_negative`], [`finite`]) serve all three through `?`. An
//! unknown name is an [`UnknownName`] in the env's and the controllers' errors alike.

use thiserror::Error;

/// A field (of a configuration, scenario, gain set, ...) whose value is outside its valid range.
///
/// ```
/// use quadsmc_env::error::FieldError;
/// let e = FieldError::new("mass", "must be > 0, got -1");
/// assert_eq!(e.to_string(), "invalid value for `mass`: must be > 0, got -1");
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("invalid value for `{field}`: {reason}")]
pub struct FieldError {
    /// The field's name as the user wrote it (`termination.max_tilt`, `control_hz`, ...).
    pub field: String,
    /// What is wrong with its value.
    pub reason: String,
}

impl FieldError {
    /// The error of `field`, which is wrong for `reason`.
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

/// A name (of a scenario, backend, mode, controller, ...) that is not one of the known ones.
///
/// ```
/// use quadsmc_env::error::UnknownName;
/// let e = UnknownName::new("backend", "ode", &["rapier", "analytic"]);
/// assert_eq!(e.to_string(), "unknown backend `ode` (expected one of: rapier, analytic)");
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("unknown {kind} `{name}` (expected one of: {expected})")]
pub struct UnknownName {
    /// What was named (`backend`, `action mode`, ...).
    pub kind: &'static str,
    /// The name given.
    pub name: String,
    /// The accepted names, comma-separated.
    pub expected: String,
}

impl UnknownName {
    /// `name` is not a known `kind`; `expected` lists the known ones.
    pub fn new(kind: &'static str, name: impl Into<String>, expected: &[&str]) -> Self {
        Self {
            kind,
            name: name.into(),
            expected: expected.join(", "),
        }
    }
}

/// A configuration (parameters, scenario, environment) that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConfigError {
    /// A field has a value outside its valid range (negative mass, dt ≤ 0, NaN, ...).
    #[error(transparent)]
    Invalid(#[from] FieldError),
    /// A name (scenario, backend, mode, parameter) that is not known.
    #[error(transparent)]
    Unknown(#[from] UnknownName),
    /// A scenario or preset file that could not be read or parsed.
    #[error("cannot read `{path}`: {reason}")]
    File {
        /// The file's path.
        path: String,
        /// Why it could not be used.
        reason: String,
    },
}

impl ConfigError {
    /// A [`FieldError`]: `field` is wrong for `reason`.
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid(FieldError::new(field, reason))
    }

    /// An unknown `name` of a `kind` whose accepted names are `expected`.
    pub fn unknown(kind: &'static str, name: impl Into<String>, expected: &[&str]) -> Self {
        Self::Unknown(UnknownName::new(kind, name, expected))
    }
}

/// A step that cannot be taken.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StepError {
    /// The action does not have [`ACT_DIM`](crate::ACT_DIM) components.
    #[error("action has {got} components, expected {expected}")]
    ActionShape {
        /// Components an action needs.
        expected: usize,
        /// Components it had.
        got: usize,
    },
    /// An action component is NaN or infinite.
    #[error("action component {index} is not finite ({value})")]
    NonFiniteAction {
        /// The component's index.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// `step` before the first `reset`.
    #[error("step() called before reset()")]
    NotReset,
    /// A cancelled call stopped before every env had stepped ([`Cancel`](crate::Cancel)):
    /// reset before the next step.
    #[error("interrupted before every env had stepped; call reset()")]
    Interrupted,
    /// `step` after the episode ended (terminated or truncated).
    #[error("step() called after the episode ended ({reason}); call reset()")]
    EpisodeOver {
        /// The [`EndReason`](crate::EndReason)'s name.
        reason: String,
    },
    /// A vector env without autoreset stepped while one of its envs' episode had ended.
    #[error("env {index}'s episode ended ({reason}) and autoreset is disabled; reset it first")]
    EnvEnded {
        /// The env's row.
        index: usize,
        /// The [`EndReason`](crate::EndReason)'s name.
        reason: String,
    },
}

/// Checks that `value` is finite and strictly positive.
pub fn positive(field: &str, value: f64) -> Result<(), FieldError> {
    finite(field, value)?;
    if value <= 0.0 {
        return Err(FieldError::new(field, format!("must be > 0, got {value}")));
    }
    Ok(())
}

/// Checks that `value` is finite and not negative.
pub fn non_negative(field: &str, value: f64) -> Result<(), FieldError> {
    finite(field, value)?;
    if value < 0.0 {
        return Err(FieldError::new(field, format!("must be >= 0, got {value}")));
    }
    Ok(())
}

/// Checks that `value` is finite.
pub fn finite(field: &str, value: f64) -> Result<(), FieldError> {
    if !value.is_finite() {
        return Err(FieldError::new(
            field,
            format!("must be finite, got {value}"),
        ));
    }
    Ok(())
}
