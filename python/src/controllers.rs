//! `quadsmc.controllers`: `Controller`, a `quadsmc-controllers` controller driving the gym env
//! from its observation.
//!
//! The observation carries errors, not absolute positions; every controller of the benchmark
//! depends on the position and velocity only through `x − x_ref`, `x' − x_ref'` and on yaw
//! through `ψ − ψ_ref` and trigonometric functions of ψ, so the measurement and reference are
//! rebuilt with the reference at the origin: position = error, velocity = error rate, attitude
//! from `R` (wrapped ψ), `ψ_ref = ψ − e_ψ`, reference acceleration and yaw rate/acceleration as
//! observed. The command becomes the env's normalised action for its action mode.

use std::sync::Mutex;

use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quadsmc_controllers::{ControlOutput, Controller, ControllerSpec, OutputMode};
use quadsmc_env::{
    measurement_from_observation, ActionScale, EnvConfig, Measurement, RefPoint, RotorMixer,
    ACT_DIM, OBS_DIM,
};

use crate::convert::{read_action, to_json};
use crate::envs::PyEnvConfig;
use crate::error::{guard, Error, Result};
use crate::options::from_py;
use quadsmc_controllers::GainsChoice;

/// The controller spec for `name` (`smc`, `s-smc`, `ssf-smc`, `msmc`, `pid`, `se3`, or an SMC
/// gains `.json` file) with `gains` (`None`, or a `GainsChoice`: `"paper"`/`"default"`/`"rotors"`,
/// a `.json` path (SMC) or a dict of some fields of the gains' JSON form).
pub fn controller_spec(
    name: &str,
    gains: Option<&Bound<'_, PyAny>>,
    nominal: &quadsmc_env::QuadParams,
    vehicle: quadsmc_env::VehicleKind,
) -> Result<ControllerSpec> {
    let base = ControllerSpec::by_name(name)?;
    let gains: Option<GainsChoice> = match gains {
        Some(g) => from_py(g, "gains")?,
        None => None,
    };
    Ok(match gains {
        Some(g) => g.apply(base, nominal, vehicle)?,
        None => base,
    })
}

/// The measurement and reference behind an observation (see the module documentation and
/// `quadsmc_env::measurement_from_observation`).
pub fn reconstruct(obs: &[f64], time: f64) -> (Measurement, RefPoint) {
    let obs: &[f64; OBS_DIM] = obs.try_into().expect("rows are OBS_DIM long");
    measurement_from_observation(obs, time)
}

/// The env's normalised action for a controller output, clipped to `[-1, 1]` (non-finite → 0).
pub fn to_action(out: &ControlOutput, config: &EnvConfig, yaw_ref: f64) -> [f64; ACT_DIM] {
    let mixer = RotorMixer::new(&config.sim.nominal);
    let a = ActionScale::new(config).action(out.command, out.setpoint, yaw_ref, &mixer);
    a.map(|v| {
        if v.is_finite() {
            v.clamp(-1.0, 1.0)
        } else {
            0.0
        }
    })
}

struct State {
    /// The controller as built (cloned for each row).
    template: Box<dyn Controller>,
    /// One controller per row of a batched observation (row 0 for a single one).
    rows: Vec<Box<dyn Controller>>,
    /// Control steps since each row's last reset.
    steps: Vec<u64>,
}

/// A controller of the benchmark as a policy for the gym env of `config`.
#[pyclass(name = "Controller", module = "quadsmc._core")]
pub struct PyController {
    spec: ControllerSpec,
    config: PyEnvConfig,
    /// Controllers are `Send`, not `Sync`: the mutex makes the pyclass `Sync`.
    state: Mutex<State>,
    dt: f64,
}

impl PyController {
    fn build(spec: ControllerSpec, config: PyEnvConfig) -> Result<Self> {
        let c = &config.inner;
        let template = guard("Controller()", || {
            Ok(spec.build(&c.sim.nominal, &c.scenario, OutputMode::for_env(c))?)
        })?;
        let dt = c.sim.physics_dt * c.substeps as f64;
        Ok(Self {
            spec,
            dt,
            state: Mutex::new(State {
                template,
                rows: Vec::new(),
                steps: Vec::new(),
            }),
            config,
        })
    }
}

fn fresh(template: &dyn Controller) -> Box<dyn Controller> {
    let mut c = template.boxed_clone();
    c.reset();
    c
}

#[pymethods]
impl PyController {
    /// `name`: `smc`, `s-smc`, `ssf-smc`, `msmc`, `pid`, `se3` (or an SMC gains `.json`);
    /// `gains`: see `controller_spec`. Built for the nominal vehicle of `config`, its scenario's
    /// ε, its control period and its action mode.
    #[new]
    #[pyo3(signature = (name, config, gains = None))]
    fn new(name: &str, config: PyEnvConfig, gains: Option<&Bound<'_, PyAny>>) -> Result<Self> {
        let spec = controller_spec(
            name,
            gains,
            &config.inner.sim.nominal,
            config.inner.sim.vehicle,
        )?;
        Self::build(spec, config)
    }

    /// Display name (`"MSMC"`, `"PID"`, ...).
    #[getter]
    fn name(&self) -> String {
        self.spec.name()
    }

    /// The controller description as JSON (`{"type": "smc", "gains": {...}}`, ...).
    fn spec_json(&self) -> String {
        serde_json::to_string(&self.spec).expect("specs serialise")
    }

    /// Control period, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.dt
    }

    #[getter]
    fn config(&self) -> PyEnvConfig {
        self.config.clone()
    }

    /// Forgets the internal state (integrators, filters) of every row.
    fn reset(&self) {
        let mut s = self.state.lock().expect("not poisoned");
        s.rows.clear();
        s.steps.clear();
    }

    /// Actions for an observation `(24,)` or a batch `(n, 24)`; `episode_start` (a bool or `n`
    /// bools) resets the rows whose episode starts with this observation. Returns float32
    /// actions of the matching shape, clipped to `[-1, 1]`. Each row has its own controller
    /// state; a change of batch size starts fresh controllers.
    #[pyo3(signature = (obs, episode_start = None))]
    fn act<'py>(
        &self,
        py: Python<'py>,
        obs: &Bound<'py, PyAny>,
        episode_start: Option<&Bound<'py, PyAny>>,
    ) -> Result<Bound<'py, PyAny>> {
        let shape: Vec<usize> = numpy_shape(obs)?;
        let (n, batched) = match shape.as_slice() {
            [d] if *d == OBS_DIM => (1, false),
            [n, d] if *d == OBS_DIM && *n > 0 => (*n, true),
            _ => {
                return Err(Error::value(format!(
                    "observation has shape {shape:?}, expected (24,) or (n, 24)"
                )))
            }
        };
        let mut flat = vec![0f64; n * OBS_DIM];
        let dims: Vec<usize> = if batched {
            vec![n, OBS_DIM]
        } else {
            vec![OBS_DIM]
        };
        read_action(obs, &dims, &mut flat).map_err(|e| rename(py, e))?;
        let starts: Vec<bool> = match episode_start {
            None => vec![false; n],
            Some(s) if s.is_none() => vec![false; n],
            Some(s) => {
                let v: Vec<bool> = if let Ok(b) = s.extract::<bool>() {
                    vec![b; n]
                } else {
                    let np = py.import("numpy")?;
                    np.call_method1("asarray", (s,))?
                        .call_method1("astype", ("bool",))?
                        .call_method0("ravel")?
                        .extract()?
                };
                if v.len() != n {
                    return Err(Error::value(format!(
                        "episode_start has {} entries for {n} observations",
                        v.len()
                    )));
                }
                v
            }
        };
        let config = &self.config.inner;
        let dt = self.dt;
        let mut state = self.state.lock().expect("not poisoned");
        if state.rows.len() != n {
            state.rows = (0..n).map(|_| fresh(state.template.as_ref())).collect();
            state.steps = vec![0; n];
        }
        let State { rows, steps, .. } = &mut *state;
        let actions = guard("Controller.act()", || {
            let mut out = vec![0f32; n * ACT_DIM];
            for i in 0..n {
                if starts[i] {
                    rows[i].reset();
                    steps[i] = 0;
                }
                let o = &flat[i * OBS_DIM..(i + 1) * OBS_DIM];
                let (m, r) = reconstruct(o, steps[i] as f64 * dt);
                let c = rows[i].control(&m, &r, dt);
                steps[i] += 1;
                let a = to_action(&c, config, r.yaw[0]);
                for k in 0..ACT_DIM {
                    out[i * ACT_DIM + k] = a[k] as f32;
                }
            }
            Ok(out)
        })?;
        let arr = PyArray1::from_vec(py, actions);
        Ok(if batched {
            arr.reshape([n, ACT_DIM])?.into_any()
        } else {
            arr.into_any()
        })
    }

    /// The measurement and reference the controller sees for one observation (for checks).
    fn reconstruct<'py>(
        &self,
        py: Python<'py>,
        obs: &Bound<'py, PyAny>,
    ) -> Result<Bound<'py, PyDict>> {
        let mut o = [0f64; OBS_DIM];
        read_action(obs, &[OBS_DIM], &mut o).map_err(|e| rename(py, e))?;
        let (m, r) = reconstruct(&o, 0.0);
        let d = PyDict::new(py);
        d.set_item("position", PyArray1::from_slice(py, &m.position))?;
        d.set_item("velocity", PyArray1::from_slice(py, &m.velocity))?;
        d.set_item("euler", PyArray1::from_slice(py, &m.euler))?;
        d.set_item("euler_rates", PyArray1::from_slice(py, &m.euler_rates))?;
        d.set_item(
            "ref_acceleration",
            PyArray1::from_slice(py, &r.acceleration),
        )?;
        d.set_item("ref_yaw", PyArray1::from_slice(py, &r.yaw))?;
        Ok(d)
    }

    /// Pickles as a fresh controller of the same description and env configuration.
    fn __reduce__(slf: &Bound<'_, Self>) -> PyResult<(Py<PyAny>, (PyEnvConfig, String))> {
        let restore = slf.get_type().getattr("from_spec")?;
        let me = slf.borrow();
        Ok((restore.unbind(), (me.config.clone(), me.spec_json())))
    }

    /// A controller from `spec_json()`'s form (a dict or JSON text).
    #[staticmethod]
    fn from_spec(config: PyEnvConfig, spec: &Bound<'_, PyAny>) -> Result<Self> {
        let text = match spec.extract::<String>() {
            Ok(s) => s,
            Err(_) => to_json(spec, "spec")?,
        };
        let spec: ControllerSpec =
            serde_json::from_str(&text).map_err(|e| Error::invalid("spec", e))?;
        Self::build(spec, config)
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller({:?}, {})",
            self.spec.name(),
            self.config.describe()
        )
    }
}

fn numpy_shape(obs: &Bound<'_, PyAny>) -> PyResult<Vec<usize>> {
    let np = obs.py().import("numpy")?;
    np.call_method1("shape", (obs,))
        .and_then(|s| s.extract())
        .map_err(|e| PyTypeError::new_err(format!("observation must be an array: {e}")))
}

/// `read_action`'s messages say "action"; here it is the observation.
fn rename(py: Python<'_>, e: Error) -> Error {
    let e = PyErr::from(e);
    let msg = e.value(py).to_string().replacen("action", "observation", 1);
    Error::Py(if e.is_instance_of::<PyTypeError>(py) {
        PyTypeError::new_err(msg)
    } else {
        PyValueError::new_err(msg)
    })
}
