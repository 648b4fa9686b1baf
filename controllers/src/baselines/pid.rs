//! Baseline 1: a cascaded PID position/attitude controller.

use quadsmc_env::{Measurement, QuadParams, RefPoint};
use serde::{Deserialize, Serialize};

use crate::cascade::allocation::{OutputMode, OutputStage};
use crate::cascade::setpoints::{attitude_setpoints, ThrustMode};
use crate::controller::{ControlOutput, Controller};
use crate::error::{non_negative, positive, ControlError};

/// Gains of [`PidController`], as accelerations per unit error so that they do not depend on the
/// vehicle: position in (m/s²)/m, attitude in (rad/s²)/rad; the controller multiplies by `m`
/// and `I/l`.
///
/// Defaults (documented choice, not tuned to any cost): critically damped position loops at
/// ωn = 2 rad/s (x, y) and 3 rad/s (z), attitude loops at ωn = 20 rad/s with ζ = 0.9 — ten times
/// faster, so the cascade separates — and yaw at ωn = 5 rad/s. The integrators are slow
/// (`Ki ≪ Kp·Kd`, the Hurwitz bound of `s³ + Kd s² + Kp s + Ki`) and clamped; they remove the
/// steady offsets of the disturbed and parameter-varied scenarios.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PidGains {
    /// `[x, y, z]`.
    pub position_kp: [f64; 3],
    /// Position integral gains `[x, y, z]`, 1/s³.
    pub position_ki: [f64; 3],
    /// Position derivative gains `[x, y, z]`, 1/s.
    pub position_kd: [f64; 3],
    /// Bound on each position integral, m·s.
    pub position_integral_limit: f64,
    /// The position integrals only run while `|e| ≤ zone`, m: they are for the steady offsets of
    /// disturbances and model errors, not for the 1–2 m set-point steps (which would wind them
    /// up and overshoot).
    pub position_integral_zone: f64,
    /// `[φ, θ, ψ]`.
    pub attitude_kp: [f64; 3],
    /// Attitude integral gains `[φ, θ, ψ]`, 1/s³.
    pub attitude_ki: [f64; 3],
    /// Attitude derivative gains `[φ, θ, ψ]`, 1/s.
    pub attitude_kd: [f64; 3],
    /// Bound on each attitude integral, rad·s.
    pub attitude_integral_limit: f64,
    /// Largest commanded roll/pitch, rad.
    pub tilt_limit: f64,
    /// How the thrust follows from the vertical force.
    pub thrust: ThrustMode,
}

impl Default for PidGains {
    fn default() -> Self {
        Self {
            position_kp: [4.0, 4.0, 9.0],
            position_ki: [0.5, 0.5, 2.0],
            position_kd: [4.0, 4.0, 6.0],
            position_integral_limit: 5.0,
            position_integral_zone: 0.5,
            attitude_kp: [400.0, 400.0, 25.0],
            attitude_ki: [0.0, 0.0, 0.0],
            attitude_kd: [36.0, 36.0, 10.0],
            attitude_integral_limit: 0.5,
            tilt_limit: 0.6,
            thrust: ThrustMode::TiltCompensated,
        }
    }
}

impl PidGains {
    /// Checks every gain and limit (fields named `pid.*`).
    pub fn validate(&self) -> Result<(), ControlError> {
        for i in 0..3 {
            for (name, v) in [
                ("position_kp", self.position_kp[i]),
                ("position_ki", self.position_ki[i]),
                ("position_kd", self.position_kd[i]),
                ("attitude_kp", self.attitude_kp[i]),
                ("attitude_ki", self.attitude_ki[i]),
                ("attitude_kd", self.attitude_kd[i]),
            ] {
                non_negative(&format!("pid.{name}[{i}]"), v)?;
            }
        }
        non_negative("pid.position_integral_limit", self.position_integral_limit)?;
        non_negative("pid.position_integral_zone", self.position_integral_zone)?;
        non_negative("pid.attitude_integral_limit", self.attitude_integral_limit)?;
        Ok(positive("pid.tilt_limit", self.tilt_limit)?)
    }
}

/// Cascaded PID: position PID → desired acceleration → force `[Ux, Uy, Uz]` → eq 27 set-points
/// with the measured yaw (clamped to the tilt limit) → attitude PID on the Euler angles →
/// `U2..U4`; thrust tilt-compensated by default.
///
/// ```
/// use quadsmc_controllers::{Controller, OutputMode, PidController, PidGains};
/// use quadsmc_env::{Measurement, QuadParams, RefPoint};
/// let p = QuadParams::default();
/// let mut pid = PidController::new(PidGains::default(), &p, OutputMode::Wrench).unwrap();
/// let out = pid.control(&Measurement::default(), &RefPoint::default(), 1e-3);
/// assert!((out.wrench[0] - p.m * p.g).abs() < 1e-9);
/// ```
#[derive(Clone, Debug)]
pub struct PidController {
    gains: PidGains,
    m: f64,
    g: f64,
    /// `[Ix/l, Iy/l, Iz]`: angular acceleration → `U2, U3, U4`.
    torque_scale: [f64; 3],
    position_integral: [f64; 3],
    attitude_integral: [f64; 3],
    output: OutputStage,
}

impl PidController {
    /// The controller for a vehicle with nominal parameters `params`, handing `output` to the actuators.
    pub fn new(
        gains: PidGains,
        params: &QuadParams,
        output: OutputMode,
    ) -> Result<Self, ControlError> {
        gains.validate()?;
        params.validate()?;
        output.validate()?;
        Ok(Self {
            gains,
            m: params.m,
            g: params.g,
            torque_scale: [params.ix / params.l, params.iy / params.l, params.iz],
            position_integral: [0.0; 3],
            attitude_integral: [0.0; 3],
            output: OutputStage::new(params, output),
        })
    }

    /// The gains.
    pub fn gains(&self) -> &PidGains {
        &self.gains
    }
}

fn integrate(state: &mut f64, e: f64, dt: f64, limit: f64) -> f64 {
    *state = (*state + e * dt).clamp(-limit, limit);
    *state
}

impl Controller for PidController {
    fn name(&self) -> &str {
        "PID"
    }

    fn reset(&mut self) {
        self.position_integral = [0.0; 3];
        self.attitude_integral = [0.0; 3];
    }

    fn control(&mut self, m: &Measurement, r: &RefPoint, dt: f64) -> ControlOutput {
        let g = &self.gains;
        let mut force = [0.0; 3];
        for (i, f) in force.iter_mut().enumerate() {
            let e = m.position[i] - r.position[i];
            let de = m.velocity[i] - r.velocity[i];
            let de_int = if e.abs() <= g.position_integral_zone {
                e
            } else {
                0.0
            };
            let ie = integrate(
                &mut self.position_integral[i],
                de_int,
                dt,
                g.position_integral_limit,
            );
            let acc = r.acceleration[i]
                - g.position_kp[i] * e
                - g.position_kd[i] * de
                - g.position_ki[i] * ie;
            *f = self.m * acc;
        }
        force[2] += self.m * self.g;
        let psi_d = r.yaw[0];
        // Eq 27 with the measured yaw: the tilt points the thrust where the position loops ask
        // even while a large yaw step is still turning (slow under rotor limits).
        let [phi_d, theta_d] =
            attitude_setpoints(force, m.euler[2]).map(|a| a.clamp(-g.tilt_limit, g.tilt_limit));

        let target = [phi_d, theta_d, psi_d];
        let target_rate = [0.0, 0.0, r.yaw[1]];
        let feedforward = [0.0, 0.0, r.yaw[2]];
        let mut torque = [0.0; 3];
        for i in 0..3 {
            let e = m.euler[i] - target[i];
            let de = m.euler_rates[i] - target_rate[i];
            let ie = integrate(
                &mut self.attitude_integral[i],
                e,
                dt,
                g.attitude_integral_limit,
            );
            let acc = feedforward[i]
                - g.attitude_kp[i] * e
                - g.attitude_kd[i] * de
                - g.attitude_ki[i] * ie;
            torque[i] = self.torque_scale[i] * acc;
        }
        let u1 = match g.thrust {
            ThrustMode::Vertical => force[2],
            ThrustMode::TiltCompensated => {
                force[2] / (m.euler[0].cos() * m.euler[1].cos()).max(0.2)
            }
        };
        let wrench = [u1, torque[0], torque[1], torque[2]];
        ControlOutput {
            command: self.output.command(wrench),
            setpoint: target,
            wrench,
        }
    }

    fn boxed_clone(&self) -> Box<dyn Controller> {
        Box::new(self.clone())
    }
}
