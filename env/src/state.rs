//! The vehicle's state: the truth a plant integrates, and the measurement a controller sees.

use serde::{Deserialize, Serialize};

use crate::math::{euler_rates, euler_zyx, wrap_angle, DQuat, DVec3};

/// Rigid-body state in the inertial frame (z up): position and velocity of the centre of mass,
/// attitude (body → inertial) and body rates `Ω = [p, q, r]` in the body frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadState {
    /// Position of the centre of mass, m.
    pub position: DVec3,
    /// Velocity of the centre of mass, m/s.
    pub velocity: DVec3,
    /// Attitude, body → inertial.
    pub attitude: DQuat,
    /// Body rates `Ω = [p, q, r]` in the body frame, rad/s.
    pub body_rates: DVec3,
}

impl Default for QuadState {
    fn default() -> Self {
        Self::at_rest(DVec3::ZERO)
    }
}

impl QuadState {
    /// Level and at rest at `position`.
    pub fn at_rest(position: DVec3) -> Self {
        Self {
            position,
            velocity: DVec3::ZERO,
            attitude: DQuat::IDENTITY,
            body_rates: DVec3::ZERO,
        }
    }

    /// Whether every component is finite (not diverged).
    pub fn is_finite(&self) -> bool {
        self.position.is_finite()
            && self.velocity.is_finite()
            && self.attitude.is_finite()
            && self.body_rates.is_finite()
    }

    /// Angle between body z and inertial z, rad.
    pub fn tilt(&self) -> f64 {
        (self.attitude * DVec3::Z).z.clamp(-1.0, 1.0).acos()
    }
}

/// Carries a continuous yaw across the (−π, π] cut of the ZYX extraction (docs/PAPER.md §1): each
/// update adds the wrapped increment, so ψ can run to 5 or 10 rad like the paper's set-points.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct YawUnwrapper {
    yaw: f64,
}

impl YawUnwrapper {
    /// Starts at the continuous yaw `initial_yaw`, rad.
    pub fn new(initial_yaw: f64) -> Self {
        Self { yaw: initial_yaw }
    }

    /// Feeds the wrapped yaw of the current attitude; returns the continuous yaw.
    pub fn update(&mut self, wrapped: f64) -> f64 {
        self.yaw += wrap_angle(wrapped - self.yaw);
        self.yaw
    }

    /// The continuous yaw, rad.
    pub fn yaw(&self) -> f64 {
        self.yaw
    }
}

/// The state in the paper's coordinates, as a controller or agent sees it (possibly noisy):
/// `X = [φ, θ, ψ, x, y, z]` with continuous ψ, and the derivatives.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Measurement {
    /// Time, s.
    pub time: f64,
    /// Position `[x, y, z]`, m.
    pub position: [f64; 3],
    /// Velocity `[x', y', z']`, m/s.
    pub velocity: [f64; 3],
    /// `[φ, θ, ψ]`, rad, ψ continuous.
    pub euler: [f64; 3],
    /// `[φ', θ', ψ']`, rad/s.
    pub euler_rates: [f64; 3],
    /// Body rates `Ω`, rad/s.
    pub body_rates: [f64; 3],
}

impl Measurement {
    /// The measurement of `state` with continuous yaw `yaw`, noise-free.
    pub fn from_state(time: f64, state: &QuadState, yaw: f64) -> Self {
        let mut euler = euler_zyx(state.attitude);
        euler[2] = yaw;
        Self {
            time,
            position: state.position.to_array(),
            velocity: state.velocity.to_array(),
            euler,
            euler_rates: euler_rates(euler, state.body_rates),
            body_rates: state.body_rates.to_array(),
        }
    }

    /// `X = [φ, θ, ψ, x, y, z]` (the paper's output ordering).
    pub fn outputs(&self) -> [f64; 6] {
        let [p, t, y] = self.euler;
        let [x, yy, z] = self.position;
        [p, t, y, x, yy, z]
    }

    /// `X' = [φ', θ', ψ', x', y', z']`.
    pub fn output_rates(&self) -> [f64; 6] {
        let [p, t, y] = self.euler_rates;
        let [x, yy, z] = self.velocity;
        [p, t, y, x, yy, z]
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.position
            .iter()
            .chain(&self.velocity)
            .chain(&self.euler)
            .chain(&self.euler_rates)
            .chain(&self.body_rates)
            .all(|v| v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::quat_from_euler_zyx;

    #[test]
    fn unwrapper_follows_a_spin() {
        let mut u = YawUnwrapper::new(0.0);
        let mut yaw = 0.0;
        for k in 1..=1000 {
            let truth = k as f64 * 0.01;
            yaw = u.update(wrap_angle(truth));
        }
        assert!((yaw - 10.0).abs() < 1e-9);
    }

    #[test]
    fn measurement_uses_continuous_yaw() {
        let s = QuadState {
            attitude: quat_from_euler_zyx(0.0, 0.0, 5.0 - std::f64::consts::TAU),
            ..Default::default()
        };
        let m = Measurement::from_state(0.0, &s, 5.0);
        assert_eq!(m.euler[2], 5.0);
        assert!(m.euler[0].abs() < 1e-12);
    }
}
