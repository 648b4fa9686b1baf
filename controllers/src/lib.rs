//! # quadsmc-controllers
//!
//! The paper's sliding-mode controller family (SMC, S-SMC, SSF-SMC, MSMC), two baselines (cascaded
//! PID, geometric SE(3)), the closed-loop runner and the metrics of the benchmark. One folder per
//! concept:
//!
//! * [`sliding_mode`]: [`SlidingSurface`] `S = e' + λe` and a [`ReachingLaw`] (`σ(S)`:
//!   [`SignLaw`], [`SaturationLaw`], [`SmoothSignLaw`], [`ModifiedExponentialLaw`]) make an
//!   [`SmcChannel`], whose control law `U = (1/b)[Xd'' − f − σ(S) − 2λe' − λ²e]` is written once;
//!   [`SlidingModeController`] is six channels in the cascade, gains from [`SmcGains`] (Table 2,
//!   JSON, flat vectors for the tuner); [`MsmcAttitudeLoop`] is the environment's attitude action
//!   mode.
//! * [`inner_loop`]: the loops an environment's action mode runs inside at the physics rate
//!   ([`env_inner_loop`]: the attitude loop, or [`ResidualBase`], any controller as the
//!   residual mode's base); [`env_with_inner_loop`] / [`vec_env_with_inner_loop`] build an
//!   environment of any action mode with the loop it needs.
//! * [`cascade`]: eq 27 (the position loops' force → attitude set-points and thrust) and the
//!   allocation of the wrench to the actuators ([`cascade::allocation`]).
//! * [`baselines`]: [`PidController`], [`Se3Controller`].
//! * [`Controller`]: the interface of all six; [`ControllerSpec`] builds any of them by name.
//! * [`flight`]: fly a scenario ([`runner`]: early stops, cheap or full recording, parallel
//!   batches; [`paper_sim`] is the paper's simulator set-up) and score it ([`metrics`]: ISE, MSE,
//!   IAE, Mp, ts, tr, CF1, CF2, PI, chattering, control energy).
//! * [`tuning`]: gain tuning (the paper's PSO, CMA-ES, cold-start searches);
//!   [`tuning::TuneOptions`] is a run's settings by name, what every front end builds from.
//! * [`paper`]: [`reproduce`], the paper's comparison flown (Table 3, every scenario, the
//!   baselines) as `results.json`; [`paper_model`], the paper's simplified Euler-angle model, the
//!   independent check's plant; [`convergence`], the same flights at several physics rates on
//!   both backends.

#![warn(missing_docs)]

pub mod baselines;
pub mod cascade;
pub mod controller;
pub mod error;
pub mod flight;
pub mod inner_loop;
pub mod paper;
pub mod sliding_mode;
pub mod spec;
pub mod tuning;

// The module paths front ends name (`quadsmc_controllers::runner::...`, `reproduce::run`,
// `metrics::*`, ...): each concept's own module, reachable from the crate root as before the
// crate was grouped into folders.
pub use flight::{metrics, runner};
pub use paper::{convergence, paper_model, reproduce};
pub use sliding_mode::presets;

// The other flat module paths of before the grouping, so that code naming them (`reaching::Law`,
// `allocation::OutputMode`, ...) still compiles; hidden from the documentation, which shows
// where each lives now.
#[doc(hidden)]
pub use baselines::{pid, se3};
#[doc(hidden)]
pub use cascade::allocation;
#[doc(hidden)]
pub use sliding_mode::{attitude_loop, model, reaching, smc, surface};

pub use baselines::{PidController, PidGains, Se3Controller, Se3Gains};
pub use cascade::{
    attitude_setpoints, Allocation, CascadeOptions, Eq27Yaw, OutputMode, OutputStage,
    SetpointRates, ThrustMode,
};
pub use controller::{ControlOutput, Controller};
pub use error::ControlError;
pub use flight::{
    check_batch_size, check_flight_size, flight_steps, fly, fly_batch, fly_batch_map, paper_sim,
    ChannelMetrics, ControlMetrics, Flight, FlightJob, FlightMetrics, FlightOptions, FlyOptions,
    GainsChoice, MetricOptions, MetricsChoice, Record, Signals, StepMetrics, StopChoice,
    StopConditions, StopReason,
};
pub use inner_loop::{env_inner_loop, env_with_inner_loop, vec_env_with_inner_loop, ResidualBase};
pub use sliding_mode::{
    ControlModel, Law, LawKind, ModifiedExponentialLaw, MsmcAttitudeLoop, ReachingLaw,
    SaturationLaw, SignLaw, SlidingModeController, SlidingSurface, SmcBuilder, SmcChannel,
    SmcDiagnostics, SmcGains, SmoothSignBoundary, SmoothSignLaw, CHANNELS, TORQUE_LIMIT_FRACTION,
};
pub use spec::ControllerSpec;
