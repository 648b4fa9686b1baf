//! `quadsmc._core`: the native module of the `quadsmc` Python package.
//!
//! A thin layer over `quadsmc-env` (and `quadsmc-controllers`): configuration from keyword
//! arguments, the single and vector environments with numpy in and out, errors as
//! `ValueError`/`TypeError`, panics as `RuntimeError`. The Gymnasium classes, rendering and the
//! CLI are Python (`python/quadsmc/`).

use pyo3::prelude::*;

mod attitude;
mod config;
mod convert;
mod env;
mod errors;
mod fly;
mod policy;
mod reproduce;
mod tuning;
mod vec_env;

use quadsmc_env::{ActionMode, BackendKind, QuadParams, Scenario, ACT_DIM, OBS_DIM};

/// A scenario (preset name, `.json`/`.toml` path or dict) as JSON text in the file format.
#[pyfunction]
fn scenario_json(scenario: &Bound<'_, PyAny>) -> PyResult<String> {
    let s = config::scenario_from_py(scenario)?;
    serde_json::to_string_pretty(&s).map_err(|e| errors::invalid("scenario", e))
}

/// Table 1: the nominal parameters by name.
#[pyfunction]
fn default_params() -> std::collections::BTreeMap<&'static str, f64> {
    config::params_dict(&QuadParams::default())
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("OBS_DIM", OBS_DIM)?;
    m.add("ACT_DIM", ACT_DIM)?;
    m.add("SCENARIOS", Scenario::PRESETS.to_vec())?;
    m.add("ACTION_MODES", ActionMode::NAMES.to_vec())?;
    m.add("BACKENDS", BackendKind::NAMES.to_vec())?;
    m.add("PARAM_NAMES", QuadParams::NAMES.to_vec())?;
    m.add("CHANNELS", convert::CHANNELS.to_vec())?;
    m.add(
        "CONTROLLERS",
        quadsmc_controllers::ControllerSpec::NAMES.to_vec(),
    )?;
    m.add("FLIGHT_CHANNELS", quadsmc_controllers::CHANNELS.to_vec())?;
    m.add_class::<config::PyEnvConfig>()?;
    m.add_class::<env::PyEnv>()?;
    m.add_class::<vec_env::PyVecEnv>()?;
    m.add_class::<policy::PyController>()?;
    m.add_function(wrap_pyfunction!(env::bench_native, m)?)?;
    m.add_function(wrap_pyfunction!(fly::fly_job, m)?)?;
    m.add_function(wrap_pyfunction!(fly::flight_job, m)?)?;
    m.add_function(wrap_pyfunction!(fly::fly_batch, m)?)?;
    m.add_function(wrap_pyfunction!(tuning::tune, m)?)?;
    m.add_function(wrap_pyfunction!(reproduce::reproduce, m)?)?;
    m.add_function(wrap_pyfunction!(scenario_json, m)?)?;
    m.add_function(wrap_pyfunction!(default_params, m)?)?;
    Ok(())
}
