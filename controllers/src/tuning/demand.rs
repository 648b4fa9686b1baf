//! What a gain set asks of the actuators: rotor speeds over a flight, against the rotors' limit.

use serde::{Deserialize, Serialize};

use super::{TuningError, TuningProblem};
use crate::flight::runner::Flight;
use crate::sliding_mode::presets::SmcGains;

/// The rotor speeds a flight asked for. With ideal actuation (`wrench` mode) these are the
/// speeds the mixer would need for the applied wrench, unclamped; with `rotor_speeds` mode they
/// are the speeds applied (clamped to `[0, ω_max]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActuatorDemand {
    /// Largest rotor speed over the flight and the four rotors, rad/s.
    pub rotor_peak: f64,
    /// RMS speed of each rotor over the flight, rad/s.
    pub rotor_rms: [f64; 4],
    /// The rotors' upper speed ω_max of the problem's actuator model, rad/s.
    pub omega_max: f64,
    /// Share of the physics steps in which at least one rotor is at or above ω_max (in
    /// `wrench` mode: would have to be, i.e. real rotors would saturate), in `[0, 1]`.
    pub saturation_share: f64,
    /// Seconds of flight these figures cover.
    pub duration: f64,
}

impl ActuatorDemand {
    /// The figures of a flown flight, against the upper rotor speed `omega_max` (rad/s).
    pub fn of_flight(flight: &Flight, omega_max: f64) -> Self {
        let w = &flight.signals.rotor_speeds;
        let n = w[0].len();
        let rms = |v: &Vec<f64>| {
            if v.is_empty() {
                0.0
            } else {
                (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
            }
        };
        // A rotor clamped to ω_max reads exactly ω_max: count it as saturated.
        let limit = omega_max * (1.0 - 1e-9);
        let saturated = (0..n).filter(|&k| w.iter().any(|r| r[k] >= limit)).count();
        Self {
            rotor_peak: w
                .iter()
                .flat_map(|r| r.iter())
                .fold(0.0, |a: f64, x| a.max(x.abs())),
            rotor_rms: std::array::from_fn(|i| rms(&w[i])),
            omega_max,
            saturation_share: if n == 0 {
                0.0
            } else {
                saturated as f64 / n as f64
            },
            duration: flight.time_flown(),
        }
    }

    /// Flies `gains` on every scenario of `problem` (its vehicle and actuator model) and
    /// measures them over the whole set ([`ActuatorDemand::combine`]).
    pub fn of_gains(problem: &TuningProblem, gains: &SmcGains) -> Result<Self, TuningError> {
        let each = Self::per_scenario(problem, gains)?;
        Ok(Self::combine(each.iter().map(|(_, d)| d)))
    }

    /// The figures of each scenario of `problem`'s set, by scenario name.
    pub fn per_scenario(
        problem: &TuningProblem,
        gains: &SmcGains,
    ) -> Result<Vec<(String, Self)>, TuningError> {
        let omega_max = problem.sim.actuator.omega_max;
        problem
            .scenarios()
            .map(|s| {
                let flight = problem.job_on(s, gains).fly()?;
                Ok((s.name.clone(), Self::of_flight(&flight, omega_max)))
            })
            .collect()
    }

    /// The figures of several flights taken together: the largest peak, RMS and saturation
    /// share over all their steps (weighted by the time each covers). One flight: itself.
    pub fn combine<'a>(parts: impl IntoIterator<Item = &'a Self>) -> Self {
        let parts: Vec<&Self> = parts.into_iter().collect();
        if let [one] = parts.as_slice() {
            return **one;
        }
        let duration: f64 = parts.iter().map(|d| d.duration).sum();
        let weight = |d: &Self| {
            if duration > 0.0 {
                d.duration / duration
            } else {
                0.0
            }
        };
        Self {
            rotor_peak: parts.iter().fold(0.0, |a: f64, d| a.max(d.rotor_peak)),
            rotor_rms: std::array::from_fn(|i| {
                parts
                    .iter()
                    .map(|d| weight(d) * d.rotor_rms[i] * d.rotor_rms[i])
                    .sum::<f64>()
                    .sqrt()
            }),
            omega_max: parts.first().map_or(0.0, |d| d.omega_max),
            saturation_share: parts.iter().map(|d| weight(d) * d.saturation_share).sum(),
            duration,
        }
    }
}
