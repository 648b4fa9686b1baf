//! The closed-loop runner: a controller flies a scenario on the simulator.
//!
//! Each physics step `k` (time `t_k = k·dt`): if `k` is a control instant the controller gets the
//! (noisy) measurement and the reference and returns a command, which is then held
//! (zero-order hold) until the next control instant; the errors of `t_k` are taken from the true
//! state; the simulator steps. Early-stop checks run on the state at `t_k` and after each step.

use quadsmc_env::limits::{at_most, count, MAX_BATCH_FLIGHTS, MAX_BATCH_STEPS, MAX_SUBSTEPS};
use quadsmc_env::{
    ActuatorMode, BackendKind, Cancel, Measurement, RefPoint, Scenario, SimConfig, Simulator,
    Wrench,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::allocation::OutputMode;
use crate::controller::Controller;
use crate::error::{positive, ControlError};
use crate::metrics::{FlightMetrics, MetricOptions};
use crate::model::CHANNELS;
use crate::spec::ControllerSpec;

/// When to give up on a flight early. Non-finite states always stop it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StopConditions {
    /// Largest `|e_i|` per channel `[φ, θ, ψ, x, y, z]` (rad, m).
    pub max_abs_error: Option<[f64; 6]>,
    /// Largest tilt of the body z axis from vertical, rad.
    pub max_tilt: Option<f64>,
    /// Largest downward speed at ground contact, m/s.
    pub max_impact_speed: Option<f64>,
    /// Largest body rate `|Ω|`, rad/s. A flight past [`RUNAWAY_BODY_RATE`] has left physics
    /// behind (its rates grow without bound until the integrator overflows), so a flight
    /// without this bound that "completes" may have run away on the way.
    pub max_body_rate: Option<f64>,
}

/// A body rate no flight that stays physical reaches, rad/s (about 95 000 rpm of the whole
/// airframe): the converged flights of the reproduction peak at 250–600 rad/s, the runaways of
/// the literal cascade pass 10³ rad/s within 0.1 s of losing the attitude and 10⁶⁰ soon after.
pub const RUNAWAY_BODY_RATE: f64 = 1e4;

impl StopConditions {
    /// Checks that every bound is a number > 0 (a negative or NaN bound would stop every
    /// flight at its first step; +∞ is allowed and means no bound).
    pub fn validate(&self) -> Result<(), ControlError> {
        let bound = |field: &str, v: f64| {
            if v > 0.0 {
                Ok(())
            } else {
                Err(ControlError::invalid(
                    field,
                    format!("must be > 0, got {v}"),
                ))
            }
        };
        if let Some(b) = &self.max_abs_error {
            for (i, v) in b.iter().enumerate() {
                bound(&format!("stop.max_abs_error[{i}]"), *v)?;
            }
        }
        for (field, v) in [
            ("stop.max_tilt", self.max_tilt),
            ("stop.max_impact_speed", self.max_impact_speed),
            ("stop.max_body_rate", self.max_body_rate),
        ] {
            if let Some(v) = v {
                bound(field, v)?;
            }
        }
        Ok(())
    }

    /// None but non-finite: the paper flies without limits.
    pub fn none() -> Self {
        Self::default()
    }

    /// Bounds for tuning: 10 m and π rad of error in any channel (ψ: 4π), tilt past 90°, a
    /// touchdown faster than 3 m/s.
    pub fn divergence() -> Self {
        use std::f64::consts::PI;
        Self {
            max_abs_error: Some([PI, PI, 4.0 * PI, 10.0, 10.0, 10.0]),
            max_tilt: Some(PI / 2.0),
            max_impact_speed: Some(3.0),
            max_body_rate: None,
        }
    }

    /// Only a runaway stops the flight: a non-finite state or a body rate past
    /// [`RUNAWAY_BODY_RATE`]. For flying past the tuner's bounds without counting a flight whose
    /// state ran off to 10⁶⁰ rad/s as completed.
    pub fn runaway() -> Self {
        Self {
            max_body_rate: Some(RUNAWAY_BODY_RATE),
            ..Self::none()
        }
    }
}

/// Why a flight stopped before its end.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum StopReason {
    /// The state (or the controller's command) stopped being finite.
    NonFinite,
    /// `|e|` of `channel` (a name of [`CHANNELS`]) passed its bound.
    ErrorBound {
        /// The channel's name.
        channel: String,
        /// Its `|e|` then (rad or m).
        value: f64,
    },
    /// The vehicle tilted past the bound, rad.
    Tilt {
        /// The tilt, rad.
        tilt: f64,
    },
    /// It hit the ground faster than the bound, m/s.
    GroundImpact {
        /// The downward speed, m/s.
        speed: f64,
    },
    /// The body rate passed the bound ([`StopConditions::max_body_rate`]).
    BodyRate {
        /// `|Ω|` then, rad/s.
        rate: f64,
    },
}

/// How much of the flight is kept beyond the signals the metrics need.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", content = "every", rename_all = "snake_case")]
pub enum Record {
    /// Only [`Signals`] (errors and applied controls at the physics rate): the cheap mode.
    #[default]
    Off,
    /// A full [`Sample`] every `n` physics steps (1 = every step).
    Every(usize),
}

/// Settings of a flight.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FlightOptions {
    /// Physics steps per control step (1: control at the physics rate, 1 kHz by default).
    pub control_every: usize,
    /// Whether to keep full samples.
    pub record: Record,
    /// When to stop early.
    pub stop: StopConditions,
    /// Seed of the simulator's noise stream when the scenario does not fix one.
    pub seed: u64,
    /// Flight length, s; the scenario's when `None`.
    pub duration: Option<f64>,
    /// Controller output; `None` takes [`OutputMode::for_actuator`] of the simulator.
    pub output: Option<OutputMode>,
    /// Polled every [`Cancel::POLL_STEPS`] physics steps: a cancelled flight returns
    /// [`ControlError::Interrupted`]. Not part of the flight's definition (never serialised).
    #[serde(skip)]
    pub cancel: Cancel,
}

impl Default for FlightOptions {
    fn default() -> Self {
        Self {
            control_every: 1,
            record: Record::Off,
            stop: StopConditions::none(),
            seed: 0,
            duration: None,
            output: None,
            cancel: Cancel::never(),
        }
    }
}

impl FlightOptions {
    /// Checks `control_every` (at most [`MAX_SUBSTEPS`]), the recording interval, the
    /// duration, the stop bounds and the output mode.
    pub fn validate(&self) -> Result<(), ControlError> {
        count("control_every", self.control_every, MAX_SUBSTEPS)?;
        self.stop.validate()?;
        if self.record == Record::Every(0) {
            return Err(ControlError::invalid("record.every", "must be >= 1"));
        }
        if let Some(d) = self.duration {
            positive("duration", d)?;
        }
        if let Some(o) = &self.output {
            o.validate()?;
        }
        Ok(())
    }
}

/// The signals every flight keeps at the physics rate (struct of arrays).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Signals {
    /// Physics step, s.
    pub dt: f64,
    /// `e_i(t_k)` per channel `[φ, θ, ψ, x, y, z]`, true state: `φ − φd`, `θ − θd` against the
    /// commanded set-points, `ψ − ψd`, `x − xd`, ... against the reference.
    pub errors: [Vec<f64>; 6],
    /// The wrench `[U1..U4]` the actuators applied over `[t_k, t_k+1)`.
    pub wrench: [Vec<f64>; 4],
    /// The rotor speeds behind it, rad/s.
    pub rotor_speeds: [Vec<f64>; 4],
}

impl Signals {
    fn with_capacity(n: usize, dt: f64) -> Self {
        let v = || Vec::with_capacity(n);
        Self {
            dt,
            errors: std::array::from_fn(|_| v()),
            wrench: std::array::from_fn(|_| v()),
            rotor_speeds: std::array::from_fn(|_| v()),
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.errors[0].len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Sample times `t_k = k·dt`.
    pub fn time(&self) -> Vec<f64> {
        (0..self.len()).map(|k| k as f64 * self.dt).collect()
    }
}

/// Everything about one instant of a recorded flight.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Time, s.
    pub time: f64,
    /// The true state (continuous yaw).
    pub truth: Measurement,
    /// What the controller saw at its last control instant.
    pub measurement: Measurement,
    /// The reference.
    pub reference: RefPoint,
    /// Commanded `[φd, θd, ψd]`.
    pub setpoint: [f64; 3],
    /// The wrench the controller asked for.
    pub commanded: Wrench,
    /// The wrench and rotor speeds the actuators applied.
    pub wrench: Wrench,
    /// The rotor speeds, rad/s.
    pub rotor_speeds: [f64; 4],
    /// Tracking errors `[φ, θ, ψ, x, y, z]` as in [`Signals::errors`] (rad, m).
    pub errors: [f64; 6],
}

/// A flown flight.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Flight {
    /// The controller's display name.
    pub controller: String,
    /// The scenario's name.
    pub scenario: String,
    /// The backend's name.
    pub backend: String,
    /// The actuator mode.
    pub actuator: ActuatorMode,
    /// Planned length, s.
    pub duration: f64,
    /// Physics steps flown.
    pub steps: usize,
    /// Why it stopped early, if it did.
    pub stop: Option<StopReason>,
    /// Errors, wrench and rotor speeds at the physics rate.
    pub signals: Signals,
    /// Full samples (empty with [`Record::Off`]).
    pub samples: Vec<Sample>,
}

impl Flight {
    /// Whether the flight ran its whole length.
    pub fn completed(&self) -> bool {
        self.stop.is_none()
    }

    /// Seconds flown.
    pub fn time_flown(&self) -> f64 {
        self.steps as f64 * self.signals.dt
    }

    /// Metrics of the flown part. A flight stopped before its first step has none: its costs
    /// and channel integrals are NaN (not the 0 of an empty integral, which would read as a
    /// perfect flight).
    pub fn metrics(&self, opts: &MetricOptions) -> FlightMetrics {
        let s = &self.signals;
        let mut m = FlightMetrics::compute(&s.errors, &s.wrench, &s.rotor_speeds, s.dt, opts);
        if self.steps == 0 {
            m.cf1 = f64::NAN;
            m.cf2 = f64::NAN;
            for c in &mut m.channels {
                c.ise = f64::NAN;
                c.mse = f64::NAN;
                c.iae = f64::NAN;
            }
        }
        m
    }
}

/// Flies `controller` on `sim` from a reset with `opts.seed`. The controller must have been
/// built for the simulator's nominal parameters and output mode; it is reset first.
pub fn fly(
    sim: &mut Simulator,
    controller: &mut dyn Controller,
    opts: &FlightOptions,
) -> Result<Flight, ControlError> {
    opts.validate()?;
    sim.reset(opts.seed);
    controller.reset();
    let dt = sim.dt();
    let duration = opts.duration.unwrap_or(sim.scenario().duration);
    let n = flight_steps(duration, dt)?;
    let control_dt = dt * opts.control_every as f64;
    // Reserve for the planned flight, but no more than a bound: `n` comes from user input (a
    // very long duration or a tiny step would make the reservation itself fail); longer
    // flights grow their buffers as they go.
    const MAX_RESERVE: usize = 1 << 16;
    let mut signals = Signals::with_capacity(n.min(MAX_RESERVE), dt);
    let mut samples = Vec::new();
    if let Record::Every(every) = opts.record {
        samples.reserve((n / every + 1).min(MAX_RESERVE));
    }
    let stop = &opts.stop;
    let mut out = None;
    let mut measurement = Measurement::default();
    let mut reason = None;
    let mut steps = 0;
    for k in 0..n {
        // POLL_STEPS is a power of two (`is_multiple_of` is newer than the supported Rust).
        if (k as u64 & (Cancel::POLL_STEPS - 1)) == 0 && opts.cancel.is_cancelled() {
            return Err(ControlError::Interrupted);
        }
        let truth = sim.truth();
        let reference = sim.reference();
        if k % opts.control_every == 0 {
            measurement = sim.measure();
            out = Some(controller.control(&measurement, &reference, control_dt));
        }
        let o = out.expect("a control step ran at k = 0");
        let x = truth.outputs();
        let target = [
            o.setpoint[0],
            o.setpoint[1],
            reference.yaw[0],
            reference.position[0],
            reference.position[1],
            reference.position[2],
        ];
        let errors: [f64; 6] = std::array::from_fn(|i| x[i] - target[i]);

        if !truth.is_finite()
            || !errors.iter().all(|e| e.is_finite())
            || !o.wrench.iter().all(|u| u.is_finite())
        {
            reason = Some(StopReason::NonFinite);
            break;
        }
        if let Some(bound) = &stop.max_abs_error {
            if let Some(i) = (0..6).find(|&i| errors[i].abs() > bound[i]) {
                reason = Some(StopReason::ErrorBound {
                    channel: CHANNELS[i].to_string(),
                    value: errors[i],
                });
                break;
            }
        }
        if let Some(max_tilt) = stop.max_tilt {
            let tilt = sim.state().tilt();
            if tilt > max_tilt {
                reason = Some(StopReason::Tilt { tilt });
                break;
            }
        }
        if let Some(max_rate) = stop.max_body_rate {
            let [p, q, r] = truth.body_rates;
            let rate = (p * p + q * q + r * r).sqrt();
            if rate > max_rate {
                reason = Some(StopReason::BodyRate { rate });
                break;
            }
        }

        let applied = sim.step(o.command);
        steps = k + 1;
        for (signal, e) in signals.errors.iter_mut().zip(errors) {
            signal.push(e);
        }
        for i in 0..4 {
            signals.wrench[i].push(applied.wrench[i]);
            signals.rotor_speeds[i].push(applied.rotor_speeds[i]);
        }
        if let Record::Every(every) = opts.record {
            if k % every == 0 {
                samples.push(Sample {
                    time: truth.time,
                    truth,
                    measurement,
                    reference,
                    setpoint: o.setpoint,
                    commanded: o.wrench,
                    wrench: applied.wrench,
                    rotor_speeds: applied.rotor_speeds,
                    errors,
                });
            }
        }
        if let (Some(max), Some(speed)) = (stop.max_impact_speed, sim.touchdown_speed()) {
            if speed > max {
                reason = Some(StopReason::GroundImpact { speed });
                break;
            }
        }
    }
    Ok(Flight {
        controller: controller.name().to_string(),
        scenario: sim.scenario().name.clone(),
        backend: sim.plant().kind().name().to_string(),
        actuator: sim.config().actuator.mode,
        duration,
        steps,
        stop: reason,
        signals,
        samples,
    })
}

/// The simulator of the paper's flights (as the reproduction and the tuner fly them): 1 kHz
/// physics, ideal wrench actuation, Table 1's vehicle, no ground collider (the paper's model
/// has no ground reaction), on `backend`.
pub fn paper_sim(backend: BackendKind) -> SimConfig {
    let mut sim = SimConfig::default();
    sim.plant.backend = backend;
    sim.plant.ground = false;
    sim
}

pub use quadsmc_env::limits::{MAX_FLIGHT_SAMPLES, MAX_FLIGHT_STEPS};

/// Physics steps of a flight of `duration` s at step `dt`: the duration rounded to the nearest
/// whole step (so a flight lasts `steps × dt`), at least one (an empty flight would score a
/// perfect cost without flying) and at most [`MAX_FLIGHT_STEPS`].
pub fn flight_steps(duration: f64, dt: f64) -> Result<usize, ControlError> {
    positive("duration", duration)?;
    let n = (duration / dt).round();
    if n < 1.0 {
        return Err(ControlError::invalid(
            "duration",
            format!(
                "{duration} s is shorter than one physics step ({dt} s): the flight would be empty"
            ),
        ));
    }
    if n > MAX_FLIGHT_STEPS {
        return Err(ControlError::invalid(
            "duration",
            format!(
                "{duration} s at {} Hz is {n:.3e} physics steps, more than the {MAX_FLIGHT_STEPS:.0e} a flight can record",
                1.0 / dt
            ),
        ));
    }
    Ok(n as usize)
}

/// Rejects a flight of `seconds` at physics step `dt` (s), keeping a full sample every
/// `record_every` steps, that would be too long to record ([`MAX_FLIGHT_STEPS`],
/// [`MAX_FLIGHT_SAMPLES`]).
pub fn check_flight_size(
    seconds: f64,
    dt: f64,
    record_every: Option<usize>,
) -> Result<(), ControlError> {
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(ControlError::invalid(
            "duration",
            format!("must be finite and > 0, got {seconds}"),
        ));
    }
    let steps = flight_steps(seconds, dt)? as f64;
    if let Some(every) = record_every.filter(|e| *e > 0) {
        if steps / every as f64 > MAX_FLIGHT_SAMPLES {
            return Err(ControlError::invalid(
                "record_every",
                format!(
                    "{:.3e} samples (every {every} of {steps:.3e} steps) is more than the {MAX_FLIGHT_SAMPLES:.0e} a flight keeps",
                    steps / every as f64
                ),
            ));
        }
    }
    Ok(())
}

/// One flight to fly: simulator settings, scenario, controller and options.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FlightJob {
    /// Simulator settings.
    pub sim: SimConfig,
    /// The flight.
    pub scenario: Scenario,
    /// The controller.
    pub controller: ControllerSpec,
    /// Rates, recording, stop conditions, seed, duration.
    #[serde(default)]
    pub options: FlightOptions,
}

impl FlightJob {
    /// A job with default options.
    pub fn new(sim: SimConfig, scenario: Scenario, controller: ControllerSpec) -> Self {
        Self {
            sim,
            scenario,
            controller,
            options: FlightOptions::default(),
        }
    }

    /// Builds the simulator and the controller (nominal parameters, scenario ε, the options' or
    /// the actuator's output mode) and flies.
    pub fn fly(&self) -> Result<Flight, ControlError> {
        let mut sim = Simulator::new(self.sim, self.scenario.clone())?;
        let output = self
            .options
            .output
            .unwrap_or_else(|| OutputMode::for_actuator(&self.sim.actuator));
        let mut controller = self
            .controller
            .build(sim.nominal_params(), &self.scenario, output)?;
        fly(&mut sim, controller.as_mut(), &self.options)
    }

    /// [`check_flight_size`] for this job: refuses flights whose signals would not fit in
    /// memory.
    pub fn check_size(&self) -> Result<(), ControlError> {
        let seconds = self.options.duration.unwrap_or(self.scenario.duration);
        let every = match self.options.record {
            Record::Every(k) => Some(k),
            Record::Off => None,
        };
        check_flight_size(seconds, self.sim.physics_dt, every)
    }
}

/// Flies independent jobs in parallel (rayon) and returns the results in the jobs' order.
/// Each flight is deterministic on its own, so the output does not depend on the thread count.
pub fn fly_batch(jobs: &[FlightJob]) -> Vec<Result<Flight, ControlError>> {
    fly_batch_map(jobs, |f| f)
}

/// Like [`fly_batch`] but reduces each flight with `map` on its worker thread (e.g. to its
/// metrics), so that a large batch does not hold every flight's signals at once.
pub fn fly_batch_map<T, F>(jobs: &[FlightJob], map: F) -> Vec<Result<T, ControlError>>
where
    T: Send,
    F: Fn(Flight) -> T + Sync,
{
    jobs.par_iter()
        .map(|job| {
            if job.options.cancel.is_cancelled() {
                return Err(ControlError::Interrupted);
            }
            job.fly().map(&map)
        })
        .collect()
}

/// Refuses a batch that would not fit in memory: more than [`MAX_BATCH_FLIGHTS`] jobs, a job
/// too long to record ([`FlightJob::check_size`], the error prefixed with its index) or more
/// than [`MAX_BATCH_STEPS`] physics steps in all.
pub fn check_batch_size(jobs: &[FlightJob]) -> Result<(), ControlError> {
    at_most("jobs", jobs.len(), MAX_BATCH_FLIGHTS)?;
    let mut total = 0.0;
    for (i, job) in jobs.iter().enumerate() {
        job.check_size().map_err(|e| match e {
            ControlError::Invalid(f) => {
                ControlError::invalid(format!("jobs[{i}].{}", f.field), f.reason)
            }
            e => e,
        })?;
        total += job.options.duration.unwrap_or(job.scenario.duration) / job.sim.physics_dt;
    }
    if total > MAX_BATCH_STEPS {
        return Err(ControlError::invalid(
            "jobs",
            format!("{total:.3e} physics steps in all, more than the {MAX_BATCH_STEPS:.0e} a batch can hold"),
        ));
    }
    Ok(())
}
