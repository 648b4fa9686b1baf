//! `quadsmc.control.flight`: the full closed loop (scenario, controller, simulator) in Rust, numpy
//! arrays out.

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use quadsmc_controllers::{
    Flight, FlightJob, FlightMetrics, FlyOptions, MetricOptions, MetricsChoice,
};
use quadsmc_env::ActuatorMode;

use crate::convert::{columns, scenario_or_hover};
use crate::error::{detached, guard, interruptible, Error, Result};
use crate::options::to_py;
use crate::options::{from_py, options, Keywords};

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

/// Flies one job (a dict in `FlightJob`'s JSON form, as `flight_job` builds it) in Rust with the
/// GIL released and returns the flight: signals at the physics rate (`time`, `errors` `(n, 6)`
/// in `[φ, θ, ψ, x, y, z]`, `wrench`, `rotor_speeds`), `metrics` (`"full"`, `"cheap"` or
/// `"none"`), the stop reason, and with `record_every` full `samples`.
#[pyfunction]
#[pyo3(signature = (job, *, metrics = None))]
pub fn fly_job<'py>(
    py: Python<'py>,
    job: &Bound<'py, PyAny>,
    metrics: Option<&Bound<'py, PyAny>>,
) -> Result<Bound<'py, PyDict>> {
    let job: FlightJob = from_py(job, "job")?;
    job.check_size()?;
    let metric_opts = match metrics {
        Some(m) => metric_options(m, true)?,
        None => MetricsChoice::Full.options(),
    };
    let flight = interruptible(py, "fly()", |cancel| {
        let mut job = job;
        job.options.cancel = cancel;
        Ok(job.fly()?)
    })?;
    flight_dict(py, &flight, metric_opts.as_ref())
}

/// `"full"`, `"cheap"` (no chattering figures) or, where allowed, `"none"` ([`MetricsChoice`]).
fn metric_options(metrics: &Bound<'_, PyAny>, allow_none: bool) -> Result<Option<MetricOptions>> {
    let choice: MetricsChoice = from_py(metrics, "metrics")?;
    if choice == MetricsChoice::None && !allow_none {
        return Err(Error::invalid(
            "metrics",
            "\"none\" is not allowed here (expected \"full\" or \"cheap\")",
        ));
    }
    Ok(choice.options())
}

/// The keywords of `flight_job(scenario, **kwargs)`: [`FlyOptions`]' fields, the simulator's
/// at the top level.
pub const FLY_KEYWORDS: Keywords<'static> = Keywords {
    what: "flight_job()",
    known: &FlyOptions::KEYWORDS,
    sections: &[("sim", &FlyOptions::SIM_KEYWORDS)],
};

/// The job `fly` would fly with these arguments ([`FlyOptions`]: defaults, units and ranges
/// there), as a dict (its JSON form), for `fly_job` and `fly_batch`.
#[pyfunction]
#[pyo3(signature = (scenario = None, **kwargs))]
pub fn flight_job<'py>(
    py: Python<'py>,
    scenario: Option<&Bound<'py, PyAny>>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> Result<Bound<'py, PyAny>> {
    guard("flight_job()", || {
        let opts: FlyOptions = options(kwargs, &FLY_KEYWORDS)?;
        let job = opts.build(scenario_or_hover(scenario)?)?;
        to_py(py, &job)
    })
}

/// Flies many jobs (dicts in `FlightJob`'s JSON form) in parallel with the GIL released; the
/// results keep the jobs' order. `metrics` as in `fly`; the signals are dropped unless
/// `signals=True`.
#[pyfunction]
#[pyo3(signature = (jobs, *, metrics = None, signals = false))]
pub fn fly_batch<'py>(
    py: Python<'py>,
    jobs: &Bound<'py, PyList>,
    metrics: Option<&Bound<'py, PyAny>>,
    signals: bool,
) -> Result<Bound<'py, PyList>> {
    let jobs: Vec<FlightJob> = jobs
        .iter()
        .enumerate()
        .map(|(i, j)| from_py(&j, &format!("jobs[{i}]")))
        .collect::<Result<_>>()?;
    quadsmc_controllers::check_batch_size(&jobs)?;
    let opts = match metrics {
        Some(m) => metric_options(m, false)?.expect("\"none\" refused"),
        None => MetricOptions::default(),
    };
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
#[pyo3(signature = (errors, wrench, rotor_speeds, dt, *, metrics = None))]
pub fn metrics_of<'py>(
    py: Python<'py>,
    errors: &Bound<'py, PyAny>,
    wrench: &Bound<'py, PyAny>,
    rotor_speeds: &Bound<'py, PyAny>,
    dt: f64,
    metrics: Option<&Bound<'py, PyAny>>,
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
    let opts = match metrics {
        Some(m) => metric_options(m, false)?.expect("\"none\" refused"),
        None => MetricOptions::default(),
    };
    let m = detached(py, "metrics_of()", || {
        Ok(quadsmc_controllers::FlightMetrics::compute(
            &e, &w, &r, dt, &opts,
        ))
    })?;
    to_py(py, &m)
}
