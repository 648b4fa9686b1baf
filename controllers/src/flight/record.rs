//! What a flown flight keeps: the physics-rate [`Signals`] every metric is computed from,
//! optional full [`Sample`]s ([`Record`]), and the [`Flight`] that holds them with why it
//! stopped.

use quadsmc_env::{ActuatorMode, Measurement, RefPoint, Wrench};
use serde::{Deserialize, Serialize};

use super::metrics::{FlightMetrics, MetricOptions};
use super::stop::StopReason;

/// How much of the flight is kept beyond the signals the metrics need.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", content = "every", rename_all = "snake_case")]
pub enum Record {
    /// Only [`Signals`] (errors and applied controls at the physics rate): the cheap mode.
    #[default]
    Off,
    /// A full [`Sample`] every `n` physics steps (1 = every step).
    Every(usize),
}

/// The signals every flight keeps at the physics rate (struct of arrays).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Signals {
    /// Physics step, s.
    pub dt: f64,
    /// `e_i(t_k)` per channel `[φ, θ, ψ, x, y, z]`, true state: `φ − φd`, `θ − θd` against the
    /// commanded set-points, `ψ − ψd`, `x − xd`, ... against the reference.
    pub errors: [Vec<f64>; 6],
    /// The wrench `[U1..U4]` the actuators applied over `[t_k, t_k+1)`.
    pub wrench: [Vec<f64>; 4],
    /// The rotor speeds behind it, rad/s.
    pub rotor_speeds: [Vec<f64>; 4],
}

impl Signals {
    pub(crate) fn with_capacity(n: usize, dt: f64) -> Self {
        let v = || Vec::with_capacity(n);
        Self {
            dt,
            errors: std::array::from_fn(|_| v()),
            wrench: std::array::from_fn(|_| v()),
            rotor_speeds: std::array::from_fn(|_| v()),
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.errors[0].len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Sample times `t_k = k·dt`.
    pub fn time(&self) -> Vec<f64> {
        (0..self.len()).map(|k| k as f64 * self.dt).collect()
    }
}

/// Everything about one instant of a recorded flight.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Time, s.
    pub time: f64,
    /// The true state (continuous yaw).
    pub truth: Measurement,
    /// What the controller saw at its last control instant.
    pub measurement: Measurement,
    /// The reference.
    pub reference: RefPoint,
    /// Commanded `[φd, θd, ψd]`.
    pub setpoint: [f64; 3],
    /// The wrench the controller asked for.
    pub commanded: Wrench,
    /// The wrench and rotor speeds the actuators applied.
    pub wrench: Wrench,
    /// The rotor speeds, rad/s.
    pub rotor_speeds: [f64; 4],
    /// Tracking errors `[φ, θ, ψ, x, y, z]` as in [`Signals::errors`] (rad, m).
    pub errors: [f64; 6],
}

/// A flown flight.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Flight {
    /// The controller's display name.
    pub controller: String,
    /// The scenario's name.
    pub scenario: String,
    /// The backend's name.
    pub backend: String,
    /// The actuator mode.
    pub actuator: ActuatorMode,
    /// Planned length, s.
    pub duration: f64,
    /// Physics steps flown.
    pub steps: usize,
    /// Why it stopped early, if it did.
    pub stop: Option<StopReason>,
    /// Errors, wrench and rotor speeds at the physics rate.
    pub signals: Signals,
    /// Full samples (empty with [`Record::Off`]).
    pub samples: Vec<Sample>,
}

impl Flight {
    /// Whether the flight ran its whole length.
    pub fn completed(&self) -> bool {
        self.stop.is_none()
    }

    /// Seconds flown.
    pub fn time_flown(&self) -> f64 {
        self.steps as f64 * self.signals.dt
    }

    /// Metrics of the flown part. A flight stopped before its first step has none: its costs
    /// and channel integrals are NaN (not the 0 of an empty integral, which would read as a
    /// perfect flight).
    pub fn metrics(&self, opts: &MetricOptions) -> FlightMetrics {
        let s = &self.signals;
        let mut m = FlightMetrics::compute(&s.errors, &s.wrench, &s.rotor_speeds, s.dt, opts);
        if self.steps == 0 {
            m.cf1 = f64::NAN;
            m.cf2 = f64::NAN;
            for c in &mut m.channels {
                c.ise = f64::NAN;
                c.mse = f64::NAN;
                c.iae = f64::NAN;
            }
        }
        m
    }
}
