//! A flight: a controller flying a scenario on the simulator in closed loop, and how it is
//! scored.
//!
//! [`options`] is a flight's settings by name as the front ends take them ([`FlyOptions`], built
//! into a [`FlightJob`]); [`runner`] flies it (control instants, zero-order hold, early stops, parallel batches,
//! [`FlightJob`]); [`stop`] says when a flight is given up ([`StopConditions`], [`StopReason`]);
//! [`record`] is what a flight keeps ([`Signals`] at the physics rate, optional [`Sample`]s);
//! [`metrics`] turns the signals into the paper's figures (ISE, MSE, IAE, step response, CF1,
//! CF2, chattering, control energy), whose chattering index needs the spectrum of a private FFT
//! (`spectrum`).

pub mod metrics;
pub mod options;
pub mod record;
pub mod runner;
mod spectrum;
pub mod stop;

pub use metrics::{
    ChannelMetrics, Channels, ControlMetrics, FlightMetrics, MetricOptions, StepMetrics,
};
pub use options::{FlyOptions, GainsChoice, MetricsChoice, StopChoice};
pub use record::{Flight, Record, Sample, Signals};
pub use runner::{
    check_batch_size, check_flight_size, flight_steps, fly, fly_batch, fly_batch_map, paper_sim,
    FlightJob, FlightOptions,
};
pub use stop::{StopConditions, StopReason, RUNAWAY_BODY_RATE};
