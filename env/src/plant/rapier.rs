//! The quadcopter as a rapier3d (f64) rigid body over a ground collider.

use rapier3d_f64::prelude::*;

use crate::dynamics::{loads, PlantInput};
use crate::math::{DQuat, DVec3};
use crate::params::QuadParams;
use crate::state::QuadState;

/// Half extents of the airframe's collision box, m: the arm span (±l) by a 6 cm tall body.
const BODY_HALF_HEIGHT: f64 = 0.03;

/// Solver settings of the rapier world.
///
/// The defaults are chosen for one free-flying body that sometimes touches flat ground:
/// * one solver iteration (rapier's TGS "substeps"): in free flight the solver has no
///   constraints to iterate on, so more iterations cost time and change nothing; one ground
///   contact converges in one.
/// * CCD off: at 1 ms steps the vehicle moves at most a few cm a step; the speculative contact
///   margin catches the ground.
/// * allowed penetration 1 mm (rapier's default is 5 mm): landing and resting heights stay
///   within a millimetre of z = 0.
/// * sleeping off and fast rotation allowed: a hovering quad must never be frozen, and yaw
///   rates of several hundred rad/s (paper gains on a 5 rad step) must not be capped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RapierSettings {
    /// Whether a ground collider lies at z = 0.
    pub ground: bool,
    /// Solver iterations per step.
    pub solver_iterations: usize,
    /// Contact penetration the solver tolerates, m.
    pub allowed_penetration: f64,
    /// Friction coefficient of the ground contact.
    pub ground_friction: f64,
    /// Height, m, of the airframe's lowest possible point above the ground beyond which the
    /// ground collider is switched off (on again before the vehicle comes back within it; the
    /// margin grows with the speed). No contact is possible there, so nothing changes but the
    /// cost: the narrow phase no longer updates the airframe–ground pair every step in flight.
    /// `f64::INFINITY` keeps the ground on always.
    pub ground_wake_height: f64,
}

impl Default for RapierSettings {
    fn default() -> Self {
        Self {
            ground: true,
            solver_iterations: 1,
            allowed_penetration: 1e-3,
            ground_friction: 0.5,
            ground_wake_height: 0.25,
        }
    }
}

/// One dynamic rigid body with Table 1's mass and inertia and rapier's gyroscopic forces on
/// (the rigid-body term `−Ω × JΩ`); the rest of the model is applied as a force and a torque
/// that are reset and re-applied every step.
///
/// The collision box's bottom face is at the centre of mass's height, so a vehicle resting on
/// the ground has its centre of mass at z = 0, which is where the paper starts every flight.
pub struct RapierPlant {
    world: PhysicsWorld,
    body: RigidBodyHandle,
    /// The ground collider, when there is one, and whether it is switched on.
    ground: Option<(ColliderHandle, bool)>,
    params: QuadParams,
    settings: RapierSettings,
    /// Set when the loads or the body went non-finite. Rapier would quarantine the body
    /// (freeze it at its last valid pose), which downstream would read as a calm vehicle: a
    /// silent wrong answer. Instead the state reads as NaN until the next reset, and the
    /// episode ends with `non_finite`.
    diverged: bool,
}

impl RapierPlant {
    /// A world with the vehicle `params` in `state`, stepping by `dt`, s.
    pub fn new(params: &QuadParams, state: &QuadState, dt: f64, settings: RapierSettings) -> Self {
        let (world, body, ground) = Self::build(params, state, dt, &settings);
        Self {
            world,
            body,
            ground,
            params: *params,
            settings,
            diverged: false,
        }
    }

    fn build(
        params: &QuadParams,
        state: &QuadState,
        dt: f64,
        settings: &RapierSettings,
    ) -> (
        PhysicsWorld,
        RigidBodyHandle,
        Option<(ColliderHandle, bool)>,
    ) {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -params.g);
        let ip = &mut world.integration_parameters;
        ip.dt = dt;
        ip.num_solver_iterations = settings.solver_iterations.max(1);
        ip.max_ccd_substeps = 0;
        ip.normalized_allowed_linear_error = settings.allowed_penetration;
        // Speeds are capped at 400 m/s by default: fine for a quadcopter, but a diverging
        // flight should show up as a diverging state, not a silently capped one.
        ip.normalized_max_linear_velocity = f64::MAX;

        let rb = RigidBodyBuilder::dynamic()
            .pose(Pose::from_parts(state.position, state.attitude))
            .linvel(state.velocity)
            .angvel(state.attitude * state.body_rates)
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                params.m,
                params.inertia(),
            ))
            .gyroscopic_forces_enabled(true)
            .can_sleep(false)
            .allow_fast_rotation(true)
            .build();
        let body = world.insert_body(rb);
        let airframe = ColliderBuilder::cuboid(params.l, params.l, BODY_HALF_HEIGHT)
            .translation(Vector::new(0.0, 0.0, BODY_HALF_HEIGHT))
            .density(0.0)
            .friction(settings.ground_friction)
            .restitution(0.0)
            .build();
        world.insert_collider(airframe, Some(body));
        let mut ground = None;
        if settings.ground {
            let collider =
                ColliderBuilder::halfspace(rapier3d_f64::na::Unit::new_unchecked(Vector::Z))
                    .friction(settings.ground_friction)
                    .restitution(0.0)
                    .build();
            ground = Some((world.insert_collider(collider, None), true));
        }
        (world, body, ground)
    }

    /// Switches the ground collider off while the airframe is far above it and on again before
    /// it can come within the contact margin: `ground_wake_height` plus four steps at the
    /// current speed, measured from the lowest point the airframe box can have at any attitude.
    #[inline]
    fn gate_ground(&mut self, state: &QuadState, dt: f64) {
        let Some((handle, on)) = self.ground else {
            return;
        };
        let l = self.params.l;
        let reach = (2.0 * l * l + 4.0 * BODY_HALF_HEIGHT * BODY_HALF_HEIGHT).sqrt();
        let clearance = state.position.z - reach;
        let want =
            clearance < self.settings.ground_wake_height + 4.0 * state.velocity.length() * dt;
        if want != on {
            self.world.colliders[handle].set_enabled(want);
            self.ground = Some((handle, want));
        }
    }

    /// Rebuilds the world with the vehicle `params` in `state`, stepping by `dt`, s.
    pub fn reset(&mut self, params: &QuadParams, state: &QuadState, dt: f64) {
        let (world, body, ground) = Self::build(params, state, dt, &self.settings);
        self.world = world;
        self.body = body;
        self.ground = ground;
        self.params = *params;
        self.diverged = false;
    }

    /// The plant's parameters.
    pub fn params(&self) -> &QuadParams {
        &self.params
    }

    /// The current rigid-body state (NaN after divergence, until the next reset).
    #[inline]
    pub fn state(&self) -> QuadState {
        if self.diverged {
            let nan = DVec3::splat(f64::NAN);
            return QuadState {
                position: nan,
                velocity: nan,
                attitude: DQuat::from_xyzw(f64::NAN, f64::NAN, f64::NAN, f64::NAN),
                body_rates: nan,
            };
        }
        let rb = &self.world.bodies[self.body];
        let attitude: DQuat = *rb.rotation();
        QuadState {
            position: rb.translation(),
            velocity: rb.linvel(),
            attitude,
            body_rates: attitude.inverse() * rb.angvel(),
        }
    }

    /// Resets the body's force and torque, applies the model's loads and lets rapier integrate
    /// one step of `dt`.
    #[inline]
    pub fn step(&mut self, input: &PlantInput, dt: f64) {
        if self.diverged {
            return;
        }
        let state = self.state();
        let l = loads(&self.params, &state, input);
        if !(l.force.is_finite() && l.torque.is_finite()) {
            self.diverged = true;
            return;
        }
        if self.world.integration_parameters.dt != dt {
            self.world.integration_parameters.dt = dt;
        }
        self.gate_ground(&state, dt);
        let rb = &mut self.world.bodies[self.body];
        rb.reset_forces(true);
        rb.reset_torques(true);
        rb.add_force(l.force, true);
        rb.add_torque(state.attitude * l.torque, true);
        self.world.step();
        if !self.world.quarantine().is_empty() || !self.world.bodies[self.body].is_enabled() {
            self.diverged = true;
        }
    }

    /// Whether the flight went non-finite (the state then reads as NaN until reset).
    pub fn diverged(&self) -> bool {
        self.diverged
    }

    /// Whether the ground collider is switched on (it is off while the vehicle is far above
    /// it, see [`RapierSettings::ground_wake_height`]; always false without a ground).
    pub fn ground_on(&self) -> bool {
        self.ground.is_some_and(|(_, on)| on)
    }

    /// Whether the airframe touches the ground.
    pub fn in_contact(&self) -> bool {
        self.world
            .narrow_phase
            .contact_pairs()
            .any(|pair| pair.has_any_active_contact())
    }
}

impl std::fmt::Debug for RapierPlant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RapierPlant")
            .field("state", &self.state())
            .field("params", &self.params)
            .field("settings", &self.settings)
            .finish()
    }
}

impl From<DVec3> for QuadState {
    fn from(position: DVec3) -> Self {
        QuadState::at_rest(position)
    }
}
