//! When a flight is given up before its end: the bounds ([`StopConditions`]) and what passed
//! them ([`StopReason`]). A bound stands for "this flight has left the regime the paper's
//! controllers and metrics describe" (tilted past the horizon, an error of metres, a body rate
//! no airframe survives), so that a tuner or a reproduction does not spend time scoring it.

use serde::{Deserialize, Serialize};

use crate::error::ControlError;

/// When to give up on a flight early. Non-finite states always stop it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StopConditions {
    /// Largest `|e_i|` per channel `[φ, θ, ψ, x, y, z]` (rad, m).
    pub max_abs_error: Option<[f64; 6]>,
    /// Largest tilt of the body z axis from vertical, rad.
    pub max_tilt: Option<f64>,
    /// Largest downward speed at ground contact, m/s.
    pub max_impact_speed: Option<f64>,
    /// Largest body rate `|Ω|`, rad/s. A flight past [`RUNAWAY_BODY_RATE`] has left physics
    /// behind (its rates grow without bound until the integrator overflows), so a flight
    /// without this bound that "completes" may have run away on the way.
    pub max_body_rate: Option<f64>,
}

/// A body rate no flight that stays physical reaches, rad/s (about 95 000 rpm of the whole
/// airframe): the converged flights of the reproduction peak at 250–600 rad/s, the runaways of
/// the literal cascade pass 10³ rad/s within 0.1 s of losing the attitude and 10⁶⁰ soon after.
pub const RUNAWAY_BODY_RATE: f64 = 1e4;

impl StopConditions {
    /// Checks that every bound is a number > 0 (a negative or NaN bound would stop every
    /// flight at its first step; +∞ is allowed and means no bound).
    pub fn validate(&self) -> Result<(), ControlError> {
        let bound = |field: &str, v: f64| {
            if v > 0.0 {
                Ok(())
            } else {
                Err(ControlError::invalid(
                    field,
                    format!("must be > 0, got {v}"),
                ))
            }
        };
        if let Some(b) = &self.max_abs_error {
            for (i, v) in b.iter().enumerate() {
                bound(&format!("stop.max_abs_error[{i}]"), *v)?;
            }
        }
        for (field, v) in [
            ("stop.max_tilt", self.max_tilt),
            ("stop.max_impact_speed", self.max_impact_speed),
            ("stop.max_body_rate", self.max_body_rate),
        ] {
            if let Some(v) = v {
                bound(field, v)?;
            }
        }
        Ok(())
    }

    /// None but non-finite: the paper flies without limits.
    pub fn none() -> Self {
        Self::default()
    }

    /// Bounds for tuning: 10 m and π rad of error in any channel (ψ: 4π), tilt past 90°, a
    /// touchdown faster than 3 m/s.
    pub fn divergence() -> Self {
        use std::f64::consts::PI;
        Self {
            max_abs_error: Some([PI, PI, 4.0 * PI, 10.0, 10.0, 10.0]),
            max_tilt: Some(PI / 2.0),
            max_impact_speed: Some(3.0),
            max_body_rate: None,
        }
    }

    /// Only a runaway stops the flight: a non-finite state or a body rate past
    /// [`RUNAWAY_BODY_RATE`]. For flying past the tuner's bounds without counting a flight whose
    /// state ran off to 10⁶⁰ rad/s as completed.
    pub fn runaway() -> Self {
        Self {
            max_body_rate: Some(RUNAWAY_BODY_RATE),
            ..Self::none()
        }
    }
}

/// Why a flight stopped before its end.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum StopReason {
    /// The state (or the controller's command) stopped being finite.
    NonFinite,
    /// `|e|` of `channel` (a name of [`CHANNELS`](crate::sliding_mode::model::CHANNELS)) passed its bound.
    ErrorBound {
        /// The channel's name.
        channel: String,
        /// Its `|e|` then (rad or m).
        value: f64,
    },
    /// The vehicle tilted past the bound, rad.
    Tilt {
        /// The tilt, rad.
        tilt: f64,
    },
    /// It hit the ground faster than the bound, m/s.
    GroundImpact {
        /// The downward speed, m/s.
        speed: f64,
    },
    /// The body rate passed the bound ([`StopConditions::max_body_rate`]).
    BodyRate {
        /// `|Ω|` then, rad/s.
        rate: f64,
    },
}
