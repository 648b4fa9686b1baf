//! The closed-loop runner: a controller flies a scenario on the simulator.
//!
//! Each physics step `k` (time `t_k = k·dt`): if `k` is a control instant the controller gets the
//! (noisy) measurement and the reference and returns a command, which is then held
//! (zero-order hold) until the next control instant; the errors of `t_k` are taken from the true
//! state; the simulator steps. Early-stop checks run on the state at `t_k` and after each step.

use quadsmc_env::limits::{at_most, count, MAX_BATCH_FLIGHTS, MAX_BATCH_STEPS, MAX_SUBSTEPS};
use quadsmc_env::{BackendKind, Cancel, Measurement, Scenario, SimConfig, Simulator};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::cascade::allocation::OutputMode;
use crate::controller::Controller;
use crate::error::{positive, ControlError};
use crate::sliding_mode::model::CHANNELS;
use crate::spec::ControllerSpec;

// What a flight keeps and why it stops, re-exported: `runner::Flight`, `runner::StopConditions`
// and the rest are the paths front ends and users have always named them by.
pub use super::record::{Flight, Record, Sample, Signals};
pub use super::stop::{StopConditions, StopReason, RUNAWAY_BODY_RATE};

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
