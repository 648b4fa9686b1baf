//! `quadsmc._core`: the native module of the `quadsmc` Python package.
//!
//! A thin layer over `quadsmc-env` and `quadsmc-controllers`: every domain rule lives there;
//! here are only Python ↔ Rust conversions, one file per Python module it serves:
//!
//! * [`envs`]: `EnvConfig` and `Env` (`quadsmc.gym.env`);
//! * [`vector`]: `VecEnv` (`quadsmc.gym.vector`);
//! * [`controllers`]: `Controller` (`quadsmc.control.controllers`);
//! * [`flight`]: `fly_job`, `flight_job`, `fly_batch`, `metrics_of` (`quadsmc.control.flight`, `quadsmc.rl`);
//! * [`tuning`]: `tune`, `evaluate_batch` (`quadsmc.control.tuning`, `quadsmc.distributed`);
//! * [`reproduce`]: `reproduce` (`quadsmc.paper.report`);
//! * [`bench`]: `bench_native`, `bench_workload` (`quadsmc.perf`: the throughput harness);
//! * here: `scenario_json`, `seed`, `default_params`, `sample_wind` (`quadsmc`);
//! * [`options`]: the serde bridge that turns keyword arguments into the core's option structs
//!   (`EnvOptions`, `FlyOptions`, `TuneOptions`, `ReproduceOptions`: every default, unit, range
//!   and check is there); [`convert`]: the other conversions they share; [`error`]: the one
//!   error type (core errors as `ValueError`, panics as `RuntimeError`) and the helpers that
//!   catch panics (`guard`), release the GIL (`detached`) and turn Ctrl-C into a cancel
//!   (`interruptible`).
//!
//! Dependencies point one way: the module files use [`convert`], [`options`] and [`error`]
//! (`convert` uses `options`, `options` only `error`; `controllers`, `vector` and `bench` use
//! `envs`' `EnvConfig`), never each other in a ring.
//!
//! The Gymnasium classes, rendering and the CLI are Python (`python/quadsmc/`).

use pyo3::prelude::*;

mod bench;
mod controllers;
mod convert;
mod envs;
mod error;
mod flight;
mod options;
mod pool;
mod reproduce;
mod tuning;
mod vector;

use numpy::PyArrayMethods;
use quadsmc_env::{
    wind, ActionMode, BackendKind, QuadParams, Scenario, WindOverride, ACT_DIM, OBS_DIM,
    OBS_DIM_WIND,
};

/// The error channels of the env's `info["errors"]` and episode metrics, `[e_x, e_y, e_z, e_ψ]`,
/// named in the one channel vocabulary ([`quadsmc_controllers::CHANNELS`]: φ θ ψ x y z).
const ENV_CHANNELS: [&str; 4] = {
    let c = quadsmc_controllers::CHANNELS;
    [c[3], c[4], c[5], c[2]]
};

/// A scenario (preset name, `.json`/`.toml` path or dict) as JSON text in the file format.
#[pyfunction]
fn scenario_json(scenario: &Bound<'_, PyAny>) -> error::Result<String> {
    let s = convert::scenario_from_py(scenario)?;
    serde_json::to_string_pretty(&s).map_err(|e| error::Error::invalid("scenario", e))
}

/// The wind of `spec` at `times` as a flight seeded with `seed` sees it: an `(n, 3)` float64
/// array, inertial m/s. `spec` is what the `wind=` option takes (a dict with `model`, an
/// intensity's name, or `"off"`/`False`: calm air, zeros); the core validates the spec and the
/// times (`quadsmc_env::wind::sample`), and errors name `wind.*` or `times[i]`.
#[pyfunction]
#[pyo3(signature = (spec, times, seed = None))]
fn sample_wind<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyAny>,
    times: &Bound<'py, PyAny>,
    seed: Option<&Bound<'py, PyAny>>,
) -> error::Result<Bound<'py, numpy::PyArray2<f64>>> {
    let spec: WindOverride = options::from_py(spec, "wind")?;
    let times = convert::float_vector(times, "times")?;
    // `None` is the default seed, 0, as for a flight's `seed` keyword.
    let seed = convert::seed_from_py(seed)?.unwrap_or(0);
    let rows = error::detached(py, "sample_wind()", || match spec.spec()? {
        Some(spec) => Ok(wind::sample(&spec, &times, seed)?),
        None => Ok(vec![[0.0; 3]; times.len()]),
    })?;
    let n = rows.len();
    let flat: Vec<f64> = rows.into_iter().flatten().collect();
    Ok(numpy::PyArray1::from_vec(py, flat).reshape([n, 3])?)
}

/// A seed as the core takes it: `None` or an integer in `[0, 2**64)` (numpy integers too, not
/// bools); the error names `seed`. The one seed check, for the Python front ends.
#[pyfunction]
fn seed(seed: &Bound<'_, PyAny>) -> error::Result<Option<u64>> {
    convert::seed_from_py(Some(seed))
}

/// Table 1: the nominal parameters by name.
#[pyfunction]
fn default_params() -> std::collections::BTreeMap<&'static str, f64> {
    convert::params_dict(&QuadParams::default())
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    pool::init();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("OBS_DIM", OBS_DIM)?;
    m.add("OBS_DIM_WIND", OBS_DIM_WIND)?;
    m.add("ACT_DIM", ACT_DIM)?;
    m.add("SCENARIOS", Scenario::PRESETS.to_vec())?;
    m.add("ACTION_MODES", ActionMode::NAMES.to_vec())?;
    m.add("BACKENDS", BackendKind::NAMES.to_vec())?;
    m.add("PARAM_NAMES", QuadParams::NAMES.to_vec())?;
    m.add("CHANNELS", quadsmc_controllers::CHANNELS.to_vec())?;
    m.add("ENV_CHANNELS", ENV_CHANNELS.to_vec())?;
    m.add("ENV_KEYWORDS", envs::ENV_KEYWORDS.known.to_vec())?;
    m.add("FLY_KEYWORDS", flight::FLY_KEYWORDS.known.to_vec())?;
    m.add("TUNE_KEYWORDS", tuning::TUNE_KEYWORDS.known.to_vec())?;
    m.add(
        "REPRODUCE_KEYWORDS",
        reproduce::REPRODUCE_KEYWORDS.known.to_vec(),
    )?;
    m.add("OPTIONS", option_defaults(m.py())?)?;
    m.add("LIMITS", limits(m.py())?)?;
    m.add(
        "CONTROLLERS",
        quadsmc_controllers::ControllerSpec::NAMES.to_vec(),
    )?;
    m.add_class::<envs::PyEnvConfig>()?;
    m.add_class::<envs::PyEnv>()?;
    m.add_class::<vector::PyVecEnv>()?;
    m.add_class::<controllers::PyController>()?;
    m.add_function(wrap_pyfunction!(bench::bench_native, m)?)?;
    m.add_function(wrap_pyfunction!(bench::bench_workload, m)?)?;
    m.add_function(wrap_pyfunction!(flight::fly_job, m)?)?;
    m.add_function(wrap_pyfunction!(flight::flight_job, m)?)?;
    m.add_function(wrap_pyfunction!(flight::fly_batch, m)?)?;
    m.add_function(wrap_pyfunction!(flight::metrics_of, m)?)?;
    m.add_function(wrap_pyfunction!(tuning::tune, m)?)?;
    m.add_function(wrap_pyfunction!(tuning::evaluate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(reproduce::reproduce, m)?)?;
    m.add_function(wrap_pyfunction!(scenario_json, m)?)?;
    m.add_function(wrap_pyfunction!(default_params, m)?)?;
    m.add_function(wrap_pyfunction!(seed, m)?)?;
    m.add_function(wrap_pyfunction!(sample_wind, m)?)?;
    Ok(())
}

/// `{"env": {...}, "flight": {...}, ...}`: each front end's keywords with their defaults, in
/// signature order, serialised from the option struct's `Default` (for `--help`, docs and the
/// tests that check the stubs and the CLI against the structs).
fn option_defaults(py: Python<'_>) -> error::Result<Bound<'_, pyo3::types::PyDict>> {
    let d = pyo3::types::PyDict::new(py);
    d.set_item(
        "env",
        options::defaults(py, &quadsmc_env::EnvOptions::default(), &envs::ENV_KEYWORDS)?,
    )?;
    d.set_item(
        "flight",
        options::defaults(
            py,
            &quadsmc_controllers::FlyOptions::default(),
            &flight::FLY_KEYWORDS,
        )?,
    )?;
    d.set_item(
        "tune",
        options::defaults(
            py,
            &quadsmc_controllers::tuning::TuneOptions::default(),
            &tuning::TUNE_KEYWORDS,
        )?,
    )?;
    d.set_item(
        "reproduce",
        options::defaults(
            py,
            &quadsmc_controllers::reproduce::ReproduceOptions::default(),
            &reproduce::REPRODUCE_KEYWORDS,
        )?,
    )?;
    Ok(d)
}

/// The bounded quantities and their maxima (`quadsmc_env::limits`), for docs and tests.
fn limits(py: Python<'_>) -> PyResult<Bound<'_, pyo3::types::PyDict>> {
    use quadsmc_env::limits::*;
    let d = pyo3::types::PyDict::new(py);
    for (k, v) in [
        ("MAX_PHYSICS_HZ", MAX_PHYSICS_HZ),
        ("MIN_PHYSICS_HZ", MIN_PHYSICS_HZ),
        ("MAX_SUBSTEPS", MAX_SUBSTEPS as f64),
        ("MAX_EPISODE_STEPS", MAX_EPISODE_STEPS),
        ("MAX_NUM_ENVS", MAX_NUM_ENVS as f64),
        ("MAX_PATH_POINTS", MAX_PATH_POINTS as f64),
        ("MAX_FLIGHT_STEPS", MAX_FLIGHT_STEPS),
        ("MAX_FLIGHT_SAMPLES", MAX_FLIGHT_SAMPLES),
        ("MAX_BATCH_FLIGHTS", MAX_BATCH_FLIGHTS as f64),
        ("MAX_BATCH_STEPS", MAX_BATCH_STEPS),
        ("MAX_PARTICLES", MAX_PARTICLES as f64),
        ("MAX_ITERATIONS", MAX_ITERATIONS as f64),
        ("MAX_EVALUATIONS", MAX_EVALUATIONS),
        ("MAX_THREADS", MAX_THREADS as f64),
        ("MAX_OMEGA", MAX_OMEGA),
        ("MAX_MOTOR_TIME_CONSTANT", MAX_MOTOR_TIME_CONSTANT),
        ("MAX_NOISE_STD", MAX_NOISE_STD),
        ("MAX_REFERENCE_ACCELERATION", MAX_REFERENCE_ACCELERATION),
        ("MAX_TASK_WIDTH", MAX_TASK_WIDTH),
    ] {
        d.set_item(k, v)?;
    }
    Ok(d)
}
