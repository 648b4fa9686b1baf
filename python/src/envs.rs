//! `quadsmc.gym.env`: the environment's configuration (`EnvConfig`, built from the keyword
//! arguments [`ENV_KEYWORDS`] through the core's `EnvOptions`) and one quadcopter environment (`Env`, over
//! `quadsmc_env::QuadEnv`), with its info dicts.

use std::collections::BTreeMap;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyRuntimeError;
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quadsmc_controllers::env_with_inner_loop;
use quadsmc_env::math::{quat_from_euler_zyx, DMat3};
use quadsmc_env::{EndReason, EnvConfig, EnvOptions, EpisodeStats, QuadEnv, StepInfo, ACT_DIM};

use crate::convert::{columns, params_dict, read_action, scenario_or_hover, seed_from_py};
use crate::error::{guard, Error, Result};
use crate::options::{options, Keywords};

/// The keywords of `EnvConfig(scenario, **kwargs)`: [`EnvOptions`]' fields, the simulator's
/// at the top level.
pub const ENV_KEYWORDS: Keywords<'static> = Keywords {
    what: "EnvConfig()",
    known: &EnvOptions::KEYWORDS,
    sections: &[("sim", &EnvOptions::SIM_KEYWORDS)],
};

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
    /// `EnvConfig(scenario=None, **kwargs)`: the keywords are [`EnvOptions`]' (defaults,
    /// units and ranges there), validated once by [`EnvOptions::build`].
    #[new]
    #[pyo3(signature = (scenario = None, **kwargs))]
    fn new(
        scenario: Option<&Bound<'_, PyAny>>,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> Result<Self> {
        guard("EnvConfig()", || {
            let opts: EnvOptions = options(kwargs, &ENV_KEYWORDS)?;
            let scenario = scenario_or_hover(scenario)?;
            Ok(Self {
                inner: opts.build(scenario)?,
            })
        })
    }

    /// A configuration from its JSON form (`to_json`).
    #[staticmethod]
    fn from_json(text: &str) -> Result<Self> {
        let config: EnvConfig =
            serde_json::from_str(text).map_err(|e| Error::invalid("EnvConfig JSON", e))?;
        config.validate()?;
        Ok(Self { inner: config })
    }

    /// The full configuration as JSON (the core's `EnvConfig` serde form).
    fn to_json(&self) -> Result<String> {
        serde_json::to_string(&self.inner).map_err(|e| Error::invalid("EnvConfig", e))
    }

    fn __reduce__(slf: &Bound<'_, Self>) -> Result<(Py<PyAny>, (String,))> {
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

    /// How far the episode (a whole number of control steps) is from the seconds asked for,
    /// s, or `None` when it is exact.
    #[getter]
    fn episode_rounding(&self) -> Option<f64> {
        self.inner.episode_rounding()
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

    /// The vehicle's name (`paper`, `crazyflie`, `iris`, or `custom` for a file's).
    #[getter]
    fn vehicle(&self) -> &'static str {
        self.inner.sim.vehicle.name()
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

/// The rotation matrix (body → inertial, row-major) of Euler angles `[φ, θ, ψ]`.
pub fn rotation(euler: [f64; 3]) -> [[f64; 3]; 3] {
    let m = DMat3::from_quat(quat_from_euler_zyx(euler[0], euler[1], euler[2]));
    std::array::from_fn(|r| std::array::from_fn(|c| m.col(c)[r]))
}

/// One quadcopter environment: `reset(seed)` → `(obs, info)`, `step(action)` →
/// `(obs, reward, terminated, truncated, info)`. See `quadsmc.QuadSMCEnv` for the documentation.
#[pyclass(name = "Env", module = "quadsmc._core")]
pub struct PyEnv {
    env: QuadEnv,
    config: PyEnvConfig,
    /// A panic interrupted the last call: the state is not trustworthy until `reset`.
    poisoned: bool,
}

impl PyEnv {
    pub fn build(config: PyEnvConfig) -> Result<Self> {
        let inner = config.inner.clone();
        let env = guard("Env()", || Ok(env_with_inner_loop(inner)?))?;
        Ok(Self {
            env,
            config,
            poisoned: false,
        })
    }
}

#[pymethods]
impl PyEnv {
    #[new]
    fn new(config: PyEnvConfig) -> Result<Self> {
        Self::build(config)
    }

    /// Starts an episode; `seed=None` draws the next episode from the env's generator.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
    ) -> Result<(Bound<'py, PyArray1<f32>>, Bound<'py, PyDict>)> {
        let seed = seed_from_py(seed)?;
        let obs = guard("reset()", || Ok(self.env.reset(seed)))?;
        self.poisoned = false;
        Ok((PyArray1::from_slice(py, &obs), reset_info(py, &self.env)?))
    }

    /// One environment step; see the class documentation for the action's meaning.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> Result<(
        Bound<'py, PyArray1<f32>>,
        f64,
        bool,
        bool,
        Bound<'py, PyDict>,
    )> {
        let mut a = [0f64; ACT_DIM];
        read_action(action, &[ACT_DIM], &mut a)?;
        if self.poisoned {
            return Err(PyRuntimeError::new_err(
                "the environment was interrupted by an internal error; call reset()",
            )
            .into());
        }
        let r = guard("step()", || Ok(self.env.step(&a)?)).inspect_err(|e| {
            self.poisoned |= e.is_panic();
        })?;
        Ok((
            PyArray1::from_slice(py, &r.obs),
            r.reward,
            r.terminated,
            r.truncated,
            step_info(py, &r.info)?,
        ))
    }

    /// The configuration.
    #[getter]
    fn config(&self) -> PyEnvConfig {
        self.config.clone()
    }

    /// Environment steps per episode.
    #[getter]
    fn max_steps(&self) -> u64 {
        self.env.max_steps()
    }

    /// Length of the observations: 24, or 27 with `observe_wind`.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.env.obs_dim()
    }

    /// The normalised action that holds a hover with the nominal vehicle.
    #[getter]
    fn hover_action<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_iter(py, self.env.hover_action().iter().map(|v| *v as f32))
    }

    /// Why the current episode ended (`None` while it runs).
    #[getter]
    fn end_reason(&self) -> Option<&'static str> {
        self.env.ended().map(|e| e.name())
    }

    /// Starts (`True`) or stops recording every physics step; a reset clears the record.
    fn set_recording(&mut self, on: bool) {
        self.env.set_recording(on);
    }

    /// The physics-rate record of the episode so far (`None` when not recording): `dt`,
    /// `errors` `(n, 6)` in `[φ, θ, ψ, x, y, z]` (φ, θ against level; the rest against the
    /// reference), `wrench` and `rotor_speeds` `(n, 4)` as applied: `_core.metrics_of`
    /// takes them.
    fn recording<'py>(&self, py: Python<'py>) -> Result<Option<Bound<'py, PyDict>>> {
        let Some(rec) = self.env.recording() else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("dt", rec.dt)?;
        d.set_item("errors", columns(py, &rec.errors)?)?;
        d.set_item("wrench", columns(py, &rec.wrench)?)?;
        d.set_item("rotor_speeds", columns(py, &rec.rotor_speeds)?)?;
        Ok(Some(d))
    }

    /// The true state, the reference and the actuators now, for plots and rendering.
    fn state<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyDict>> {
        state_dict(py, &self.env)
    }

    /// The reference positions at `n` evenly spaced times over the episode, `(n, 3)`.
    #[pyo3(signature = (n = 200))]
    fn reference_path<'py>(&self, py: Python<'py>, n: usize) -> Result<Bound<'py, PyArray2<f64>>> {
        reference_path(py, &self.env, n)
    }

    /// The plant's parameters in this episode (the scenario's variation and domain
    /// randomisation applied).
    fn plant_params(&self) -> std::collections::BTreeMap<&'static str, f64> {
        params_dict(self.env.simulator().plant_params())
    }

    /// Pickles as a fresh (not yet reset) environment of the same configuration.
    fn __reduce__(slf: &Bound<'_, Self>) -> Result<(Py<PyAny>, (PyEnvConfig,))> {
        let cls = slf.get_type().into_any().unbind();
        Ok((cls, (slf.borrow().config.clone(),)))
    }

    fn __repr__(&self) -> String {
        format!("Env({})", self.config.describe())
    }
}

/// See `PyEnv::state`.
pub fn state_dict<'py>(py: Python<'py>, env: &QuadEnv) -> Result<Bound<'py, PyDict>> {
    let sim = env.simulator();
    let t = sim.truth();
    let r = sim.reference();
    let out = sim.actuator().output();
    let d = PyDict::new(py);
    d.set_item("time", sim.time())?;
    d.set_item("position", PyArray1::from_slice(py, &t.position))?;
    d.set_item("velocity", PyArray1::from_slice(py, &t.velocity))?;
    d.set_item("euler", PyArray1::from_slice(py, &t.euler))?;
    d.set_item("body_rates", PyArray1::from_slice(py, &t.body_rates))?;
    let rot = rotation(t.euler);
    d.set_item(
        "rotation",
        PyArray1::from_iter(py, rot.iter().flatten().copied()).reshape([3, 3])?,
    )?;
    d.set_item("rotor_speeds", PyArray1::from_slice(py, &out.rotor_speeds))?;
    d.set_item("wrench", PyArray1::from_slice(py, &out.wrench))?;
    d.set_item("ref_position", PyArray1::from_slice(py, &r.position))?;
    d.set_item("ref_velocity", PyArray1::from_slice(py, &r.velocity))?;
    d.set_item("ref_yaw", r.yaw[0])?;
    d.set_item("arm_length", sim.plant_params().l)?;
    Ok(d)
}

/// See `PyEnv::reference_path`.
pub fn reference_path<'py>(
    py: Python<'py>,
    env: &QuadEnv,
    n: usize,
) -> Result<Bound<'py, PyArray2<f64>>> {
    if n < 2 {
        return Err(Error::value(format!("n must be >= 2, got {n}")));
    }
    quadsmc_env::limits::at_most("n", n, quadsmc_env::limits::MAX_PATH_POINTS)
        .map_err(|e| Error::value(e.to_string()))?;
    let c = env.config();
    let seconds = c.episode_seconds.unwrap_or(c.scenario.duration);
    let reference = &c.scenario.reference;
    let flat: Vec<f64> = guard("reference_path()", || {
        Ok((0..n)
            .flat_map(|k| {
                reference
                    .sample(seconds * k as f64 / (n - 1) as f64)
                    .position
            })
            .collect())
    })?;
    Ok(PyArray1::from_vec(py, flat).reshape([n, 3])?)
}

/// `{"time": t, "errors": array([ex, ey, ez, eψ])}` of a reset.
pub fn reset_info<'py>(py: Python<'py>, env: &QuadEnv) -> Result<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(intern!(py, "time"), env.simulator().time())?;
    d.set_item(
        intern!(py, "errors"),
        PyArray1::from_slice(py, &env.errors()),
    )?;
    d.set_item(
        intern!(py, "wind"),
        PyArray1::from_slice(py, &env.simulator().wind()),
    )?;
    Ok(d)
}

/// The metrics of an episode as a dict (channel arrays in [`CHANNELS`] order).
pub fn metrics_dict<'py>(py: Python<'py>, s: &EpisodeStats) -> Result<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(intern!(py, "steps"), s.steps)?;
    d.set_item(intern!(py, "seconds"), s.seconds)?;
    d.set_item(intern!(py, "total_reward"), s.total_reward)?;
    d.set_item(intern!(py, "ise"), PyArray1::from_slice(py, &s.ise))?;
    d.set_item(intern!(py, "iae"), PyArray1::from_slice(py, &s.iae))?;
    d.set_item(intern!(py, "max_abs"), PyArray1::from_slice(py, &s.max_abs))?;
    let mse = s.mse();
    d.set_item(intern!(py, "mse"), PyArray1::from_slice(py, &mse))?;
    d.set_item(
        intern!(py, "rmse"),
        PyArray1::from_slice(py, &mse.map(f64::sqrt)),
    )?;
    Ok(d)
}

/// The info dict of a step: time and errors; at the episode's end also `end_reason` and
/// `metrics`.
pub fn step_info<'py>(py: Python<'py>, info: &StepInfo) -> Result<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(intern!(py, "time"), info.time)?;
    d.set_item(
        intern!(py, "errors"),
        PyArray1::from_slice(py, &info.errors),
    )?;
    d.set_item(intern!(py, "wind"), PyArray1::from_slice(py, &info.wind))?;
    if let Some(end) = info.end {
        add_end(py, &d, end, &info.stats)?;
    }
    Ok(d)
}

fn add_end(
    py: Python<'_>,
    d: &Bound<'_, PyDict>,
    end: EndReason,
    stats: &EpisodeStats,
) -> Result<()> {
    d.set_item(intern!(py, "end_reason"), end.name())?;
    d.set_item(intern!(py, "metrics"), metrics_dict(py, stats)?)?;
    Ok(())
}
