//! `EnvConfig`: an environment's configuration, built from Python keyword arguments.

use std::collections::BTreeMap;

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyString};
use quadsmc_env::{
    ActionMode, BackendKind, EnvConfig, NoiseSpec, QuadParams, RewardWeights, Scenario, Termination,
};
use serde::de::DeserializeOwned;

use crate::errors::{config_error, invalid};

/// A dict (or any JSON-serialisable object) as JSON text, through Python's `json` module (its
/// float repr round-trips exactly).
pub fn to_json(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<String> {
    let py = obj.py();
    let json = py.import("json")?;
    let kw = PyDict::new(py);
    kw.set_item("allow_nan", false)?;
    json.getattr("dumps")?
        .call((obj,), Some(&kw))
        .and_then(|s| s.extract::<String>())
        .map_err(|e| {
            if e.is_instance_of::<PyValueError>(py) {
                invalid(what, "contains a NaN or infinite number")
            } else {
                PyTypeError::new_err(format!("`{what}` is not JSON-serialisable: {e}"))
            }
        })
}

/// A serde value from a Python dict; the error names `what` and the offending field.
pub fn from_dict<T: DeserializeOwned>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    if !obj.is_instance_of::<PyDict>() {
        return Err(PyTypeError::new_err(format!(
            "`{what}` must be a dict, got {}",
            obj.get_type().name()?
        )));
    }
    let text = to_json(obj, what)?;
    serde_json::from_str(&text).map_err(|e| invalid(what, e))
}

/// A scenario from a preset name, a `.json`/`.toml` path, or a dict in the file format.
pub fn scenario_from_py(obj: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    if obj.is_instance_of::<PyDict>() {
        let text = to_json(obj, "scenario")?;
        return Scenario::from_str_format(&text, false).map_err(config_error);
    }
    let os = obj.py().import("os")?;
    let path: String = if obj.is_instance_of::<PyString>() {
        obj.extract()?
    } else {
        os.call_method1("fspath", (obj,))
            .and_then(|p| p.extract())
            .map_err(|_| {
                PyTypeError::new_err(format!(
                    "`scenario` must be a preset name, a path or a dict, got {}",
                    obj.get_type()
                        .name()
                        .map(|n| n.to_string())
                        .unwrap_or_default()
                ))
            })?
    };
    Scenario::load(&path).map_err(config_error)
}

/// The measurement-noise override: `None` keeps the scenario's, `False` removes it, `True` or
/// `"paper"` is the paper's scenario-5 noise, a dict is `{"power", "sample_time", "seed"}`.
fn noise_from_py(obj: &Bound<'_, PyAny>) -> PyResult<Option<NoiseSpec>> {
    if obj.is_instance_of::<PyBool>() {
        return Ok(obj.extract::<bool>()?.then(NoiseSpec::paper));
    }
    if obj.is_instance_of::<PyString>() {
        let s: String = obj.extract()?;
        return match s.as_str() {
            "paper" => Ok(Some(NoiseSpec::paper())),
            "off" | "none" => Ok(None),
            _ => Err(PyValueError::new_err(format!(
                "unknown noise `{s}` (expected \"paper\", \"off\", a bool or a dict with power, sample_time, seed)"
            ))),
        };
    }
    let spec: NoiseSpec = from_dict(obj, "noise")?;
    spec.validate().map_err(config_error)?;
    Ok(Some(spec))
}

/// The scenario (`None`: hover) with the `noise` and `plant_params` overrides applied.
pub fn scenario_with(
    scenario: Option<&Bound<'_, PyAny>>,
    noise: Option<&Bound<'_, PyAny>>,
    plant_params: Option<BTreeMap<String, f64>>,
) -> PyResult<Scenario> {
    let mut scenario = match scenario {
        Some(s) => scenario_from_py(s)?,
        None => Scenario::preset("hover").map_err(config_error)?,
    };
    if let Some(n) = noise {
        scenario.noise = noise_from_py(n)?;
    }
    if let Some(overrides) = plant_params {
        for (name, value) in overrides {
            QuadParams::default()
                .get(&name)
                .map_err(|e| PyValueError::new_err(format!("in `plant_params`: {e}")))?;
            scenario.params.overrides.insert(name, value);
        }
    }
    scenario.validate().map_err(config_error)?;
    Ok(scenario)
}

/// Table 1 overrides (`params`) on the nominal vehicle.
pub fn apply_params(
    nominal: &mut QuadParams,
    params: Option<BTreeMap<String, f64>>,
) -> PyResult<()> {
    for (name, value) in params.unwrap_or_default() {
        nominal.set(&name, value).map_err(config_error)?;
    }
    Ok(())
}

/// Everything that defines an environment (scenario, rates, action mode, backend, vehicle,
/// noise, domain randomisation, reward and termination). Immutable; picklable.
#[pyclass(name = "EnvConfig", module = "quadsmc._core", frozen, from_py_object)]
#[derive(Clone, Debug)]
pub struct PyEnvConfig {
    pub inner: EnvConfig,
}

impl PyEnvConfig {
    pub fn describe(&self) -> String {
        let c = &self.inner;
        format!(
            "EnvConfig(scenario={:?}, action_mode={:?}, control_hz={}, physics_hz={}, backend={:?})",
            c.scenario.name,
            c.action_mode.name(),
            self.control_hz(),
            self.physics_hz(),
            c.sim.plant.backend.name()
        )
    }
}

#[pymethods]
impl PyEnvConfig {
    #[new]
    #[pyo3(signature = (
        scenario = None,
        *,
        action_mode = "rotor_speeds",
        control_hz = 100.0,
        physics_hz = 1000.0,
        episode_seconds = None,
        backend = "rapier",
        params = None,
        plant_params = None,
        noise = None,
        randomize = 0.0,
        omega_max = None,
        motor_time_constant = None,
        max_tilt_command = None,
        ground = true,
        reward = None,
        termination = None,
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        scenario: Option<&Bound<'_, PyAny>>,
        action_mode: &str,
        control_hz: f64,
        physics_hz: f64,
        episode_seconds: Option<f64>,
        backend: &str,
        params: Option<BTreeMap<String, f64>>,
        plant_params: Option<BTreeMap<String, f64>>,
        noise: Option<&Bound<'_, PyAny>>,
        randomize: f64,
        omega_max: Option<f64>,
        motor_time_constant: Option<f64>,
        max_tilt_command: Option<f64>,
        ground: bool,
        reward: Option<&Bound<'_, PyAny>>,
        termination: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let scenario = scenario_with(scenario, noise, plant_params)?;
        let mut config = EnvConfig::new(scenario)
            .with_rates(physics_hz, control_hz)
            .map_err(config_error)?;
        config.action_mode = action_mode.parse::<ActionMode>().map_err(config_error)?;
        config.sim.plant.backend = backend.parse::<BackendKind>().map_err(config_error)?;
        config.sim.plant.ground = ground;
        config.episode_seconds = episode_seconds;
        config.randomize = randomize;
        apply_params(&mut config.sim.nominal, params)?;
        if let Some(w) = omega_max {
            config.sim.actuator.omega_max = w;
        }
        config.sim.actuator.motor_time_constant = motor_time_constant;
        if let Some(t) = max_tilt_command {
            config.max_tilt_command = t;
        }
        if let Some(r) = reward {
            config.reward = from_dict::<RewardWeights>(r, "reward")?;
        }
        if let Some(t) = termination {
            config.termination = from_dict::<Termination>(t, "termination")?;
        }
        config.validate().map_err(config_error)?;
        Ok(Self { inner: config })
    }

    /// A configuration from its JSON form (`to_json`).
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        let config: EnvConfig =
            serde_json::from_str(text).map_err(|e| invalid("EnvConfig JSON", e))?;
        config.validate().map_err(config_error)?;
        Ok(Self { inner: config })
    }

    /// The full configuration as JSON (the core's `EnvConfig` serde form).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.inner).map_err(|e| invalid("EnvConfig", e))
    }

    fn __reduce__(slf: &Bound<'_, Self>) -> PyResult<(Py<PyAny>, (String,))> {
        let from_json = slf.get_type().getattr("from_json")?.unbind();
        Ok((from_json, (slf.get().to_json()?,)))
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    fn __repr__(&self) -> String {
        self.describe()
    }

    #[getter]
    fn scenario(&self) -> String {
        self.inner.scenario.name.clone()
    }

    #[getter]
    fn action_mode(&self) -> &'static str {
        self.inner.action_mode.name()
    }

    #[getter]
    fn backend(&self) -> &'static str {
        self.inner.sim.plant.backend.name()
    }

    #[getter]
    fn physics_hz(&self) -> f64 {
        1.0 / self.inner.sim.physics_dt
    }

    #[getter]
    fn control_hz(&self) -> f64 {
        1.0 / (self.inner.sim.physics_dt * self.inner.substeps as f64)
    }

    #[getter]
    fn substeps(&self) -> usize {
        self.inner.substeps
    }

    /// Environment steps per episode.
    #[getter]
    fn max_steps(&self) -> u64 {
        self.inner.max_steps()
    }

    /// Episode length, s.
    #[getter]
    fn episode_seconds(&self) -> f64 {
        self.inner
            .episode_seconds
            .unwrap_or(self.inner.scenario.duration)
    }

    /// The nominal vehicle (Table 1 with the `params` overrides) as a dict.
    #[getter]
    fn params(&self) -> BTreeMap<&'static str, f64> {
        params_dict(&self.inner.sim.nominal)
    }

    /// Largest rotor speed, rad/s.
    #[getter]
    fn omega_max(&self) -> f64 {
        self.inner.sim.actuator.omega_max
    }

    /// Roll/pitch set-point range of the attitude mode, rad.
    #[getter]
    fn max_tilt_command(&self) -> f64 {
        self.inner.max_tilt_command
    }
}

pub fn params_dict(p: &QuadParams) -> BTreeMap<&'static str, f64> {
    QuadParams::NAMES
        .iter()
        .map(|n| (*n, p.get(n).expect("known name")))
        .collect()
}
