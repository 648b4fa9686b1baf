//! Plant backends: what integrates the equations of motion.
//!
//! * [`RapierPlant`] (`"rapier"`, the default): a rapier3d rigid body with a ground collider.
//! * [`AnalyticPlant`] (`"analytic"`): the exact Newton–Euler equations, quaternion attitude, RK4;
//!   the oracle for the rapier plant and a fast backend for tuning.
//!
//! Both take the same [`PlantInput`] from the same force model ([`crate::dynamics::loads`]).

mod analytic;
mod rapier;

pub use analytic::AnalyticPlant;
pub use rapier::{RapierPlant, RapierSettings, RapierWorld, SharedWorld};

use serde::{Deserialize, Serialize};

use crate::dynamics::PlantInput;
use crate::params::QuadParams;
use crate::state::QuadState;

/// Which backend integrates the plant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum BackendKind {
    /// rapier3d (f64) rigid body over a ground collider.
    #[default]
    Rapier,
    /// The exact Newton–Euler integrator ([`AnalyticPlant`]).
    Analytic,
}

crate::named_enum!(BackendKind: "backend" {
    Rapier => "rapier",
    Analytic => "analytic",
});

/// Settings shared by the backends.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantConfig {
    /// Which backend integrates the plant.
    pub backend: BackendKind,
    /// Whether there is a ground at z = 0 (a rapier collider; an inelastic floor in the
    /// analytic backend).
    pub ground: bool,
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self {
            backend: BackendKind::Rapier,
            ground: true,
        }
    }
}

/// A backend of either kind, behind one interface (an enum, not a trait object: no virtual
/// call in the 1 kHz loop).
#[derive(Debug)]
#[allow(clippy::large_enum_variant)] // the analytic state is small and hot; rapier is boxed
pub enum Plant {
    /// A rapier3d rigid body.
    Rapier(Box<RapierPlant>),
    /// The exact Newton–Euler integrator.
    Analytic(AnalyticPlant),
}

impl Plant {
    /// A plant of `config.backend` with `params`, at rest in `state`, stepping by `dt`.
    pub fn new(config: &PlantConfig, params: &QuadParams, state: &QuadState, dt: f64) -> Self {
        match config.backend {
            BackendKind::Rapier => Plant::Rapier(Box::new(RapierPlant::new(
                params,
                state,
                dt,
                RapierSettings {
                    ground: config.ground,
                    ..Default::default()
                },
            ))),
            BackendKind::Analytic => {
                Plant::Analytic(AnalyticPlant::new(params, state, config.ground))
            }
        }
    }

    /// Advances the plant by one physics step under `input` (held over the step).
    #[inline]
    pub fn step(&mut self, input: &PlantInput, dt: f64) {
        match self {
            Plant::Rapier(p) => p.step(input, dt),
            Plant::Analytic(p) => p.step(input, dt),
        }
    }

    /// Applies the loads of the next step under `input` without stepping a shared world (its
    /// owner steps it, then calls [`sync`](Self::sync)); the analytic backend, which has no
    /// world, integrates the step here.
    #[inline]
    pub fn apply(&mut self, input: &PlantInput, dt: f64) {
        match self {
            Plant::Rapier(p) => {
                p.apply(input, dt);
            }
            Plant::Analytic(p) => p.step(input, dt),
        }
    }

    /// Reads the state back after the owner stepped the shared world (nothing to do for the
    /// analytic backend).
    #[inline]
    pub fn sync(&mut self) {
        if let Plant::Rapier(p) = self {
            p.sync();
        }
    }

    /// Takes a rapier body out of its shared world's simulation until the next reset (an
    /// ended flight); nothing for the analytic backend.
    pub fn park(&mut self) {
        if let Plant::Rapier(p) = self {
            p.park();
        }
    }

    /// Puts a parked rapier body back into its world's simulation.
    #[inline]
    pub fn unpark(&mut self) {
        if let Plant::Rapier(p) = self {
            p.unpark();
        }
    }

    /// The current rigid-body state.
    #[inline]
    pub fn state(&self) -> QuadState {
        match self {
            Plant::Rapier(p) => p.state(),
            Plant::Analytic(p) => p.state(),
        }
    }

    /// Puts the vehicle in `state` with (possibly new) `params`; nothing of the previous flight
    /// survives (the rapier body is replaced by a new one).
    pub fn reset(&mut self, params: &QuadParams, state: &QuadState, dt: f64) {
        match self {
            Plant::Rapier(p) => p.reset(params, state, dt),
            Plant::Analytic(p) => p.reset(params, state),
        }
    }

    /// The plant's parameters.
    pub fn params(&self) -> &QuadParams {
        match self {
            Plant::Rapier(p) => p.params(),
            Plant::Analytic(p) => p.params(),
        }
    }

    /// Which backend this is.
    pub fn kind(&self) -> BackendKind {
        match self {
            Plant::Rapier(_) => BackendKind::Rapier,
            Plant::Analytic(_) => BackendKind::Analytic,
        }
    }
}
