//! The exact Newton–Euler equations, integrated with RK4 on (ξ, ξ', q, Ω).

use crate::dynamics::{loads, PlantInput};
use crate::math::{DQuat, DVec3};
use crate::params::QuadParams;
use crate::state::QuadState;

/// An independent reference integrator that does not use rapier.
///
/// `m ξ'' = f + m g`, `J Ω' = τ − Ω × JΩ`, `q' = ½ q ⊗ (0, Ω)`, with `f`, `τ` from the shared force
/// model re-evaluated at each RK4 stage (the actuator output and disturbance are held over the
/// step). The quaternion is renormalised after every step. With `ground`, an inelastic floor at
/// z = 0 stops downward motion (no friction, no tipping): enough for take-off from rest, not a
/// contact model.
///
/// ```
/// use quadsmc_env::{AnalyticPlant, PlantInput, QuadParams, QuadState};
/// use quadsmc_env::math::DVec3;
/// let p = QuadParams::default();
/// let mut plant = AnalyticPlant::new(&p, &QuadState::at_rest(DVec3::new(0.0, 0.0, 10.0)), false);
/// plant.step(&PlantInput::default(), 1e-3); // no thrust: it starts to fall
/// assert!(plant.state().velocity.z < 0.0);
/// ```
#[derive(Clone, Debug)]
pub struct AnalyticPlant {
    params: QuadParams,
    state: QuadState,
    ground: bool,
}

#[derive(Clone, Copy)]
struct Deriv {
    dp: DVec3,
    dv: DVec3,
    dq: DQuat,
    dw: DVec3,
}

impl AnalyticPlant {
    /// The vehicle `params` in `state`, with an inelastic floor at z = 0 when `ground`.
    pub fn new(params: &QuadParams, state: &QuadState, ground: bool) -> Self {
        Self {
            params: *params,
            state: *state,
            ground,
        }
    }

    /// Puts the vehicle in `state` with (possibly new) `params`.
    pub fn reset(&mut self, params: &QuadParams, state: &QuadState) {
        self.params = *params;
        self.state = *state;
    }

    /// The plant's parameters.
    pub fn params(&self) -> &QuadParams {
        &self.params
    }

    /// The current rigid-body state.
    pub fn state(&self) -> QuadState {
        self.state
    }

    #[inline]
    fn deriv(&self, s: &QuadState, input: &PlantInput) -> Deriv {
        let p = &self.params;
        let l = loads(p, s, input);
        let j = p.inertia();
        let w = s.body_rates;
        let dv = l.force / p.m - DVec3::new(0.0, 0.0, p.g);
        let dw = (l.torque - w.cross(j * w)) / j;
        let dq = s.attitude * DQuat::from_xyzw(w.x, w.y, w.z, 0.0) * 0.5;
        Deriv {
            dp: s.velocity,
            dv,
            dq,
            dw,
        }
    }

    #[inline]
    fn advance(s: &QuadState, k: &Deriv, h: f64) -> QuadState {
        QuadState {
            position: s.position + k.dp * h,
            velocity: s.velocity + k.dv * h,
            attitude: s.attitude + k.dq * h,
            body_rates: s.body_rates + k.dw * h,
        }
    }

    /// One RK4 step of length `dt`.
    #[inline]
    pub fn step(&mut self, input: &PlantInput, dt: f64) {
        let s0 = self.state;
        let k1 = self.deriv(&s0, input);
        let k2 = self.deriv(&Self::advance(&s0, &k1, 0.5 * dt), input);
        let k3 = self.deriv(&Self::advance(&s0, &k2, 0.5 * dt), input);
        let k4 = self.deriv(&Self::advance(&s0, &k3, dt), input);
        let c = dt / 6.0;
        let mut s = QuadState {
            position: s0.position + (k1.dp + 2.0 * k2.dp + 2.0 * k3.dp + k4.dp) * c,
            velocity: s0.velocity + (k1.dv + 2.0 * k2.dv + 2.0 * k3.dv + k4.dv) * c,
            attitude: s0.attitude + (k1.dq + k2.dq * 2.0 + k3.dq * 2.0 + k4.dq) * c,
            body_rates: s0.body_rates + (k1.dw + 2.0 * k2.dw + 2.0 * k3.dw + k4.dw) * c,
        };
        s.attitude = s.attitude.normalize();
        if self.ground && s.position.z < 0.0 {
            s.position.z = 0.0;
            if s.velocity.z < 0.0 {
                s.velocity.z = 0.0;
            }
        }
        self.state = s;
    }
}
