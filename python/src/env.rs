//! `Env`: one quadcopter environment (`quadsmc_env::QuadEnv`).

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quadsmc_env::math::{quat_from_euler_zyx, DMat3};
use quadsmc_env::{QuadEnv, ACT_DIM};

use crate::attitude::attitude_loop;
use crate::config::{params_dict, PyEnvConfig};
use crate::convert::{read_action, reset_info, step_info};
use crate::errors::{catch, config_error, guard, panic_error, step_error};

/// A seed from Python: `None` or an integer in `[0, 2**64)`.
pub fn seed_from_py(seed: Option<&Bound<'_, PyAny>>) -> PyResult<Option<u64>> {
    match seed {
        None => Ok(None),
        Some(s) if s.is_none() => Ok(None),
        Some(s) => s.extract::<u64>().map(Some).map_err(|_| {
            PyValueError::new_err(format!(
                "seed must be None or an integer in [0, 2**64), got {}",
                s.repr().map(|r| r.to_string()).unwrap_or_default()
            ))
        }),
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
    pub fn build(config: PyEnvConfig) -> PyResult<Self> {
        let inner = config.inner.clone();
        let env = guard("Env()", || {
            let l = attitude_loop(&inner)?;
            QuadEnv::with_attitude_loop(inner, l).map_err(config_error)
        })?;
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
    fn new(config: PyEnvConfig) -> PyResult<Self> {
        Self::build(config)
    }

    /// Starts an episode; `seed=None` draws the next episode from the env's generator.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, Bound<'py, PyDict>)> {
        let seed = seed_from_py(seed)?;
        let obs = catch(|| self.env.reset(seed)).map_err(|m| panic_error("reset()", &m))?;
        self.poisoned = false;
        Ok((PyArray1::from_slice(py, &obs), reset_info(py, &self.env)?))
    }

    /// One environment step; see the class documentation for the action's meaning.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(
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
            ));
        }
        let r = match catch(|| self.env.step(&a)) {
            Ok(r) => r.map_err(step_error)?,
            Err(m) => {
                self.poisoned = true;
                return Err(panic_error("step()", &m));
            }
        };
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

    /// The true state, the reference and the actuators now, for plots and rendering.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        state_dict(py, &self.env)
    }

    /// The reference positions at `n` evenly spaced times over the episode, `(n, 3)`.
    #[pyo3(signature = (n = 200))]
    fn reference_path<'py>(
        &self,
        py: Python<'py>,
        n: usize,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        reference_path(py, &self.env, n)
    }

    /// The plant's parameters in this episode (the scenario's variation and domain
    /// randomisation applied).
    fn plant_params(&self) -> std::collections::BTreeMap<&'static str, f64> {
        params_dict(self.env.simulator().plant_params())
    }

    /// Pickles as a fresh (not yet reset) environment of the same configuration.
    fn __reduce__(slf: &Bound<'_, Self>) -> PyResult<(Py<PyAny>, (PyEnvConfig,))> {
        let cls = slf.get_type().into_any().unbind();
        Ok((cls, (slf.borrow().config.clone(),)))
    }

    fn __repr__(&self) -> String {
        format!("Env({})", self.config.describe())
    }
}

/// See `PyEnv::state`.
pub fn state_dict<'py>(py: Python<'py>, env: &QuadEnv) -> PyResult<Bound<'py, PyDict>> {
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
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    if n < 2 {
        return Err(PyValueError::new_err(format!("n must be >= 2, got {n}")));
    }
    let c = env.config();
    let seconds = c.episode_seconds.unwrap_or(c.scenario.duration);
    let reference = &c.scenario.reference;
    let flat: Vec<f64> = (0..n)
        .flat_map(|k| {
            reference
                .sample(seconds * k as f64 / (n - 1) as f64)
                .position
        })
        .collect();
    PyArray1::from_vec(py, flat).reshape([n, 3])
}

/// Seconds to run `steps` steps of a fresh env of `config` with the hover action, in Rust
/// alone (the benchmark's baseline for the Python overhead); episodes are reset as they end.
#[pyfunction]
pub fn bench_native(py: Python<'_>, config: PyEnvConfig, steps: u64) -> PyResult<f64> {
    let inner = config.inner.clone();
    py.detach(|| {
        guard("bench_native()", || {
            let l = attitude_loop(&inner)?;
            let mut env = QuadEnv::with_attitude_loop(inner, l).map_err(config_error)?;
            env.reset(Some(0));
            let a = env.hover_action();
            let t = std::time::Instant::now();
            for _ in 0..steps {
                let r = env.step(&a).map_err(step_error)?;
                if r.terminated || r.truncated {
                    env.reset(None);
                }
            }
            Ok(t.elapsed().as_secs_f64())
        })
    })
}
