//! The paper's force model (docs/PAPER.md §1), shared by both plant backends.
//!
//! Everything here is evaluated from the state at the start of a physics step and held over it.
//! Gravity and the rigid-body gyroscopic term `−Ω × JΩ` are not included: rapier applies them
//! itself, and the analytic integrator adds them in its own derivative.

use crate::actuator::ActuatorOutput;
use crate::math::DVec3;
use crate::mixer::RotorMixer;
use crate::params::QuadParams;
use crate::state::QuadState;

/// What acts on the vehicle during one physics step besides gravity.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantInput {
    /// The actuators' wrench and the rotor speeds behind it.
    pub actuator: ActuatorOutput,
    /// Disturbance accelerations added to `X'' = [φ'', θ'', ψ'', x'', y'', z'']` (eq 28): applied
    /// as an inertial force `m d_xyz` and a body torque `J d_φθψ`.
    pub disturbance: [f64; 6],
}

/// External loads from the paper's model: inertial force and body torque.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Loads {
    /// Inertial frame, N: thrust `R [0,0,U1]`, drag `−Kft ⊙ ξ'`, disturbance `m d`.
    pub force: DVec3,
    /// Body frame, N·m: `[l U2, l U3, U4] − Kfa ⊙ Ω|Ω| − Jr Ω_r [Ω2, −Ω1, 0] + J d`.
    pub torque: DVec3,
}

/// The loads on a vehicle with `params` in `state` under `input`.
#[inline]
pub fn loads(params: &QuadParams, state: &QuadState, input: &PlantInput) -> Loads {
    let u = input.actuator.wrench;
    let d = input.disturbance;
    let thrust = state.attitude * DVec3::new(0.0, 0.0, u[0]);
    let drag = -params.translational_drag() * state.velocity;
    let disturbance_force = params.m * DVec3::new(d[3], d[4], d[5]);

    let w = state.body_rates;
    let moments = DVec3::new(params.l * u[1], params.l * u[2], u[3]);
    // Sign-correct aerodynamic friction Kfa Ω|Ω| (docs/PAPER.md §1, choice).
    let aero = params.aero_friction() * w * w.abs();
    let omega_r = RotorMixer::net_rotor_speed(input.actuator.rotor_speeds);
    let rotor_gyro = params.jr * omega_r * DVec3::new(w.y, -w.x, 0.0);
    let disturbance_torque = params.inertia() * DVec3::new(d[0], d[1], d[2]);

    Loads {
        force: thrust + drag + disturbance_force,
        torque: moments - aero - rotor_gyro + disturbance_torque,
    }
}
