//! `tune` and `reproduce`: the controllers crate's PSO tuner and Table 3 reproduction.

use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use quadsmc_controllers::reproduce::{run as run_reproduction, ReproduceOptions};
use quadsmc_controllers::tuning::{
    tune as run_tuning, BoundaryHandling, Cost, Observer, Progress, TuningError, TuningProblem,
};
use quadsmc_controllers::{LawKind, SmcGains};
use quadsmc_env::{ActuatorMode, BackendKind};

use crate::config::scenario_from_py;
use crate::errors::{catch, config_error, panic_error};
use crate::fly::to_py;
use crate::policy::control_error;

fn tuning_error(e: TuningError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Reports to a Python callback `callback(event, info)`: `"evaluation"` (throttled) with the
/// evaluations done, `"iteration"` with the iteration's record. An exception in the callback
/// (or Ctrl-C, when the run is on the main thread) stops the run and is re-raised.
struct PyObserver {
    callback: Option<Py<PyAny>>,
    done: AtomicUsize,
    every: usize,
    error: Mutex<Option<PyErr>>,
}

impl PyObserver {
    fn call(&self, event: &str, info: &[(&str, f64)]) -> bool {
        let Some(cb) = &self.callback else {
            return true;
        };
        Python::attach(|py| {
            let r = (|| -> PyResult<()> {
                py.check_signals()?;
                let d = pyo3::types::PyDict::new(py);
                for (k, v) in info {
                    d.set_item(*k, *v)?;
                }
                cb.call1(py, (event, d))?;
                Ok(())
            })();
            match r {
                Ok(()) => true,
                Err(e) => {
                    let mut slot = self.error.lock().expect("not poisoned");
                    slot.get_or_insert(e);
                    false
                }
            }
        })
    }

    fn failed(&self) -> bool {
        self.error.lock().expect("not poisoned").is_some()
    }
}

impl Observer for PyObserver {
    // `is_multiple_of` is Rust 1.87; the workspace supports 1.86.
    #[allow(clippy::manual_is_multiple_of)]
    fn on_evaluation(&self, _done: usize, _of: usize) {
        let n = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if n % self.every == 0 && !self.failed() {
            self.call("evaluation", &[("evaluations", n as f64)]);
        }
    }

    fn on_iteration(&mut self, p: &Progress<'_>) -> ControlFlow<()> {
        let r = p.record;
        let ok = self.call(
            "iteration",
            &[
                ("iteration", r.iteration as f64),
                ("iterations", p.iterations as f64),
                ("best_cost", r.best_cost),
                ("iteration_best", r.iteration_best),
                ("iteration_median", r.iteration_median),
                ("failed", r.failed as f64),
                ("evaluations", self.done.load(Ordering::Relaxed) as f64),
                ("elapsed_s", p.elapsed_s),
            ],
        );
        if ok && !self.failed() {
            ControlFlow::Continue(())
        } else {
            ControlFlow::Break(())
        }
    }
}

/// PSO-tunes a sliding-mode controller's gains (the paper's Section 5 settings by default) and
/// returns the tuner's report as a dict (`gains`, `best_cost`, `history`, `evaluations`,
/// `wall_time_s`, `best_metrics`, ...). Runs in Rust with the GIL released; `callback(event,
/// info)` sees the progress; `fix` pins gains (`{"lambda": 10.0}`, `{"k3": 0.5}`, ...).
#[pyfunction]
#[pyo3(signature = (
    controller = "msmc",
    scenario = None,
    *,
    backend = "analytic",
    actuator = "wrench",
    cost = None,
    particles = 200,
    iterations = 50,
    seed = 0,
    duration = None,
    lower = 0.0,
    upper = 500.0,
    inertia = 0.8,
    cognitive = 0.8,
    social = 1.2,
    velocity_clamp = None,
    boundary = "absorb",
    fix = None,
    warm_start = false,
    threads = None,
    callback = None,
))]
#[allow(clippy::too_many_arguments)]
pub fn tune<'py>(
    py: Python<'py>,
    controller: &str,
    scenario: Option<&Bound<'py, PyAny>>,
    backend: &str,
    actuator: &str,
    cost: Option<&str>,
    particles: usize,
    iterations: usize,
    seed: u64,
    duration: Option<f64>,
    lower: f64,
    upper: f64,
    inertia: f64,
    cognitive: f64,
    social: f64,
    velocity_clamp: Option<f64>,
    boundary: &str,
    fix: Option<BTreeMap<String, f64>>,
    warm_start: bool,
    threads: Option<usize>,
    callback: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let law: LawKind = controller.parse().map_err(control_error)?;
    let scenario = match scenario {
        Some(s) => scenario_from_py(s)?,
        None => quadsmc_env::Scenario::preset("hover").map_err(config_error)?,
    };
    let backend: BackendKind = backend.parse().map_err(config_error)?;
    let mut problem = TuningProblem::paper(law, scenario, backend);
    problem.sim.actuator.mode = actuator.parse::<ActuatorMode>().map_err(config_error)?;
    if let Some(c) = cost {
        problem.cost = c.parse::<Cost>().map_err(tuning_error)?;
    }
    problem.flight.duration = duration;
    crate::fly::check_flight_size(
        duration.unwrap_or(problem.scenario.duration),
        problem.sim.physics_dt,
        None,
    )?;
    for (name, value) in fix.unwrap_or_default() {
        problem.space = problem
            .space
            .clone()
            .fix(&name, value)
            .map_err(tuning_error)?;
    }
    let mut pso = problem.pso_config(seed);
    pso.particles = particles;
    pso.iterations = iterations;
    pso.bounds = vec![[lower, upper]; problem.dims()];
    pso.inertia = inertia;
    pso.cognitive = cognitive;
    pso.social = social;
    pso.velocity_clamp = velocity_clamp;
    pso.boundary = boundary.parse::<BoundaryHandling>().map_err(tuning_error)?;
    if warm_start {
        pso.initial = vec![problem
            .space
            .position(&SmcGains::paper(law))
            .map_err(tuning_error)?];
    }
    problem.validate().map_err(tuning_error)?;
    pso.validate().map_err(tuning_error)?;
    let pool = match threads {
        None => None,
        Some(0) => return Err(PyValueError::new_err("threads must be >= 1, got 0")),
        Some(k) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(k)
                .build()
                .map_err(|e| PyRuntimeError::new_err(format!("cannot start {k} threads: {e}")))?,
        ),
    };
    let mut observer = PyObserver {
        callback,
        done: AtomicUsize::new(0),
        every: (particles / 10).max(1),
        error: Mutex::new(None),
    };
    let result = py
        .detach(|| {
            catch(|| match &pool {
                Some(p) => p.install(|| run_tuning(&problem, &pso, &mut observer)),
                None => run_tuning(&problem, &pso, &mut observer),
            })
        })
        .map_err(|m| panic_error("tune()", &m))?;
    if let Some(e) = observer.error.lock().expect("not poisoned").take() {
        return Err(e);
    }
    let result = result.map_err(tuning_error)?;
    to_py(py, &result.report(&problem, &pso))
}

/// Flies the paper's Table 3 reproduction (`quadsmc_controllers::reproduce`) with the GIL
/// released; returns `(table, report)`: the printed report and its data as a dict.
#[pyfunction]
#[pyo3(signature = (
    *,
    backend = "rapier",
    ground = false,
    scenarios = None,
    both_boundaries = true,
    tilt_limit = None,
))]
pub fn reproduce<'py>(
    py: Python<'py>,
    backend: &str,
    ground: bool,
    scenarios: Option<Vec<String>>,
    both_boundaries: bool,
    tilt_limit: Option<f64>,
) -> PyResult<(String, Bound<'py, PyAny>)> {
    let mut opts = ReproduceOptions {
        backend: backend.parse().map_err(config_error)?,
        ground,
        both_boundaries,
        ..Default::default()
    };
    opts.cascade.tilt_limit = tilt_limit;
    if let Some(s) = scenarios {
        opts.scenarios = s;
    }
    let report = py
        .detach(|| catch(|| run_reproduction(&opts)))
        .map_err(|m| panic_error("reproduce()", &m))?
        .map_err(control_error)?;
    Ok((report.table(), to_py(py, &report)?))
}
