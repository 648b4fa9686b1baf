//! The quadcopter as a rapier3d (f64) rigid body over a ground collider.

use std::sync::{Arc, Mutex, MutexGuard};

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
    /// airframe's collider is switched off (on again before the vehicle comes back within it;
    /// the margin grows with the speed). No contact is possible there, so nothing changes but
    /// the cost: the narrow phase no longer updates the airframe–ground pair every step in
    /// flight. `f64::INFINITY` keeps the collider on always.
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

/// A rapier world: the ground collider (when there is one) and the vehicles' bodies.
///
/// A single env's plant owns a world with its one vehicle; a [`VecEnv`](crate::VecEnv) puts a
/// chunk of its vehicles into one world ([`RapierWorld::share`]), so that rapier's fixed cost
/// per step (pipeline bookkeeping, solver set-up, buffer clearing) is paid once per chunk
/// instead of once per env. The vehicles do not see each other (collision groups: an airframe
/// collides with the ground only), and rapier computes each body's step from that body's own
/// loads and contacts, so a vehicle flies bit for bit the same in a world of one or of many.
/// The ground is inserted after the vehicles, so that every airframe–ground pair is built the
/// same way round (see `add_ground`).
pub struct RapierWorld {
    world: PhysicsWorld,
    /// How many vehicles live here (a world of more than one is stepped by its owner, not by
    /// [`RapierPlant::step`]).
    vehicles: usize,
    settings: RapierSettings,
}

/// A world shared by the plants in it and their owner (each chunk is stepped by one thread
/// at a time: the lock is never contended).
pub type SharedWorld = Arc<Mutex<RapierWorld>>;

/// Collision groups: the ground is in group 1 and collides with airframes (group 2), airframes
/// collide with the ground only.
const GROUND_GROUP: Group = Group::GROUP_1;
const AIRFRAME_GROUP: Group = Group::GROUP_2;

/// The airframe's collision groups: it collides with the ground only.
fn airframe_groups() -> InteractionGroups {
    InteractionGroups::new(AIRFRAME_GROUP, GROUND_GROUP, InteractionTestMode::And)
}

impl RapierWorld {
    /// An empty world with gravity `g` (m/s², pointing down), stepping by `dt`, s.
    pub fn new(g: f64, dt: f64, settings: &RapierSettings) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -g);
        let ip = &mut world.integration_parameters;
        ip.dt = dt;
        ip.num_solver_iterations = settings.solver_iterations.max(1);
        ip.max_ccd_substeps = 0;
        ip.normalized_allowed_linear_error = settings.allowed_penetration;
        // Speeds are capped at 400 m/s by default: fine for a quadcopter, but a diverging
        // flight should show up as a diverging state, not a silently capped one.
        ip.normalized_max_linear_velocity = f64::MAX;
        Self {
            world,
            vehicles: 0,
            settings: *settings,
        }
    }

    /// Inserts the ground collider (when the settings ask for one) after the vehicles: its
    /// collider handle then orders after every airframe's (a reset body takes its predecessor's
    /// freed handle back), so rapier builds every airframe–ground pair airframe first, as a
    /// world of one vehicle always did. The order of the pair decides the order of the contact
    /// computation's floating-point operations; the MSMC hover from the ground, flown the
    /// other way round, diverged after 0.5 s.
    fn add_ground(&mut self) {
        if !self.settings.ground {
            return;
        }
        let collider = ColliderBuilder::halfspace(rapier3d_f64::na::Unit::new_unchecked(Vector::Z))
            .friction(self.settings.ground_friction)
            .restitution(0.0)
            .collision_groups(InteractionGroups::new(
                GROUND_GROUP,
                AIRFRAME_GROUP,
                InteractionTestMode::And,
            ))
            .build();
        self.world.insert_collider(collider, None);
    }

    /// Makes `plants` (moved out of their own worlds) the vehicles of one new shared world,
    /// with the ground inserted after them.
    pub fn share(plants: &mut [&mut RapierPlant]) -> Option<SharedWorld> {
        let first = plants.first()?;
        let world = {
            let w = lock(&first.world);
            Arc::new(Mutex::new(Self::new(
                -w.world.gravity.z,
                w.dt(),
                &w.settings,
            )))
        };
        for p in plants.iter_mut() {
            p.attach(&world);
        }
        lock(&world).add_ground();
        Some(world)
    }

    /// A world shared by several plants.
    pub fn shared(g: f64, dt: f64, settings: &RapierSettings) -> SharedWorld {
        Arc::new(Mutex::new(Self::new(g, dt, settings)))
    }

    /// One rapier step of every vehicle in the world (each under the loads its plant applied).
    #[inline]
    pub fn step(&mut self) {
        self.world.step();
    }

    /// Vehicles in this world.
    pub fn vehicles(&self) -> usize {
        self.vehicles
    }

    /// The physics step, s.
    pub fn dt(&self) -> f64 {
        self.world.integration_parameters.dt
    }

    fn insert(
        &mut self,
        params: &QuadParams,
        state: &QuadState,
        settings: &RapierSettings,
    ) -> (RigidBodyHandle, ColliderHandle) {
        let mut builder = RigidBodyBuilder::dynamic()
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
            .allow_fast_rotation(true);
        if params.g != -self.world.gravity.z {
            // Never with one vehicle per world; in a shared world only if the vehicles' g
            // differ (domain randomisation leaves g alone).
            builder = builder.gravity_scale(params.g / -self.world.gravity.z);
        }
        let body = self.world.insert_body(builder.build());
        let airframe = ColliderBuilder::cuboid(params.l, params.l, BODY_HALF_HEIGHT)
            .translation(Vector::new(0.0, 0.0, BODY_HALF_HEIGHT))
            .density(0.0)
            .friction(settings.ground_friction)
            .restitution(0.0)
            .collision_groups(airframe_groups())
            .build();
        let airframe = self.world.insert_collider(airframe, Some(body));
        (body, airframe)
    }

    fn remove(&mut self, body: RigidBodyHandle) {
        self.world.remove_body(body);
    }
}

impl std::fmt::Debug for RapierWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RapierWorld")
            .field("vehicles", &self.vehicles)
            .field("dt", &self.dt())
            .finish()
    }
}

/// The state of `body` in `w`.
#[inline]
fn body_state(w: &RapierWorld, body: RigidBodyHandle) -> QuadState {
    let rb = &w.world.bodies[body];
    let attitude: DQuat = *rb.rotation();
    QuadState {
        position: rb.translation(),
        velocity: rb.linvel(),
        attitude,
        body_rates: attitude.inverse() * rb.angvel(),
    }
}

/// Locks a world; a panic elsewhere cannot leave it half-stepped in a way that matters here
/// (the vector env is reset after an interrupted step), so a poisoned lock is taken as is.
#[inline]
fn lock(world: &Mutex<RapierWorld>) -> MutexGuard<'_, RapierWorld> {
    world.lock().unwrap_or_else(|e| e.into_inner())
}

/// One dynamic rigid body with Table 1's mass and inertia and rapier's gyroscopic forces on
/// (the rigid-body term `−Ω × JΩ`); the rest of the model is applied as a force and a torque
/// that are reset and re-applied every step.
///
/// The collision box's bottom face is at the centre of mass's height, so a vehicle resting on
/// the ground has its centre of mass at z = 0, which is where the paper starts every flight.
///
/// The body lives in a [`RapierWorld`]: its own (a single env; [`step`](Self::step) steps it)
/// or one shared with other vehicles ([`RapierWorld::share`]; the world's owner then applies
/// every plant's loads with [`apply`](Self::apply), steps the world once and reads every state
/// back with [`sync`](Self::sync)).
pub struct RapierPlant {
    world: SharedWorld,
    body: RigidBodyHandle,
    airframe: ColliderHandle,
    /// Whether the airframe collides with the ground (see `ground_wake_height`).
    airframe_on: bool,
    params: QuadParams,
    settings: RapierSettings,
    /// The body's state after the last step or reset.
    state: QuadState,
    /// Set when the loads or the body went non-finite. Rapier would quarantine the body
    /// (freeze it at its last valid pose), which downstream would read as a calm vehicle: a
    /// silent wrong answer. Instead the state reads as NaN until the next reset, and the
    /// episode ends with `non_finite`.
    diverged: bool,
}

impl RapierPlant {
    /// A world of its own with the vehicle `params` in `state`, stepping by `dt`, s.
    pub fn new(params: &QuadParams, state: &QuadState, dt: f64, settings: RapierSettings) -> Self {
        let world = RapierWorld::shared(params.g, dt, &settings);
        let (body, airframe) = lock(&world).insert(params, state, &settings);
        lock(&world).vehicles = 1;
        lock(&world).add_ground();
        let mut plant = Self {
            world,
            body,
            airframe,
            airframe_on: true,
            params: *params,
            settings,
            state: *state,
            diverged: false,
        };
        plant.read_state();
        plant
    }

    /// Moves the vehicle, in its current state, into `world` (leaving its own world). The
    /// owner of `world` steps it from then on. [`RapierWorld::share`] attaches a chunk and
    /// inserts the ground after them.
    fn attach(&mut self, world: &SharedWorld) {
        let state = self.state;
        // The old world (its own) is dropped with the last reference to it.
        lock(&self.world).vehicles -= 1;
        self.world = Arc::clone(world);
        let mut w = lock(&self.world);
        w.vehicles += 1;
        let (body, airframe) = w.insert(&self.params, &state, &self.settings);
        drop(w);
        self.body = body;
        self.airframe = airframe;
        self.airframe_on = true;
        self.read_state();
    }

    /// The world the body lives in.
    pub fn world(&self) -> &SharedWorld {
        &self.world
    }

    fn read_state(&mut self) {
        self.state = body_state(&lock(&self.world), self.body);
    }

    /// Switches the airframe collider off while it is far above the ground and on again before
    /// it can come within the contact margin: `ground_wake_height` plus four steps at the
    /// current speed, measured from the lowest point the airframe box can have at any attitude.
    /// (The airframe, not the ground, so that one vehicle's height does not decide another's
    /// contacts in a shared world.)
    #[inline]
    fn gate_airframe(&mut self, w: &mut RapierWorld, state: &QuadState, dt: f64) {
        if !self.settings.ground {
            return;
        }
        let l = self.params.l;
        let reach = (2.0 * l * l + 4.0 * BODY_HALF_HEIGHT * BODY_HALF_HEIGHT).sqrt();
        let clearance = state.position.z - reach;
        let want =
            clearance < self.settings.ground_wake_height + 4.0 * state.velocity.length() * dt;
        if want != self.airframe_on {
            // By its collision groups, not `set_enabled`: disabling a collider makes rapier
            // recompute the body's mass properties without it, which changes their last bits.
            let groups = if want {
                airframe_groups()
            } else {
                InteractionGroups::none()
            };
            w.world.colliders[self.airframe].set_collision_groups(groups);
            self.airframe_on = want;
        }
    }

    /// Puts the vehicle in `state` with (possibly new) `params`: a new body replaces the old
    /// one, so no contact or solver state of the previous flight survives.
    pub fn reset(&mut self, params: &QuadParams, state: &QuadState, dt: f64) {
        {
            let mut w = lock(&self.world);
            if w.vehicles == 1 && w.world.integration_parameters.dt != dt {
                w.world.integration_parameters.dt = dt;
            }
            if w.vehicles == 1 {
                w.world.gravity = Vector::new(0.0, 0.0, -params.g);
            }
            w.remove(self.body);
            let (body, airframe) = w.insert(params, state, &self.settings);
            self.body = body;
            self.airframe = airframe;
        }
        self.airframe_on = true;
        self.params = *params;
        self.diverged = false;
        self.read_state();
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
        self.state
    }

    /// Resets the body's force and torque, applies the model's loads and lets rapier integrate
    /// one step of `dt` (a plant with a world of its own).
    #[inline]
    pub fn step(&mut self, input: &PlantInput, dt: f64) {
        if self.apply(input, dt) {
            let world = Arc::clone(&self.world);
            let mut w = lock(&world);
            debug_assert_eq!(w.vehicles, 1, "a shared world is stepped by its owner");
            w.step();
            drop(w);
            self.sync();
        }
    }

    /// Resets the body's force and torque and applies the model's loads for the next step of
    /// the world; false (and nothing applied) once the flight has diverged.
    #[inline]
    pub fn apply(&mut self, input: &PlantInput, dt: f64) -> bool {
        if self.diverged {
            return false;
        }
        let state = self.state;
        let l = loads(&self.params, &state, input);
        if !(l.force.is_finite() && l.torque.is_finite()) {
            self.diverged = true;
            self.park();
            return false;
        }
        let world = Arc::clone(&self.world);
        let mut w = lock(&world);
        if w.vehicles == 1 && w.world.integration_parameters.dt != dt {
            w.world.integration_parameters.dt = dt;
        }
        self.gate_airframe(&mut w, &state, dt);
        let rb = &mut w.world.bodies[self.body];
        rb.reset_forces(true);
        rb.reset_torques(true);
        rb.add_force(l.force, true);
        rb.add_torque(state.attitude * l.torque, true);
        true
    }

    /// Reads the body's state after a step of its world (and notices divergence).
    #[inline]
    pub fn sync(&mut self) {
        if self.diverged {
            return;
        }
        let w = lock(&self.world);
        let q = w.world.quarantine();
        let diverged = (!q.is_empty()
            && (q.bodies().contains(&self.body) || q.colliders().contains(&self.airframe)))
            || !w.world.bodies[self.body].is_enabled();
        if diverged {
            drop(w);
            self.diverged = true;
            self.park();
        } else {
            self.state = body_state(&w, self.body);
        }
    }

    /// Takes the body out of the simulation until the next reset (an ended or diverged flight
    /// in a shared world: it must not cost the others anything).
    pub fn park(&mut self) {
        let mut w = lock(&self.world);
        if let Some(rb) = w.world.bodies.get_mut(self.body) {
            rb.set_enabled(false);
        }
    }

    /// Puts a parked body back into the simulation (before its env steps again).
    #[inline]
    pub fn unpark(&mut self) {
        let mut w = lock(&self.world);
        // Looked at first: a mutable access marks the body as changed for rapier.
        if w.world
            .bodies
            .get(self.body)
            .is_some_and(|rb| !rb.is_enabled())
        {
            w.world.bodies[self.body].set_enabled(true);
        }
    }

    /// Whether the flight went non-finite (the state then reads as NaN until reset).
    pub fn diverged(&self) -> bool {
        self.diverged
    }

    /// Whether the airframe collider is switched on (it is off while the vehicle is far above
    /// the ground, see [`RapierSettings::ground_wake_height`]; always false without a ground).
    pub fn ground_on(&self) -> bool {
        self.settings.ground && self.airframe_on
    }

    /// Whether the airframe touches the ground.
    pub fn in_contact(&self) -> bool {
        let w = lock(&self.world);
        let touching = w
            .world
            .narrow_phase
            .contact_pairs_with(self.airframe)
            .any(|pair| pair.has_any_active_contact());
        touching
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
