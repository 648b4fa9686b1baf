//! The force model (docs/PAPER.md §1, docs/AERODYNAMICS.md), shared by both plant backends.
//!
//! Everything here is evaluated from the state at the start of a physics step and held over it.
//! Gravity and the rigid-body gyroscopic term `−Ω × JΩ` are not included: rapier applies them
//! itself, and the analytic integrator adds them in its own derivative.

use crate::actuator::ActuatorOutput;
use crate::aero::Aerodynamics;
use crate::math::DVec3;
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
    /// The wind, inertial frame, m/s: the drag acts on the airspeed `ξ' − wind`.
    pub wind: [f64; 3],
    /// The aerodynamic model and coefficients (the paper's by default).
    pub aero: Aerodynamics,
}

/// External loads from the model: inertial force and body torque.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Loads {
    /// Inertial frame, N: thrust `R [0,0,k_g U1]`, drag `−Kft ⊙ v_a`, disturbance `m d`, and
    /// with the full aerodynamics `R F_aero(Rᵀ v_a)` (`v_a = ξ' − w`, `k_g` the ground effect).
    pub force: DVec3,
    /// Body frame, N·m: `[k_g l U2, k_g l U3, U4] − Kfa ⊙ Ω|Ω| − Jr Ω_r [Ω2, −Ω1, 0] + J d`, and
    /// with the full aerodynamics the rotor drag's moment.
    pub torque: DVec3,
}

/// The loads on a vehicle with `params` in `state` under `input`.
#[inline]
pub fn loads(params: &QuadParams, state: &QuadState, input: &PlantInput) -> Loads {
    let u = input.actuator.wrench;
    let d = input.disturbance;
    let aero = &input.aero;
    // The ground effect scales every rotor's thrust alike (the tilt's height differences
    // between rotors are left out), so U1..U3 scale and the reaction torque U4 does not.
    let k = aero.ground_effect_factor(state.position.z);
    let airspeed = state.velocity - DVec3::from_array(input.wind);
    let thrust = state.attitude * DVec3::new(0.0, 0.0, k * u[0]);
    let drag = -params.translational_drag() * airspeed;
    let disturbance_force = params.m * DVec3::new(d[3], d[4], d[5]);

    let w = state.body_rates;
    let moments = DVec3::new(k * params.l * u[1], k * params.l * u[2], u[3]);
    // Sign-correct aerodynamic friction Kfa Ω|Ω| (docs/PAPER.md §1, choice).
    let friction = params.aero_friction() * w * w.abs();
    let omega_r = params.rotors.net_rotor_speed(input.actuator.rotor_speeds);
    let rotor_gyro = params.jr * omega_r * DVec3::new(w.y, -w.x, 0.0);
    let disturbance_torque = params.inertia() * DVec3::new(d[0], d[1], d[2]);

    let mut force = thrust + drag + disturbance_force;
    let mut torque = moments - friction - rotor_gyro + disturbance_torque;
    if aero.model == crate::aero::AeroModel::Full {
        let body_air = state.attitude.inverse() * airspeed;
        let (f, m) = aero.body_loads(
            body_air.to_array(),
            w.to_array(),
            input.actuator.rotor_speeds,
            params.rotors.hubs(params.l),
        );
        force += state.attitude * DVec3::from_array(f);
        torque += DVec3::from_array(m);
    }
    Loads { force, torque }
}
