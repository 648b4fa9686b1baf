//! `quadsmc.control.tuning`: the controllers crate's PSO tuner (`tune`, over
//! `quadsmc_controllers::tuning::TuneOptions`), locally or with every batch of evaluations
//! handed to a Python executor (`quadsmc.distributed.RayExecutor`), whose workers call
//! `evaluate_batch`.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use numpy::{PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quadsmc_controllers::check_flight_size;
use quadsmc_controllers::tuning::{
    tune_with_on, ActuatorDemand, Evaluation, Executor, Observer, Progress, TuneOptions,
    TuningError, TuningProblem,
};

use crate::convert::scenario_or_hover;
use crate::error::{detached, interruptible, Error, Result};
use crate::options::to_py;
use crate::options::{options, Keywords};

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
                // The record's count: an external executor does not tick per evaluation.
                ("evaluations", r.evaluations as f64),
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

/// Hands each batch to a Python callable `executor(problem_json, positions)` (`positions` a
/// float64 array `(n, dims)`) that returns a list of JSON arrays of evaluations (one per chunk,
/// in order, each as `evaluate_batch` wrote it). The first Python exception is kept and
/// re-raised by `tune` as it was (a Ray task's error, `KeyboardInterrupt`).
struct PyExecutor {
    callback: Py<PyAny>,
    workers: usize,
    error: Option<PyErr>,
}

impl PyExecutor {
    fn call(
        &self,
        py: Python<'_>,
        problem: &str,
        positions: &[Vec<f64>],
    ) -> PyResult<Vec<Evaluation>> {
        let xs = PyArray2::from_vec2(py, positions)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
        let parts: Vec<String> = self.callback.call1(py, (problem, xs))?.extract(py)?;
        let mut out = Vec::with_capacity(positions.len());
        for (i, part) in parts.iter().enumerate() {
            let evals: Vec<Evaluation> = serde_json::from_str(part).map_err(|e| {
                pyo3::exceptions::PyValueError::new_err(format!(
                    "the executor's chunk {i} is not a list of evaluations: {e}"
                ))
            })?;
            out.extend(evals);
        }
        Ok(out)
    }
}

impl Executor for PyExecutor {
    fn evaluate(
        &mut self,
        problem: &TuningProblem,
        positions: &[Vec<f64>],
        _tick: &(dyn Fn(usize, usize) + Sync),
    ) -> std::result::Result<Vec<Evaluation>, TuningError> {
        let json = serde_json::to_string(problem).map_err(|e| TuningError::Executor {
            reason: format!("cannot serialise the problem: {e}"),
        })?;
        Python::attach(|py| {
            self.call(py, &json, positions).map_err(|e| {
                let reason = e.to_string();
                self.error.get_or_insert(e);
                TuningError::Executor { reason }
            })
        })
    }

    fn threads(&self) -> usize {
        self.workers
    }
}

/// The evaluations (JSON, a list of `{"cost", "outcome"}`) of `positions` (float64 `(n,
/// dims)`) for `problem` (a `TuningProblem` as JSON, what `tune` hands its executor), flown in
/// parallel on `threads` threads (default: one per core) with the GIL released; Ctrl-C stops
/// it. What a Ray task of `quadsmc.distributed` runs for one chunk: the same flights as the local
/// tuner, so the same costs, bit for bit.
#[pyfunction]
#[pyo3(signature = (problem, positions, *, threads = None))]
pub fn evaluate_batch(
    py: Python<'_>,
    problem: &str,
    positions: PyReadonlyArray2<'_, f64>,
    threads: Option<usize>,
) -> Result<String> {
    let problem: TuningProblem = serde_json::from_str(problem)
        .map_err(|e| Error::invalid("problem", format!("not a tuning problem: {e}")))?;
    problem.validate()?;
    check_flight_size(
        problem.flight.duration.unwrap_or(problem.scenario.duration),
        problem.sim.physics_dt,
        None,
    )?;
    let view = positions.as_array();
    if view.ncols() != problem.dims() {
        return Err(Error::invalid(
            "positions",
            format!(
                "has {} columns, the problem searches {} gains",
                view.ncols(),
                problem.dims()
            ),
        ));
    }
    quadsmc_env::limits::at_most(
        "positions",
        view.nrows(),
        quadsmc_env::limits::MAX_PARTICLES,
    )
    .map_err(TuningError::from)?;
    let xs: Vec<Vec<f64>> = view.rows().into_iter().map(|r| r.to_vec()).collect();
    let pool = TuneOptions {
        threads,
        ..TuneOptions::default()
    }
    .pool()?;
    let evals = interruptible(py, "evaluate_batch()", |cancel| {
        let mut problem = problem;
        problem.flight.cancel = cancel;
        let run = || quadsmc_controllers::tuning::evaluate_batch(&problem, &xs);
        let evals = match &pool {
            Some(p) => p.install(run),
            None => run(),
        };
        problem.check_cancelled()?;
        Ok(evals)
    })?;
    serde_json::to_string(&evals).map_err(|e| Error::value(e.to_string()))
}

/// The keywords of `tune(controller, scenario, **kwargs)`: [`TuneOptions`]' fields, the
/// simulator's at the top level.
pub const TUNE_KEYWORDS: Keywords<'static> = Keywords {
    what: "tune()",
    known: &TuneOptions::KEYWORDS,
    sections: &[("sim", &TuneOptions::SIM_KEYWORDS)],
};

/// PSO-tunes a sliding-mode controller's gains (the paper's Section 5 settings by default:
/// `quadsmc_controllers::tuning::TuneOptions`) and returns the tuner's report as a dict (`gains`,
/// `best_cost`, `history`, `evaluations`, `wall_time_s`, `best_metrics`, ...). Runs in Rust with
/// the GIL released; `callback(event, info)` sees the progress; `fix` pins gains
/// (`{"lambda": 10.0}`, `{"k_psi": 0.5}`, ...), `bound` narrows their ranges
/// (`{"lambda": (0.0, 50.0)}`), both applied in the dict's order. The keywords are
/// [`TuneOptions`]' (the defaults, units and ranges are there, validated once by
/// [`TuneOptions::build`]).
#[pyfunction]
#[pyo3(signature = (controller = None, scenario = None, *, callback = None, executor = None, **kwargs))]
pub fn tune<'py>(
    py: Python<'py>,
    controller: Option<&Bound<'py, PyAny>>,
    scenario: Option<&Bound<'py, PyAny>>,
    callback: Option<Py<PyAny>>,
    executor: Option<Bound<'py, PyAny>>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> Result<Bound<'py, PyAny>> {
    let kwargs = match controller.filter(|c| !c.is_none()) {
        None => kwargs.cloned(),
        Some(c) => {
            if kwargs.is_some_and(|k| k.contains("controller").unwrap_or(false)) {
                return Err(Error::type_error(
                    "tune() got multiple values for argument 'controller'",
                ));
            }
            let k = match kwargs {
                Some(k) => k.copy()?,
                None => PyDict::new(py),
            };
            k.set_item("controller", c)?;
            Some(k)
        }
    };
    let opts: TuneOptions = options(kwargs.as_ref(), &TUNE_KEYWORDS)?;
    let scenario = scenario_or_hover(scenario)?;
    let (problem, pso) = opts.build(scenario)?;
    // The fitness flies without recording, but refuse what a front end could not fly back.
    check_flight_size(
        opts.duration.unwrap_or(problem.scenario.duration),
        problem.sim.physics_dt,
        None,
    )?;
    let mut observer = PyObserver {
        callback,
        done: AtomicUsize::new(0),
        every: (opts.particles / 10).max(1),
        error: Mutex::new(None),
    };
    let result = match executor.filter(|e| !e.is_none()) {
        None => interruptible(py, "tune()", |cancel| {
            let mut problem = problem.clone();
            problem.flight.cancel = cancel;
            Ok(opts.run(&problem, &pso, &mut observer))
        }),
        Some(ex) => {
            // On the calling thread: the executor's Python code then runs on the main thread,
            // where Ctrl-C raises `KeyboardInterrupt` inside it (and so stops the run).
            let workers = match ex.getattr("workers") {
                Ok(w) => w.extract::<usize>().unwrap_or(1),
                Err(_) => 1,
            };
            let mut exec = PyExecutor {
                callback: ex.unbind(),
                workers,
                error: None,
            };
            let r = detached(py, "tune()", || {
                Ok(tune_with_on(
                    &problem,
                    &pso,
                    opts.method,
                    &mut observer,
                    &mut exec,
                ))
            });
            if let Some(e) = exec.error.take() {
                return Err(e.into());
            }
            r
        }
    };
    if let Some(e) = observer.error.lock().expect("not poisoned").take() {
        return Err(e.into());
    }
    let result = result??;
    let demand = detached(py, "tune()", || {
        Ok(ActuatorDemand::of_gains(&problem, &result.gains)?)
    })?;
    let report = to_py(py, &result.report(&problem, &pso))?;
    report.set_item("method", opts.method.name())?;
    report.set_item("demand", to_py(py, &demand)?)?;
    Ok(report)
}
