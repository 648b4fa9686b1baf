//! # quadsmc-controllers
//!
//! The paper's sliding-mode controller family (SMC, S-SMC, SSF-SMC, MSMC), two baselines (cascaded
//! PID, geometric SE(3)), the closed-loop runner and the metrics of the benchmark.
//!
//! * [`SlidingSurface`] `S = e' + λe` and a [`ReachingLaw`] (`σ(S)`: [`SignLaw`], [`SaturationLaw`],
//!   [`SmoothSignLaw`], [`ModifiedExponentialLaw`]) make an [`SmcChannel`], whose control law
//!   `U = (1/b)[Xd'' − f − σ(S) − 2λe' − λ²e]` is written once.
//! * [`SlidingModeController`]: six channels in the paper's cascade ([`cascade`]), gains from
//!   [`SmcGains`] (Table 2, JSON, flat vectors for the tuner).
//! * [`PidController`], [`Se3Controller`]: baselines.
//! * [`Controller`]: the interface of all six; [`ControllerSpec`] builds any of them by name.
//! * [`runner`]: fly a scenario, early stops, cheap or full recording, parallel batches;
//!   [`paper_sim`] is the paper's simulator set-up.
//! * [`metrics`]: ISE, MSE, IAE, Mp, ts, tr, CF1, CF2, PI, chattering, control energy.
//! * [`MsmcAttitudeLoop`]: the environment's attitude action mode; [`attitude_env`] /
//!   [`attitude_vec_env`] build an environment of any action mode with the loop it needs.
//! * [`paper_model`]: the paper's simplified Euler-angle model, the independent check's plant.
//! * [`reproduce`]: the paper's comparison flown (Table 3, every scenario, the baselines) as `results.json`.
//! * [`convergence`]: the same flights at several physics rates on both backends.
//! * [`tuning`]: PSO gain tuning; [`tuning::TuneOptions`] is a run's settings by name, what
//!   every front end builds from.

#![warn(missing_docs)]

pub mod allocation;
pub mod attitude_loop;
pub mod cascade;
pub mod controller;
pub mod convergence;
pub mod error;
pub mod fly_options;
pub mod metrics;
pub mod model;
pub mod paper_model;
pub mod pid;
pub mod presets;
pub mod reaching;
pub mod reproduce;
pub mod runner;
pub mod se3;
pub mod smc;
pub mod spec;
mod spectrum;
pub mod surface;
pub mod tuning;

pub use allocation::{Allocation, OutputMode, OutputStage};
pub use attitude_loop::{
    attitude_env, attitude_vec_env, env_attitude_loop, MsmcAttitudeLoop, TORQUE_LIMIT_FRACTION,
};
pub use cascade::{attitude_setpoints, CascadeOptions, Eq27Yaw, SetpointRates, ThrustMode};
pub use controller::{ControlOutput, Controller};
pub use error::ControlError;
pub use fly_options::{FlyOptions, GainsChoice, MetricsChoice, StopChoice};
pub use metrics::{ChannelMetrics, ControlMetrics, FlightMetrics, MetricOptions, StepMetrics};
pub use model::{ControlModel, CHANNELS};
pub use pid::{PidController, PidGains};
pub use presets::SmcGains;
pub use reaching::{
    Law, LawKind, ModifiedExponentialLaw, ReachingLaw, SaturationLaw, SignLaw, SmoothSignBoundary,
    SmoothSignLaw,
};
pub use runner::{
    check_batch_size, check_flight_size, flight_steps, fly, fly_batch, fly_batch_map, paper_sim,
    Flight, FlightJob, FlightOptions, Record, Signals, StopConditions, StopReason,
};
pub use se3::{Se3Controller, Se3Gains};
pub use smc::{SlidingModeController, SmcBuilder, SmcChannel, SmcDiagnostics};
pub use spec::ControllerSpec;
pub use surface::SlidingSurface;
