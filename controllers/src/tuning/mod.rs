//! PSO gain tuning (the paper's Section 5), parallel and reproducible.
//!
//! * [`pso`]: the optimiser, generic over the cost ([`minimize`], [`minimize_batch`]); its
//!   semantics (iterations, boundary handling, velocity clamp, reproducibility) are documented
//!   there. [`method`]: the other searches ([`TuneMethod`]: log-scale PSO, staged, CMA-ES, ...)
//!   on the same budget.
//! * [`observer`]: what every method reports after each batch ([`IterationRecord`],
//!   [`Progress`]) to an [`Observer`], which may stop the run.
//! * [`GainSpace`]: which gains are searched, which are fixed.
//! * [`Cost`]: CF1, CF2 or a weighted sum of named metrics.
//! * [`TuningProblem`]: scenario + simulator + controller + cost; one evaluation is one
//!   closed-loop flight, failed flights are penalised by the documented [`Penalty`] rule.
//! * [`TuneOptions`]: a run's settings by name with the paper's defaults, what the front ends
//!   (the `tune` example, Python) build a problem and PSO settings from.
//! * [`tune`]: the whole run, evaluating each iteration's swarm in parallel on the current
//!   rayon pool, returning the best gains as an [`SmcGains`] preset plus the history.
//! * [`Executor`]: where each batch of evaluations runs ([`Local`]: rayon; the Python binding's
//!   Ray executor: chunks on a cluster); every method takes one ([`tune_on`], [`tune_with_on`]).
//!
//! ```no_run
//! use quadsmc_controllers::tuning::{tune, TuningProblem};
//! use quadsmc_controllers::LawKind;
//! use quadsmc_env::{BackendKind, Scenario};
//! let problem = TuningProblem::paper(LawKind::ModifiedExponential, Scenario::preset("hover")?, BackendKind::Analytic);
//! let result = tune(&problem, &problem.pso_config(0), &mut ())?;
//! result.gains.save("msmc_hover.json".as_ref())?;
//! println!("CF1 {} after {} flights in {:.0} s", result.best_cost, result.pso.evaluations, result.pso.wall_time_s);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod cmaes;
pub mod cost;
pub mod demand;
pub mod executor;
pub mod fitness;
pub mod method;
pub mod observer;
pub mod options;
mod parallel;
pub mod pso;
pub mod space;

pub use cost::{Cost, CostTerm, Metric};
pub use demand::ActuatorDemand;
pub use executor::{evaluate_batch, Executor, Local};
pub use fitness::{Evaluation, Outcome, Penalty, TuningProblem};
pub use method::{tune_with, tune_with_on, TuneMethod};
pub use observer::{IterationRecord, Observer, OnIteration, Progress};
pub use options::TuneOptions;
pub use pso::{minimize, minimize_batch, BoundaryHandling, PsoConfig, PsoResult};
pub use space::GainSpace;

use serde::{Deserialize, Serialize};
use std::path::Path;
use thiserror::Error;

use crate::error::ControlError;
use crate::flight::metrics::{FlightMetrics, MetricOptions};
use crate::sliding_mode::presets::SmcGains;

/// Why a tuning run could not be set up or carried out. Every variant names what is wrong.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TuningError {
    /// A setting outside its valid range.
    #[error(transparent)]
    Invalid(#[from] quadsmc_env::FieldError),
    /// A batch cost function returned the wrong number of costs.
    #[error("the cost function returned {got} costs, expected {expected} (one per particle)")]
    CostCount {
        /// One cost per particle.
        expected: usize,
        /// What the function returned.
        got: usize,
    },
    /// Every particle of the run was infeasible: there are no gains to return.
    #[error("no feasible gains found: every evaluation was rejected ({reason})")]
    NoFeasible {
        /// Why the last rejected evaluation was rejected.
        reason: String,
    },
    /// The controllers or the simulator refused a setting.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// The executor could not fly a batch (a remote worker's error, a lost connection).
    #[error("the evaluation executor failed: {reason}")]
    Executor {
        /// The executor's message.
        reason: String,
    },
    /// A report that could not be written.
    #[error("cannot write `{path}`: {reason}")]
    File {
        /// The file.
        path: String,
        /// The operating system's or the serialiser's message.
        reason: String,
    },
}

impl From<quadsmc_env::ConfigError> for TuningError {
    fn from(e: quadsmc_env::ConfigError) -> Self {
        TuningError::Control(e.into())
    }
}

impl TuningError {
    /// An [`TuningError::Invalid`] for `field`.
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid(quadsmc_env::FieldError::new(field, reason))
    }
}

/// What [`tune`] returns.
#[derive(Clone, Debug, PartialEq)]
pub struct TuningResult {
    /// The best gains: a preset the controllers load directly ([`SmcGains::save`] /
    /// [`SmcGains::load`]).
    pub gains: SmcGains,
    /// Their cost (penalised, as the swarm saw it).
    pub best_cost: f64,
    /// The best gains flown once more after the search (not counted in `pso.evaluations`).
    pub best: Evaluation,
    /// Every metric of that flight (with the chattering figures), if it finished.
    pub best_metrics: Option<FlightMetrics>,
    /// The search: best position and cost per iteration, evaluation count, wall time.
    pub pso: PsoResult,
    /// Names of the searched gains, in dimension order.
    pub names: Vec<String>,
    /// Threads of the rayon pool the swarm was evaluated on.
    pub threads: usize,
}

impl TuningResult {
    /// A serialisable record of the run (problem, settings, result, history, timings).
    pub fn report(&self, problem: &TuningProblem, pso: &PsoConfig) -> TuningReport {
        TuningReport {
            controller: self.gains.law.controller_name().to_string(),
            scenario: problem.scenario.name.clone(),
            backend: problem.sim.plant.backend.name().to_string(),
            cost: problem.cost.to_string(),
            names: self.names.clone(),
            gains: self.gains.clone(),
            best_cost: self.best_cost,
            best_position: self.pso.best_position.clone(),
            best: self.best.clone(),
            best_metrics: self.best_metrics.clone(),
            best_costs: self.pso.best_costs(),
            history: self.pso.history.clone(),
            evaluations: self.pso.evaluations,
            wall_time_s: self.pso.wall_time_s,
            evaluations_per_s: self.pso.evaluations_per_s(),
            threads: self.threads,
            stopped_early: self.pso.stopped_early,
            pso: pso.clone(),
            problem: problem.clone(),
        }
    }
}

/// A tuning run as written to disk by the example (and read back by front ends).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TuningReport {
    /// Display name of the tuned controller (`"MSMC"`, ...).
    pub controller: String,
    /// Name of the scenario flown.
    pub scenario: String,
    /// Name of the plant's backend.
    pub backend: String,
    /// The cost, as text (`"cf1"`, `"cf1 + 0.001*energy.u1"`, ...).
    pub cost: String,
    /// Names of the searched gains, in dimension order.
    pub names: Vec<String>,
    /// The best gains, as a preset.
    pub gains: SmcGains,
    /// Their (penalised) cost.
    pub best_cost: f64,
    /// Their position in the search space.
    pub best_position: Vec<f64>,
    /// The best gains flown once more after the search.
    pub best: Evaluation,
    /// Every metric of that flight, if it finished.
    pub best_metrics: Option<FlightMetrics>,
    /// Best cost after each iteration.
    pub best_costs: Vec<f64>,
    /// One record per iteration.
    pub history: Vec<IterationRecord>,
    /// Closed-loop flights flown by the search.
    pub evaluations: usize,
    /// Wall-clock time of the search, s.
    pub wall_time_s: f64,
    /// Flights per second.
    pub evaluations_per_s: f64,
    /// Threads of the rayon pool.
    pub threads: usize,
    /// Whether the observer stopped the run before its last iteration.
    pub stopped_early: bool,
    /// The PSO settings.
    pub pso: PsoConfig,
    /// The problem.
    pub problem: TuningProblem,
}

impl TuningReport {
    /// Writes the report as pretty JSON (creating parent directories).
    pub fn save(&self, path: &Path) -> Result<(), TuningError> {
        let io = |e: std::io::Error| TuningError::File {
            path: path.display().to_string(),
            reason: e.to_string(),
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let text = serde_json::to_string_pretty(self).map_err(|e| TuningError::File {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        std::fs::write(path, text).map_err(io)
    }
}

/// Tunes `problem` with `pso` (its dimensions must be the problem's), evaluating each
/// iteration's swarm in parallel on the current rayon pool (`ThreadPool::install` chooses it).
/// `observer` sees every evaluation and iteration and may stop the run.
///
/// Deterministic: the same problem and seed give the same gains and history on any number of
/// threads (see [`pso`]).
pub fn tune<O: Observer>(
    problem: &TuningProblem,
    pso: &PsoConfig,
    observer: &mut O,
) -> Result<TuningResult, TuningError> {
    tune_on(problem, pso, observer, &mut Local)
}

/// [`tune`] with each iteration's swarm flown by `executor`. The same evaluations give the
/// same run, bit for bit, whatever the executor.
pub fn tune_on<O: Observer>(
    problem: &TuningProblem,
    pso: &PsoConfig,
    observer: &mut O,
    executor: &mut dyn Executor,
) -> Result<TuningResult, TuningError> {
    check(problem, pso)?;
    let threads = executor.threads();
    let mut last_infeasible = None;
    let result = pso::run(pso, observer, |positions, obs| {
        let tick = |k: usize, n: usize| obs.on_evaluation(k, n);
        let evals = executor.evaluate(problem, positions, &tick)?;
        let evals = executor::checked(evals, positions.len())?;
        problem.check_cancelled()?;
        let failed = evals.iter().filter(|e| e.failed()).count();
        if let Some(Outcome::Infeasible { reason }) = evals
            .iter()
            .map(|e| &e.outcome)
            .find(|o| matches!(o, Outcome::Infeasible { .. }))
        {
            last_infeasible = Some(reason.clone());
        }
        Ok(pso::Batch {
            costs: evals.into_iter().map(|e| e.cost).collect(),
            failed: Some(failed),
        })
    })?;
    finish(problem, result, threads, last_infeasible)
}

/// Validates a problem and PSO settings together (the PSO's dimensions must be the problem's).
pub(crate) fn check(problem: &TuningProblem, pso: &PsoConfig) -> Result<(), TuningError> {
    problem.validate()?;
    pso.validate()?;
    if pso.dims() != problem.dims() {
        return Err(TuningError::invalid(
            "bounds",
            format!(
                "the PSO has {} dimensions, the gain space searches {} ({})",
                pso.dims(),
                problem.dims(),
                problem.space.names().join(", ")
            ),
        ));
    }
    Ok(())
}

/// The end of every tuning run: the best position's gains, flown once more with every metric.
/// `last_infeasible` explains an all-infeasible run.
pub(crate) fn finish(
    problem: &TuningProblem,
    result: PsoResult,
    threads: usize,
    last_infeasible: Option<String>,
) -> Result<TuningResult, TuningError> {
    let gains =
        problem
            .space
            .gains(&result.best_position)
            .map_err(|e| TuningError::NoFeasible {
                reason: last_infeasible.unwrap_or_else(|| e.to_string()),
            })?;
    let best = problem.evaluate_gains(&gains);
    let best_metrics = match &best.outcome {
        Outcome::Finished { .. } => {
            let flight = problem.job(&gains).fly()?;
            let opts = MetricOptions {
                settle_band: problem.metrics.settle_band,
                ..MetricOptions::default()
            };
            Some(flight.metrics(&opts))
        }
        _ => None,
    };
    Ok(TuningResult {
        gains,
        best_cost: result.best_cost,
        best,
        best_metrics,
        names: problem.space.names(),
        threads,
        pso: result,
    })
}
