//! # quadsmc-env
//!
//! The quadcopter of Mahmood, García and Al-Kaff (Drones 2025) as a simulator:
//!
//! scenario → reference → *controller* → actuator → plant → measurement → *metrics*
//!
//! * [`QuadParams`]: Table 1; [`RotorMixer`]: eq 24; [`Actuator`]: ideal wrench or clamped rotor
//!   speeds, optional motor lag.
//! * [`Plant`]: a rapier3d rigid body over a ground collider, or the exact Newton–Euler
//!   reference integrator ([`AnalyticPlant`]), both driven by one force model ([`dynamics`]).
//! * [`Scenario`]: the paper's flights as presets (closed-form references, disturbance, noise,
//!   parameter variation) or loaded from JSON/TOML.
//! * [`Simulator`]: one physics step at a time, truth and noisy measurement.
//! * [`QuadEnv`] / [`VecEnv`]: the reinforcement-learning interface, single and vectorised.
//! * [`error`]: [`ConfigError`], [`StepError`] and the [`FieldError`] every crate shares;
//!   [`named_enum!`]: the names of the unit enums.
//! * [`limits`]: the maxima of every size and rate; [`cancel`]: stopping long calls.

#![warn(missing_docs)]

pub mod actuator;
pub mod aero;
pub mod cancel;
pub mod dynamics;
pub mod error;
pub mod file;
pub mod limits;
pub mod math;
pub mod mixer;
pub mod named;
pub mod params;
pub mod plant;
pub mod rotors;
pub mod state;
pub mod vehicle;
pub mod wind;

pub use actuator::{Actuator, ActuatorConfig, ActuatorMode, ActuatorOutput, Command};
pub use aero::{AeroModel, AeroOptions, Aerodynamics};
pub use cancel::{Cancel, CancelScope};
pub use dynamics::{loads, Loads, PlantInput};
pub use error::{ConfigError, FieldError, StepError};
pub use mixer::{RotorMixer, Wrench};
pub use params::QuadParams;
pub use plant::{
    AnalyticPlant, BackendKind, Plant, PlantConfig, RapierPlant, RapierSettings, RapierWorld,
    SharedWorld,
};
pub use rotors::{Rotor, RotorLayout, Spin};
pub use state::{Measurement, QuadState, YawUnwrapper};
pub use vehicle::{Vehicle, VehicleChoice, VehicleKind, VehicleSpec};
pub use wind::{DrydenSpec, Intensity, Wind, WindSpec};
pub mod noise;
pub mod reference;
pub mod scenario;

pub use noise::{Disturbance, NoiseSpec, NoiseStream};
pub use reference::{RefPoint, Reference, Signal};
pub use scenario::{ParamVariation, Scenario};
pub mod sim;
pub use sim::{control_substeps, SimConfig, SimOptions, Simulator};
pub mod env;
// The observation functions by their module's path, so that the crate root does not also
// re-export the `env::observation` module under the function's name.
pub use env::observation::{measurement_from_observation, observation, Obs, OBS_DIM, OBS_DIM_WIND};
pub use env::{
    apply_overrides, ActionMode, ActionScale, AttitudeLoop, AttitudeTarget, BaseController,
    EndReason, EnvConfig, EnvOptions, EpisodeStats, InnerLoop, NoiseOverride, QuadEnv, RandomTask,
    RandomWind, ResidualOptions, RewardWeights, StepInfo, StepResult, Termination, WindOverride,
    ACT_DIM,
};
pub mod autoreset;
pub mod bench;
pub mod vec_env;
pub use autoreset::AutoresetMode;
pub use vec_env::{VecEnv, DEFAULT_WORLD_SIZE};
