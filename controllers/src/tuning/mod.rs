//! PSO gain tuning (the paper's Section 5), parallel and reproducible.
//!
//! * [`pso`]: the optimiser, generic over the cost ([`minimize`], [`minimize_batch`]).

pub mod pso;

pub use pso::{
    minimize, minimize_batch, Boundary, IterationRecord, Observer, OnIteration, Progress,
    PsoConfig, PsoResult,
};

use thiserror::Error;

/// Why a tuning run could not be set up or carried out. Every variant names what is wrong.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TuningError {
    /// A setting outside its valid range.
    #[error("invalid value for `{field}`: {reason}")]
    Invalid { field: String, reason: String },
    /// A batch cost function returned the wrong number of costs.
    #[error("the cost function returned {got} costs, expected {expected} (one per particle)")]
    CostCount { expected: usize, got: usize },
}

impl TuningError {
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.into(),
            reason: reason.into(),
        }
    }
}
