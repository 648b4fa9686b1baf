//! `_core.bench_native` and `_core.bench_workload`: the Rust throughput harness
//! (`quadsmc_env::bench`) for `quadsmc bench` and the peers comparison.

use pyo3::prelude::*;
use pyo3::types::PyDict;
use quadsmc_controllers::env_inner_loop;
use quadsmc_env::bench::{self, Actions, Case, Layer, Workload};

use crate::envs::PyEnvConfig;
use crate::error::{interruptible, Error, Result};

fn actions_name(a: Actions) -> &'static str {
    match a {
        Actions::Hover => "hover",
        Actions::Random => "random",
    }
}

/// `{"name", "scenario" (JSON), "actions" ("hover" or "random")}` of a workload (`flight`,
/// `ground`, or a scenario flown with the hover action).
#[pyfunction]
pub fn bench_workload(py: Python<'_>, workload: &str) -> Result<Py<PyDict>> {
    let w = Workload::named(workload)?;
    let d = PyDict::new(py);
    d.set_item("name", &w.name)?;
    d.set_item(
        "scenario",
        serde_json::to_string(&w.scenario).map_err(|e| Error::invalid("scenario", e))?,
    )?;
    d.set_item("actions", actions_name(w.actions))?;
    Ok(d.unbind())
}

/// The harness on `config` (its scenario, backend and substeps) with `workload`'s actions:
/// `layer` `"env"` (one env, reset as episodes end), `"vector"` (`num_envs` envs, same-step
/// auto-reset) or `"simulator"`; `repeats` samples of at least `physics_steps` physics steps and
/// `min_seconds` each, in a pool of `threads` (None: one per core). Returns the medians
/// (`env_steps_per_s`, `physics_steps_per_s`, `physics_steps_per_cpu_s`), the samples and what
/// ran.
#[pyfunction]
#[pyo3(signature = (config, workload="flight", layer="env", num_envs=1, threads=None, physics_steps=1000, min_seconds=0.0, repeats=1))]
#[allow(clippy::too_many_arguments)]
pub fn bench_native(
    py: Python<'_>,
    config: PyEnvConfig,
    workload: &str,
    layer: &str,
    num_envs: usize,
    threads: Option<usize>,
    physics_steps: u64,
    min_seconds: f64,
    repeats: usize,
) -> Result<Py<PyDict>> {
    let layer: Layer = layer
        .parse()
        .map_err(|e: String| Error::invalid("layer", e))?;
    if !(min_seconds.is_finite() && min_seconds >= 0.0) {
        return Err(Error::invalid(
            "min_seconds",
            format!("must be finite and >= 0, got {min_seconds}"),
        ));
    }
    let mut case = Case {
        num_envs,
        threads,
        physics_steps,
        min_seconds,
        repeats,
        ..Case::new(layer, Workload::named(workload)?)
    };
    let inner = config.inner.clone();
    // Ctrl-C stops the measurement at its next batch (interruptible), even a long one.
    let r = interruptible(py, "bench_native()", |cancel| {
        case.cancel = cancel;
        let loop_ = env_inner_loop(&inner)?;
        Ok(bench::run_config(&case, inner, loop_.as_ref())?)
    })?;
    let d = PyDict::new(py);
    d.set_item("workload", &r.case.workload.name)?;
    d.set_item("actions", actions_name(r.case.workload.actions))?;
    d.set_item("layer", r.case.layer.name())?;
    d.set_item("backend", r.case.backend.name())?;
    d.set_item("substeps", r.case.substeps)?;
    d.set_item("num_envs", r.case.num_envs)?;
    d.set_item("threads", r.threads)?;
    d.set_item("world_size", r.world_size)?;
    d.set_item("env_steps_per_s", r.env_steps_per_s())?;
    d.set_item("physics_steps_per_s", r.physics_steps_per_s())?;
    d.set_item("physics_steps_per_cpu_s", r.physics_steps_per_cpu_s())?;
    d.set_item("episodes", r.episodes)?;
    let samples: Vec<_> = r
        .samples
        .iter()
        .map(|s| (s.env_steps, s.physics_steps, s.wall_s, s.cpu_s))
        .collect();
    d.set_item("samples", samples)?;
    Ok(d.unbind())
}
