//! `quadsmc.gym.vector`: `VecEnv`, N environments stepped in one call with the GIL released
//! (`quadsmc_env::VecEnv`; same-step, next-step or no autoreset).
//!
//! The info dicts follow gymnasium's vector convention exactly as `SyncVectorEnv` in the same
//! `AutoresetMode` builds them from the single env's infos: every key `k` has a boolean mask
//! `_k`. Same-step: an env whose episode ended in the step has its last observation in
//! `info["final_obs"]` (an object array) and its last info in `info["final_info"]`, while the
//! top-level `time`/`errors` of that env are those of its new episode. Next-step and disabled:
//! the ended env's `end_reason` and `metrics` are top-level (masked), as the single env's last
//! info has them; a next-step reset step has the new episode's `time`/`errors`.

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyRuntimeError;
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use quadsmc_controllers::vec_env_with_inner_loop;
use quadsmc_env::{AutoresetMode, Cancel, StepInfo, VecEnv, ACT_DIM};

use crate::pool::ProcessPool;

use crate::convert::{read_action, seed_from_py};
use crate::envs::{reference_path, state_dict, PyEnvConfig};
use crate::error::{detached, guard, interruptible, Error, Result};
use crate::options::from_py;

/// Physics steps (envs × substeps) from which a vector step watches for Ctrl-C (below it a step
/// takes milliseconds at most and a watcher thread would cost more than the step).
const INTERRUPTIBLE_STEPS: usize = 20_000;

/// Most envs one vector env holds: each is a rapier world; far more would exhaust memory (and a
/// failed allocation aborts instead of raising).
pub const MAX_ENVS: usize = quadsmc_env::limits::MAX_NUM_ENVS;

/// What `VecEnv.step` returns.
type StepOut<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f32>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyDict>,
);

/// N environments of one configuration. `step(actions)` steps them all in parallel (rayon, GIL
/// released); env `i` after `reset(seed=s)` follows the single `Env` reset with `s + i`.
#[pyclass(name = "VecEnv", module = "quadsmc._core")]
pub struct PyVecEnv {
    venv: VecEnv,
    config: PyEnvConfig,
    actions: Vec<f32>,
    pool: Option<ProcessPool>,
    num_threads: Option<usize>,
    poisoned: bool,
}

/// The private pool with threads in this process (restarted after a fork), if there is one.
fn process_pool(pool: &mut Option<ProcessPool>) -> Result<Option<&rayon::ThreadPool>> {
    Ok(match pool {
        Some(p) => Some(p.get().map_err(PyRuntimeError::new_err)?),
        None => None,
    })
}

fn all_true<'py>(py: Python<'py>, n: usize) -> Bound<'py, PyArray1<bool>> {
    PyArray1::from_vec(py, vec![true; n])
}

fn mask<'py>(py: Python<'py>, m: &[bool]) -> Bound<'py, PyArray1<bool>> {
    PyArray1::from_slice(py, m)
}

/// Sets `d[key] = value` and `d["_" + key] = mask`.
fn put<'py>(
    d: &Bound<'py, PyDict>,
    key: &str,
    value: impl IntoPyObject<'py>,
    m: &Bound<'py, PyArray1<bool>>,
) -> Result<()> {
    d.set_item(key, value)?;
    d.set_item(format!("_{key}"), m)?;
    Ok(())
}

fn rows<'py, const K: usize>(
    py: Python<'py>,
    n: usize,
    f: impl Fn(usize) -> [f64; K],
) -> Result<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = (0..n).flat_map(f).collect();
    Ok(PyArray1::from_vec(py, flat).reshape([n, K])?)
}

/// An object array of length `n` with `None` where `value(i)` is `None`.
fn object_array<'py>(
    py: Python<'py>,
    n: usize,
    value: impl Fn(usize) -> Result<Option<Bound<'py, PyAny>>>,
) -> Result<Bound<'py, PyAny>> {
    let np = py.import(intern!(py, "numpy"))?;
    let kw = PyDict::new(py);
    kw.set_item("dtype", py.get_type::<pyo3::types::PyAny>())?;
    let arr = np
        .getattr(intern!(py, "full"))?
        .call((n, py.None()), Some(&kw))?;
    for i in 0..n {
        if let Some(v) = value(i)? {
            arr.set_item(i, v)?;
        }
    }
    Ok(arr)
}

impl PyVecEnv {
    fn num_envs(&self) -> usize {
        self.venv.num_envs()
    }

    /// Reset info of the envs flagged in `reset`: time and errors (zeros elsewhere).
    fn reset_info<'py>(&self, py: Python<'py>, reset: &[bool]) -> Result<Bound<'py, PyDict>> {
        let n = self.num_envs();
        let envs = self.venv.envs();
        let d = PyDict::new(py);
        let m = mask(py, reset);
        let pick = |i: usize, v: f64| if reset[i] { v } else { 0.0 };
        let times: Vec<f64> = (0..n)
            .map(|i| pick(i, envs[i].simulator().time()))
            .collect();
        put(&d, "time", PyArray1::from_vec(py, times), &m)?;
        put(
            &d,
            "errors",
            rows(py, n, |i| envs[i].errors().map(|e| pick(i, e)))?,
            &m,
        )?;
        put(
            &d,
            "wind",
            rows(py, n, |i| envs[i].simulator().wind().map(|e| pick(i, e)))?,
            &m,
        )?;
        Ok(d)
    }

    /// The `final_info` dict of the envs flagged in `done`.
    fn final_info<'py>(
        &self,
        py: Python<'py>,
        infos: &[StepInfo],
        done: &[bool],
    ) -> Result<Bound<'py, PyDict>> {
        let n = infos.len();
        let d = PyDict::new(py);
        let m = mask(py, done);
        let pick = |i: usize, v: f64| if done[i] { v } else { 0.0 };
        let times: Vec<f64> = (0..n).map(|i| pick(i, infos[i].time)).collect();
        put(&d, "time", PyArray1::from_vec(py, times), &m)?;
        put(
            &d,
            "errors",
            rows(py, n, |i| infos[i].errors.map(|e| pick(i, e)))?,
            &m,
        )?;
        put(
            &d,
            "wind",
            rows(py, n, |i| infos[i].wind.map(|e| pick(i, e)))?,
            &m,
        )?;
        Self::end_info(py, &d, infos, done)?;
        Ok(d)
    }

    /// Puts `end_reason` and `metrics` of the envs flagged in `done` into `d`.
    fn end_info<'py>(
        py: Python<'py>,
        d: &Bound<'py, PyDict>,
        infos: &[StepInfo],
        done: &[bool],
    ) -> Result<()> {
        let n = infos.len();
        let m = mask(py, done);
        let pick = |i: usize, v: f64| if done[i] { v } else { 0.0 };
        let reasons = object_array(py, n, |i| {
            Ok(match (done[i], infos[i].end) {
                (true, Some(e)) => Some(e.name().into_pyobject(py)?.into_any()),
                _ => None,
            })
        })?;
        put(d, "end_reason", reasons, &m)?;
        let metrics = PyDict::new(py);
        let stats = |i: usize| infos[i].stats;
        let steps: Vec<i64> = (0..n)
            .map(|i| if done[i] { stats(i).steps as i64 } else { 0 })
            .collect();
        put(&metrics, "steps", PyArray1::from_vec(py, steps), &m)?;
        let seconds: Vec<f64> = (0..n).map(|i| pick(i, stats(i).seconds)).collect();
        put(&metrics, "seconds", PyArray1::from_vec(py, seconds), &m)?;
        let total: Vec<f64> = (0..n).map(|i| pick(i, stats(i).total_reward)).collect();
        put(&metrics, "total_reward", PyArray1::from_vec(py, total), &m)?;
        put(
            &metrics,
            "ise",
            rows(py, n, |i| stats(i).ise.map(|v| pick(i, v)))?,
            &m,
        )?;
        put(
            &metrics,
            "iae",
            rows(py, n, |i| stats(i).iae.map(|v| pick(i, v)))?,
            &m,
        )?;
        put(
            &metrics,
            "max_abs",
            rows(py, n, |i| stats(i).max_abs.map(|v| pick(i, v)))?,
            &m,
        )?;
        put(
            &metrics,
            "mse",
            rows(py, n, |i| stats(i).mse().map(|v| pick(i, v)))?,
            &m,
        )?;
        put(
            &metrics,
            "rmse",
            rows(py, n, |i| stats(i).mse().map(|v| pick(i, v.sqrt())))?,
            &m,
        )?;
        put(d, "metrics", metrics, &m)?;
        Ok(())
    }
}

#[pymethods]
impl PyVecEnv {
    /// `num_envs` environments of `config`; `num_threads` sizes a private rayon pool (`None`:
    /// rayon's global pool, one thread per core); `autoreset_mode` is `"same_step"`,
    /// `"next_step"` or `"disabled"`.
    #[new]
    #[pyo3(signature = (config, num_envs, num_threads = None, autoreset_mode = "same_step"))]
    fn new(
        config: PyEnvConfig,
        num_envs: &Bound<'_, PyAny>,
        num_threads: Option<&Bound<'_, PyAny>>,
        autoreset_mode: &str,
    ) -> Result<Self> {
        // Counts through the strict bridge: `True` or a float is a `TypeError`, a negative
        // count a `ValueError`, each naming the argument.
        let num_envs: usize = from_py(num_envs, "num_envs")?;
        let num_threads: Option<usize> = match num_threads {
            Some(t) => from_py(t, "num_threads")?,
            None => None,
        };
        let mode: AutoresetMode = autoreset_mode.parse()?;
        if num_envs == 0 {
            return Err(Error::value("num_envs must be >= 1, got 0"));
        }
        if num_envs > MAX_ENVS {
            return Err(Error::value(format!(
                "num_envs must be <= {MAX_ENVS} (each env is a physics world), got {num_envs}"
            )));
        }
        let pool = match num_threads {
            None => None,
            Some(0) => return Err(Error::value("num_threads must be >= 1, got 0")),
            Some(k) if k > quadsmc_env::limits::MAX_THREADS => {
                return Err(Error::value(format!(
                    "num_threads must be <= {}, got {k}",
                    quadsmc_env::limits::MAX_THREADS
                )))
            }
            Some(k) => Some(ProcessPool::new(k).map_err(PyRuntimeError::new_err)?),
        };
        let inner = config.inner.clone();
        let venv = guard("VecEnv()", || {
            Ok(vec_env_with_inner_loop(inner, num_envs)?.with_autoreset(mode))
        })?;
        Ok(Self {
            venv,
            config,
            actions: vec![0.0; num_envs * ACT_DIM],
            pool,
            num_threads,
            poisoned: false,
        })
    }

    #[getter(num_envs)]
    fn get_num_envs(&self) -> usize {
        self.num_envs()
    }

    #[getter]
    fn num_threads(&self) -> Option<usize> {
        self.num_threads
    }

    /// Length of each env's observation row: 24, or 27 with `observe_wind`.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.venv.obs_dim()
    }

    #[getter]
    fn config(&self) -> PyEnvConfig {
        self.config.clone()
    }

    /// `"same_step"`, `"next_step"` or `"disabled"`.
    #[getter]
    fn autoreset_mode(&self) -> &'static str {
        self.venv.autoreset().name()
    }

    /// Resets every env: env `i` with `seed + i` (`seed=None`: each draws its next episode), or
    /// with `seeds[i]` when a list of per-env seeds (ints or None) is given. With `mask` (bools,
    /// one per env) only the envs flagged are reset; the others keep their rows and the info has
    /// only the reset envs' entries.
    #[pyo3(signature = (seed = None, seeds = None, mask = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
        seeds: Option<&Bound<'py, PyAny>>,
        mask: Option<Vec<bool>>,
    ) -> Result<(Bound<'py, PyArray2<f32>>, Bound<'py, PyDict>)> {
        let n = self.num_envs();
        let mask = mask.unwrap_or_else(|| vec![true; n]);
        let per_env: Vec<Option<u64>> = match seeds {
            Some(list) if !list.is_none() => {
                if seed.is_some_and(|s| !s.is_none()) {
                    return Err(Error::value("pass either seed or seeds, not both"));
                }
                let list = list.cast::<PyList>().map_err(|_| {
                    Error::value("seeds must be a list of ints or None, one per env")
                })?;
                if list.len() != n {
                    return Err(Error::value(format!(
                        "got {} seeds for {n} envs",
                        list.len()
                    )));
                }
                list.iter()
                    .map(|s| seed_from_py(Some(&s)))
                    .collect::<Result<_>>()?
            }
            _ => {
                let s = seed_from_py(seed)?;
                (0..n)
                    .map(|i| s.map(|s| s.wrapping_add(i as u64)))
                    .collect()
            }
        };
        let pool = process_pool(&mut self.pool)?;
        let venv = &mut self.venv;
        let m = &mask;
        detached(py, "VecEnv.reset()", || {
            match pool {
                Some(p) => p.install(|| venv.reset_some(&per_env, m).map(|_| ())),
                None => venv.reset_some(&per_env, m).map(|_| ()),
            }?;
            Ok(())
        })
        .inspect_err(|e| self.poisoned |= e.is_panic())?;
        if mask.iter().all(|m| *m) {
            self.poisoned = false;
        }
        let obs = PyArray1::from_slice(py, self.venv.obs()).reshape([n, self.venv.obs_dim()])?;
        Ok((obs, self.reset_info(py, &mask)?))
    }

    /// Steps every env with its row of `actions` (`(num_envs, 4)`, floats in [-1, 1]; values
    /// outside are clipped by the env). Returns fresh arrays `(obs, rewards, terminated,
    /// truncated, info)`; rewards are float32.
    fn step<'py>(&mut self, py: Python<'py>, actions: &Bound<'py, PyAny>) -> Result<StepOut<'py>> {
        let n = self.num_envs();
        read_action(actions, &[n, ACT_DIM], &mut self.actions)?;
        if self.poisoned {
            return Err(PyRuntimeError::new_err(
                "the vector env was interrupted by an internal error; call reset()",
            )
            .into());
        }
        let physics_steps = n * self.venv.envs()[0].config().substeps;
        let pool = process_pool(&mut self.pool)?;
        let venv = &mut self.venv;
        let acts = &self.actions;
        let mut run = |cancel| -> Result<()> {
            match pool {
                Some(p) => p.install(|| venv.step_cancellable(acts, cancel)),
                None => venv.step_cancellable(acts, cancel),
            }?;
            Ok(())
        };
        // A step of many envs × many substeps can take seconds: watch for Ctrl-C then (an
        // interrupted step leaves the envs mixed, so the vector env needs a reset).
        let stepped = if physics_steps >= INTERRUPTIBLE_STEPS {
            interruptible(py, "VecEnv.step()", run)
        } else {
            detached(py, "VecEnv.step()", || run(Cancel::never()))
        };
        stepped.inspect_err(|e| self.poisoned |= e.is_panic())?;
        let v = &self.venv;
        let obs = PyArray1::from_slice(py, v.obs()).reshape([n, v.obs_dim()])?;
        let rewards = PyArray1::from_slice(py, v.rewards());
        let terminated = PyArray1::from_slice(py, v.terminated());
        let truncated = PyArray1::from_slice(py, v.truncated());
        let done: Vec<bool> = (0..n)
            .map(|i| v.terminated()[i] || v.truncated()[i])
            .collect();
        let infos = v.infos();
        let envs = v.envs();
        let info = PyDict::new(py);
        let m = all_true(py, n);
        // Same-step: envs that ended were reset in this step, so their top-level info is the new
        // episode's. Otherwise the top level is the step's (or a next-step reset's) own.
        let same_step = v.autoreset() == AutoresetMode::SameStep;
        let reset_now = |i: usize| same_step && done[i];
        let times: Vec<f64> = (0..n)
            .map(|i| {
                if reset_now(i) {
                    envs[i].simulator().time()
                } else {
                    infos[i].time
                }
            })
            .collect();
        put(&info, "time", PyArray1::from_vec(py, times), &m)?;
        put(
            &info,
            "errors",
            rows(py, n, |i| {
                if reset_now(i) {
                    envs[i].errors()
                } else {
                    infos[i].errors
                }
            })?,
            &m,
        )?;
        put(
            &info,
            "wind",
            rows(py, n, |i| {
                if reset_now(i) {
                    envs[i].simulator().wind()
                } else {
                    infos[i].wind
                }
            })?,
            &m,
        )?;
        if !same_step {
            if done.iter().any(|d| *d) {
                Self::end_info(py, &info, infos, &done)?;
            }
        } else if done.iter().any(|d| *d) {
            let fin = v.final_obs();
            let d = v.obs_dim();
            let final_obs = object_array(py, n, |i| {
                Ok(done[i].then(|| PyArray1::from_slice(py, &fin[i * d..(i + 1) * d]).into_any()))
            })?;
            let dm = mask(py, &done);
            put(&info, "final_obs", final_obs, &dm)?;
            put(&info, "final_info", self.final_info(py, infos, &done)?, &dm)?;
        }
        Ok((obs, rewards, terminated, truncated, info))
    }

    /// The true state of env `index` (see `Env.state`).
    fn state<'py>(&self, py: Python<'py>, index: usize) -> Result<Bound<'py, PyDict>> {
        let env = self.venv.envs().get(index).ok_or_else(|| {
            Error::value(format!(
                "index {index} out of range for {} envs",
                self.num_envs()
            ))
        })?;
        state_dict(py, env)
    }

    /// The reference positions over the episode, `(n, 3)` (the same for every env).
    #[pyo3(signature = (n = 200))]
    fn reference_path<'py>(&self, py: Python<'py>, n: usize) -> Result<Bound<'py, PyArray2<f64>>> {
        reference_path(py, &self.venv.envs()[0], n)
    }

    /// Pickles as a fresh (not yet reset) vector env of the same configuration.
    #[allow(clippy::type_complexity)]
    fn __reduce__(
        slf: &Bound<'_, Self>,
    ) -> Result<(Py<PyAny>, (PyEnvConfig, usize, Option<usize>, &'static str))> {
        let cls = slf.get_type().into_any().unbind();
        let me = slf.borrow();
        Ok((
            cls,
            (
                me.config.clone(),
                me.num_envs(),
                me.num_threads,
                me.autoreset_mode(),
            ),
        ))
    }

    fn __len__(&self) -> usize {
        self.num_envs()
    }

    fn __repr__(&self) -> String {
        format!(
            "VecEnv({}, num_envs={}, autoreset_mode={:?})",
            self.config.describe(),
            self.num_envs(),
            self.autoreset_mode()
        )
    }
}
