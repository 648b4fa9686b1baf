//! `quadsmc.flight`: the full closed loop (scenario, controller, simulator) in Rust, numpy
//! arrays out.

use std::collections::BTreeMap;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use quadsmc_controllers::{
    check_flight_size, Flight, FlightJob, FlightMetrics, FlightOptions, MetricOptions, Record,
    StopConditions,
};
use quadsmc_env::{control_substeps, ActuatorMode, SimOptions};

use crate::controllers::controller_spec;
use crate::convert::{from_dict, scenario_with, to_py};
use crate::error::{detached, guard, interruptible, Error, Result};

pub(crate) fn columns<'py, const K: usize>(
    py: Python<'py>,
    cols: &[Vec<f64>; K],
) -> Result<Bound<'py, PyArray2<f64>>> {
    let n = cols[0].len();
    let flat: Vec<f64> = (0..n)
        .flat_map(|k| cols.iter().map(move |c| c[k]))
        .collect();
    Ok(PyArray1::from_vec(py, flat).reshape([n, K])?)
}

fn rows<'py, const K: usize>(
    py: Python<'py>,
    items: impl Iterator<Item = [f64; K]>,
) -> Result<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = items.flatten().collect();
    let n = flat.len() / K;
    Ok(PyArray1::from_vec(py, flat).reshape([n, K])?)
}

/// Metrics as a dict. JSON has no NaN or infinity (the conversion would make them `None`), so
/// the non-finite figures are put back as floats and named in `non_finite` (empty when every
/// figure is finite): a diverged flight's CF1 is `inf` or `nan`, not `None`.
pub fn metrics_dict<'py>(py: Python<'py>, m: &FlightMetrics) -> Result<Bound<'py, PyAny>> {
    let d = to_py(py, m)?;
    let mut bad: Vec<String> = Vec::new();
    for (name, v) in [
        ("cf1", m.cf1),
        ("cf2", m.cf2),
        ("rotor_peak", m.rotor_peak),
        ("chattering_index", m.chattering_index),
    ] {
        if !v.is_finite() {
            d.set_item(name, v)?;
            bad.push(name.to_string());
        }
    }
    let channels = d.get_item("channels")?;
    for (i, c) in m.channels.iter().enumerate() {
        for (name, v) in [
            ("ise", c.ise),
            ("mse", c.mse),
            ("iae", c.iae),
            ("max_abs", c.max_abs),
            ("final_abs", c.final_abs),
        ] {
            if !v.is_finite() {
                channels.get_item(i)?.set_item(name, v)?;
                bad.push(format!("channels[{i}].{name}"));
            }
        }
    }
    d.set_item("non_finite", bad)?;
    Ok(d)
}

/// A flight as a dict of numpy arrays and plain values.
pub fn flight_dict<'py>(
    py: Python<'py>,
    f: &Flight,
    metrics: Option<&MetricOptions>,
) -> Result<Bound<'py, PyDict>> {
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
        Some(opts) => d.set_item("metrics", metrics_dict(py, &f.metrics(opts))?)?,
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

fn stop_conditions(stop: Option<&Bound<'_, PyAny>>) -> Result<StopConditions> {
    let Some(s) = stop.filter(|s| !s.is_none()) else {
        return Ok(StopConditions::none());
    };
    if let Ok(name) = s.extract::<String>() {
        return match name.as_str() {
            "none" => Ok(StopConditions::none()),
            "divergence" => Ok(StopConditions::divergence()),
            "runaway" => Ok(StopConditions::runaway()),
            _ => Err(Error::value(format!(
                "unknown stop `{name}` (expected \"none\", \"divergence\", \"runaway\" or a dict with max_abs_error, max_tilt, max_impact_speed, max_body_rate)"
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
) -> Result<Bound<'py, PyDict>> {
    let job: FlightJob = from_dict(job, "job")?;
    job.check_size()?;
    let metric_opts = metric_options(metrics, true)?;
    let flight = interruptible(py, "fly()", |cancel| {
        let mut job = job;
        job.options.cancel = cancel;
        Ok(job.fly()?)
    })?;
    flight_dict(py, &flight, metric_opts.as_ref())
}

/// `"full"`, `"cheap"` (no chattering figures) or, where allowed, `"none"`.
fn metric_options(metrics: &str, allow_none: bool) -> Result<Option<MetricOptions>> {
    match metrics {
        "full" => Ok(Some(MetricOptions::default())),
        "cheap" => Ok(Some(MetricOptions::cheap())),
        "none" if allow_none => Ok(None),
        _ => Err(Error::value(format!(
            "unknown metrics `{metrics}` (expected \"full\", \"cheap\"{})",
            if allow_none { " or \"none\"" } else { "" }
        ))),
    }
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
) -> Result<Bound<'py, PyAny>> {
    guard("flight_job()", || {
        let scenario = scenario_with(scenario, noise, plant_params)?;
        let sim = SimOptions {
            backend: backend.parse()?,
            physics_hz,
            actuator: actuator.parse::<ActuatorMode>()?,
            omega_max,
            motor_time_constant,
            params: params.unwrap_or_default(),
            ground,
        }
        .build()?;
        let control_every = match control_hz {
            None => 1,
            Some(hz) => control_substeps(physics_hz, hz)?,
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
                cancel: Default::default(),
            },
        };
        job.options.validate()?;
        to_py(py, &job)
    })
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
) -> Result<Bound<'py, PyList>> {
    let jobs: Vec<FlightJob> = jobs
        .iter()
        .enumerate()
        .map(|(i, j)| from_dict(&j, &format!("jobs[{i}]")))
        .collect::<Result<_>>()?;
    quadsmc_controllers::check_batch_size(&jobs)?;
    let opts = metric_options(metrics, false)?.expect("\"none\" refused");
    let results = interruptible(py, "fly_batch()", |cancel| {
        let mut jobs = jobs;
        for job in &mut jobs {
            job.options.cancel = cancel;
        }
        Ok(quadsmc_controllers::fly_batch_map(&jobs, |mut f| {
            let m = f.metrics(&opts);
            if !signals {
                f.signals = Default::default();
                f.samples.clear();
            }
            (f, m)
        }))
    })?;
    let out = PyList::empty(py);
    for r in results {
        let (f, m) = r?;
        let d = flight_dict(py, &f, None)?;
        d.set_item("metrics", metrics_dict(py, &m)?)?;
        out.append(d)?;
    }
    Ok(out)
}

/// `(n, K)` float64 array → K columns, refusing other shapes.
fn read_columns<const K: usize>(a: &Bound<'_, PyAny>, name: &str) -> Result<[Vec<f64>; K]> {
    let arr = a
        .cast::<PyArray2<f64>>()
        .map_err(|_| Error::value(format!("{name} must be a float64 array of shape (n, {K})")))?;
    let ro = arr.readonly();
    let view = ro.as_array();
    if view.ncols() != K {
        return Err(Error::value(format!(
            "{name} must have shape (n, {K}), got {:?}",
            view.shape()
        )));
    }
    Ok(std::array::from_fn(|j| view.column(j).to_vec()))
}

/// The flight metrics (as `fly` reports them) of signals recorded elsewhere (e.g. the env's
/// physics-rate `recording()`): `errors` `(n, 6)` in `[φ, θ, ψ, x, y, z]`, `wrench` and
/// `rotor_speeds` `(n, 4)`, sampled every `dt` seconds.
#[pyfunction]
#[pyo3(signature = (errors, wrench, rotor_speeds, dt, *, metrics = "full"))]
pub fn metrics_of<'py>(
    py: Python<'py>,
    errors: &Bound<'py, PyAny>,
    wrench: &Bound<'py, PyAny>,
    rotor_speeds: &Bound<'py, PyAny>,
    dt: f64,
    metrics: &str,
) -> Result<Bound<'py, PyAny>> {
    let e = read_columns::<6>(errors, "errors")?;
    let w = read_columns::<4>(wrench, "wrench")?;
    let r = read_columns::<4>(rotor_speeds, "rotor_speeds")?;
    let n = e[0].len();
    if n == 0 || w[0].len() != n || r[0].len() != n {
        return Err(Error::value(format!(
            "errors, wrench and rotor_speeds need the same number of rows (> 0), got {n}, {}, {}",
            w[0].len(),
            r[0].len()
        )));
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::value(format!("dt must be finite and > 0, got {dt}")));
    }
    let opts = metric_options(metrics, false)?.expect("none refused");
    let m = detached(py, "metrics_of()", || {
        Ok(quadsmc_controllers::FlightMetrics::compute(
            &e, &w, &r, dt, &opts,
        ))
    })?;
    to_py(py, &m)
}
