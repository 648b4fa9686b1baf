//! `fly`: the full closed loop (scenario, controller, simulator) in Rust, numpy arrays out.

use std::collections::BTreeMap;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use quadsmc_controllers::{
    Flight, FlightJob, FlightOptions, MetricOptions, Record, StopConditions,
};
use quadsmc_env::{ActuatorMode, BackendKind, SimConfig};
use serde::Serialize;

use crate::config::{apply_params, from_dict, scenario_with};
use crate::errors::{catch, config_error, invalid, panic_error};
use crate::policy::{control_error, controller_spec};

/// A serde value as a Python object (through JSON).
pub fn to_py<'py, T: Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| invalid("result", e))?;
    py.import("json")?.call_method1("loads", (text,))
}

fn columns<'py, const K: usize>(
    py: Python<'py>,
    cols: &[Vec<f64>; K],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let n = cols[0].len();
    let flat: Vec<f64> = (0..n)
        .flat_map(|k| cols.iter().map(move |c| c[k]))
        .collect();
    PyArray1::from_vec(py, flat).reshape([n, K])
}

fn rows<'py, const K: usize>(
    py: Python<'py>,
    items: impl Iterator<Item = [f64; K]>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = items.flatten().collect();
    let n = flat.len() / K;
    PyArray1::from_vec(py, flat).reshape([n, K])
}

/// A flight as a dict of numpy arrays and plain values.
pub fn flight_dict<'py>(
    py: Python<'py>,
    f: &Flight,
    metrics: Option<&MetricOptions>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("controller", &f.controller)?;
    d.set_item("scenario", &f.scenario)?;
    d.set_item("backend", &f.backend)?;
    d.set_item(
        "actuator",
        match f.actuator {
            ActuatorMode::Wrench => "wrench",
            ActuatorMode::RotorSpeeds => "rotor_speeds",
        },
    )?;
    d.set_item("duration", f.duration)?;
    d.set_item("steps", f.steps)?;
    d.set_item("completed", f.completed())?;
    d.set_item("time_flown", f.time_flown())?;
    match &f.stop {
        Some(s) => d.set_item("stop", to_py(py, s)?)?,
        None => d.set_item("stop", py.None())?,
    }
    let s = &f.signals;
    d.set_item("dt", s.dt)?;
    d.set_item("time", PyArray1::from_vec(py, s.time()))?;
    d.set_item("errors", columns(py, &s.errors)?)?;
    d.set_item("wrench", columns(py, &s.wrench)?)?;
    d.set_item("rotor_speeds", columns(py, &s.rotor_speeds)?)?;
    match metrics {
        Some(opts) => d.set_item("metrics", to_py(py, &f.metrics(opts))?)?,
        None => d.set_item("metrics", py.None())?,
    }
    if !f.samples.is_empty() {
        let smp = &f.samples;
        let sd = PyDict::new(py);
        sd.set_item("time", PyArray1::from_iter(py, smp.iter().map(|x| x.time)))?;
        sd.set_item("position", rows(py, smp.iter().map(|x| x.truth.position))?)?;
        sd.set_item("velocity", rows(py, smp.iter().map(|x| x.truth.velocity))?)?;
        sd.set_item("euler", rows(py, smp.iter().map(|x| x.truth.euler))?)?;
        sd.set_item(
            "body_rates",
            rows(py, smp.iter().map(|x| x.truth.body_rates))?,
        )?;
        sd.set_item(
            "measured_position",
            rows(py, smp.iter().map(|x| x.measurement.position))?,
        )?;
        sd.set_item(
            "ref_position",
            rows(py, smp.iter().map(|x| x.reference.position))?,
        )?;
        sd.set_item(
            "ref_yaw",
            PyArray1::from_iter(py, smp.iter().map(|x| x.reference.yaw[0])),
        )?;
        sd.set_item("setpoint", rows(py, smp.iter().map(|x| x.setpoint))?)?;
        sd.set_item("commanded", rows(py, smp.iter().map(|x| x.commanded))?)?;
        d.set_item("samples", sd)?;
    } else {
        d.set_item("samples", py.None())?;
    }
    Ok(d)
}

/// Largest number of physics steps one flight records (its signals take 112 bytes a step:
/// 5.6 GB at the limit, almost 14 h at 1 kHz). Longer flights would exhaust memory, and a failed
/// allocation aborts the process instead of raising.
pub const MAX_FLIGHT_STEPS: f64 = 5e7;
/// Largest number of full samples one flight keeps (about 400 bytes each).
pub const MAX_FLIGHT_SAMPLES: f64 = 5e6;

/// Rejects flights too long to record (see [`MAX_FLIGHT_STEPS`]).
pub fn check_flight_size(seconds: f64, dt: f64, record_every: Option<usize>) -> PyResult<()> {
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(invalid(
            "duration",
            format!("must be finite and > 0, got {seconds}"),
        ));
    }
    let steps = seconds / dt;
    if steps > MAX_FLIGHT_STEPS {
        return Err(invalid(
            "duration",
            format!(
                "{seconds} s at {} Hz is {steps:.3e} physics steps, more than the {MAX_FLIGHT_STEPS:.0e} a flight can record",
                1.0 / dt
            ),
        ));
    }
    if let Some(every) = record_every.filter(|e| *e > 0) {
        if steps / every as f64 > MAX_FLIGHT_SAMPLES {
            return Err(invalid(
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

/// The simulator settings of a flight.
#[allow(clippy::too_many_arguments)]
pub fn sim_config(
    backend: &str,
    physics_hz: f64,
    actuator: &str,
    omega_max: Option<f64>,
    motor_time_constant: Option<f64>,
    params: Option<BTreeMap<String, f64>>,
    ground: bool,
) -> PyResult<SimConfig> {
    let mut sim = SimConfig::default();
    if !(physics_hz.is_finite() && physics_hz > 0.0) {
        return Err(invalid(
            "physics_hz",
            format!("must be finite and > 0, got {physics_hz}"),
        ));
    }
    sim.physics_dt = 1.0 / physics_hz;
    sim.plant.backend = backend.parse::<BackendKind>().map_err(config_error)?;
    sim.plant.ground = ground;
    sim.actuator.mode = actuator.parse::<ActuatorMode>().map_err(config_error)?;
    if let Some(w) = omega_max {
        sim.actuator.omega_max = w;
    }
    sim.actuator.motor_time_constant = motor_time_constant;
    apply_params(&mut sim.nominal, params)?;
    sim.validate().map_err(config_error)?;
    Ok(sim)
}

fn stop_conditions(stop: Option<&Bound<'_, PyAny>>) -> PyResult<StopConditions> {
    let Some(s) = stop.filter(|s| !s.is_none()) else {
        return Ok(StopConditions::none());
    };
    if let Ok(name) = s.extract::<String>() {
        return match name.as_str() {
            "none" => Ok(StopConditions::none()),
            "divergence" => Ok(StopConditions::divergence()),
            _ => Err(PyValueError::new_err(format!(
                "unknown stop `{name}` (expected \"none\", \"divergence\" or a dict with max_abs_error, max_tilt, max_impact_speed)"
            ))),
        };
    }
    from_dict(s, "stop")
}

/// Flies one job (a dict in `FlightJob`'s JSON form, as `flight_job` builds it) in Rust with the
/// GIL released and returns the flight: signals at the physics rate (`time`, `errors` `(n, 6)`
/// in `[φ, θ, ψ, x, y, z]`, `wrench`, `rotor_speeds`), `metrics` (`"full"`, `"cheap"` or
/// `"none"`), the stop reason, and with `record_every` full `samples`.
#[pyfunction]
#[pyo3(signature = (job, *, metrics = "full"))]
pub fn fly_job<'py>(
    py: Python<'py>,
    job: &Bound<'py, PyAny>,
    metrics: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let job: FlightJob = from_dict(job, "job")?;
    check_job_size(&job)?;
    let metric_opts = metric_options(metrics, true)?;
    let flight = py
        .detach(|| catch(|| job.fly()))
        .map_err(|m| panic_error("fly()", &m))?
        .map_err(control_error)?;
    flight_dict(py, &flight, metric_opts.as_ref())
}

/// `"full"`, `"cheap"` (no chattering figures) or, where allowed, `"none"`.
fn metric_options(metrics: &str, allow_none: bool) -> PyResult<Option<MetricOptions>> {
    match metrics {
        "full" => Ok(Some(MetricOptions::default())),
        "cheap" => Ok(Some(MetricOptions::cheap())),
        "none" if allow_none => Ok(None),
        _ => Err(PyValueError::new_err(format!(
            "unknown metrics `{metrics}` (expected \"full\", \"cheap\"{})",
            if allow_none { " or \"none\"" } else { "" }
        ))),
    }
}

/// Refuses flights whose time series would not fit in memory (an allocation failure aborts).
fn check_job_size(job: &FlightJob) -> PyResult<()> {
    let seconds = job.options.duration.unwrap_or(job.scenario.duration);
    let every = match job.options.record {
        Record::Every(k) => Some(k),
        Record::Off => None,
    };
    check_flight_size(seconds, job.sim.physics_dt, every)
}

/// The job `fly` would fly with these arguments, as a dict (its JSON form), for `fly_batch`.
#[pyfunction]
#[pyo3(signature = (
    scenario = None,
    controller = "msmc",
    *,
    gains = None,
    backend = "rapier",
    physics_hz = 1000.0,
    control_hz = None,
    actuator = "wrench",
    omega_max = None,
    motor_time_constant = None,
    duration = None,
    seed = 0,
    record_every = None,
    stop = None,
    params = None,
    plant_params = None,
    noise = None,
    ground = true,
    metrics = "full",
))]
#[allow(clippy::too_many_arguments)]
pub fn flight_job<'py>(
    py: Python<'py>,
    scenario: Option<&Bound<'py, PyAny>>,
    controller: &str,
    gains: Option<&Bound<'py, PyAny>>,
    backend: &str,
    physics_hz: f64,
    control_hz: Option<f64>,
    actuator: &str,
    omega_max: Option<f64>,
    motor_time_constant: Option<f64>,
    duration: Option<f64>,
    seed: u64,
    record_every: Option<usize>,
    stop: Option<&Bound<'py, PyAny>>,
    params: Option<BTreeMap<String, f64>>,
    plant_params: Option<BTreeMap<String, f64>>,
    noise: Option<&Bound<'py, PyAny>>,
    ground: bool,
    metrics: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let scenario = scenario_with(scenario, noise, plant_params)?;
    let sim = sim_config(
        backend,
        physics_hz,
        actuator,
        omega_max,
        motor_time_constant,
        params,
        ground,
    )?;
    let control_every = match control_hz {
        None => 1,
        Some(hz) => quadsmc_env::substeps_for(physics_hz, hz).map_err(config_error)?,
    };
    // Validated here so a bad name fails when the job is built, not when it flies.
    metric_options(metrics, true)?;
    let seconds = duration.unwrap_or(scenario.duration);
    check_flight_size(seconds, sim.physics_dt, record_every)?;
    let spec = controller_spec(controller, gains, &sim.nominal)?;
    let job = FlightJob {
        sim,
        scenario,
        controller: spec,
        options: FlightOptions {
            control_every,
            record: record_every.map_or(Record::Off, Record::Every),
            stop: stop_conditions(stop)?,
            seed,
            duration,
            output: None,
        },
    };
    job.options.validate().map_err(control_error)?;
    to_py(py, &job)
}

/// Flies many jobs (dicts in `FlightJob`'s JSON form) in parallel with the GIL released; the
/// results keep the jobs' order. `metrics` as in `fly`; the signals are dropped unless
/// `signals=True`.
#[pyfunction]
#[pyo3(signature = (jobs, *, metrics = "full", signals = false))]
pub fn fly_batch<'py>(
    py: Python<'py>,
    jobs: &Bound<'py, PyList>,
    metrics: &str,
    signals: bool,
) -> PyResult<Bound<'py, PyList>> {
    let jobs: Vec<FlightJob> = jobs
        .iter()
        .enumerate()
        .map(|(i, j)| from_dict(&j, &format!("jobs[{i}]")))
        .collect::<PyResult<_>>()?;
    for job in &jobs {
        check_job_size(job)?;
    }
    let opts = metric_options(metrics, false)?.expect("\"none\" refused");
    let results = py
        .detach(|| {
            catch(|| {
                quadsmc_controllers::fly_batch_map(&jobs, |mut f| {
                    let m = f.metrics(&opts);
                    if !signals {
                        f.signals = Default::default();
                        f.samples.clear();
                    }
                    (f, m)
                })
            })
        })
        .map_err(|m| panic_error("fly_batch()", &m))?;
    let out = PyList::empty(py);
    for r in results {
        let (f, m) = r.map_err(control_error)?;
        let d = flight_dict(py, &f, None)?;
        d.set_item("metrics", to_py(py, &m)?)?;
        out.append(d)?;
    }
    Ok(out)
}
