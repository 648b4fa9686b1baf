//! The bookkeeping every cold-start method shares: the flights counted against the budget,
//! the best of the problem's own cost, one [`IterationRecord`] per batch reported to the
//! observer, and the stop (budget spent or observer's `Break`) that ends every stage.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use crate::tuning::executor::{self, Executor};
use crate::tuning::observer::{IterationRecord, Observer, Progress};
use crate::tuning::{Evaluation, Outcome, PsoResult, TuningError, TuningProblem};

/// Counts flights against the budget, keeps the best of the problem's own cost, reports each
/// batch to the observer and writes the history.
pub(super) struct Tracker<'a, O: Observer> {
    observer: &'a mut O,
    executor: &'a mut dyn Executor,
    start: Instant,
    pub(super) budget: usize,
    /// Batches per run, for the progress display.
    batches: usize,
    pub(super) evaluations: usize,
    best_cost: f64,
    best_position: Vec<f64>,
    history: Vec<IterationRecord>,
    stopped: bool,
    /// Whether the observer (not the budget) stopped the run.
    interrupted: bool,
    last_infeasible: Option<String>,
}

impl<'a, O: Observer> Tracker<'a, O> {
    pub(super) fn new(
        problem: &TuningProblem,
        observer: &'a mut O,
        executor: &'a mut dyn Executor,
        budget: usize,
        batch: usize,
    ) -> Self {
        Self {
            observer,
            executor,
            start: Instant::now(),
            budget,
            batches: budget.div_ceil(batch.max(1)),
            evaluations: 0,
            best_cost: problem.penalty.infeasible(),
            best_position: Vec::new(),
            history: Vec::new(),
            stopped: false,
            interrupted: false,
            last_infeasible: None,
        }
    }

    /// Flies every position (gain units, the main problem's dimensions) of `stage`; `None`
    /// when the budget or an observer stops the run. `counts` says whether the stage's cost is
    /// the main problem's (a stage on another cost does not update the best).
    pub(super) fn evaluate(
        &mut self,
        stage: &TuningProblem,
        xs: &[Vec<f64>],
        counts: bool,
    ) -> Result<Option<Vec<Evaluation>>, TuningError> {
        if self.stopped || self.evaluations + xs.len() > self.budget {
            self.stopped = true;
            return Ok(None);
        }
        let observer = &*self.observer;
        let tick = |k: usize, n: usize| observer.on_evaluation(k, n);
        let evals = self.executor.evaluate(stage, xs, &tick)?;
        let evals = executor::checked(evals, xs.len())?;
        stage.check_cancelled()?;
        self.evaluations += xs.len();
        if let Some(Outcome::Infeasible { reason }) = evals
            .iter()
            .map(|e| &e.outcome)
            .find(|o| matches!(o, Outcome::Infeasible { .. }))
        {
            self.last_infeasible = Some(reason.clone());
        }
        let costs: Vec<f64> = evals.iter().map(|e| e.cost).collect();
        if counts {
            for (x, &c) in xs.iter().zip(&costs) {
                if c < self.best_cost || self.best_position.is_empty() {
                    self.best_cost = c;
                    self.best_position.clone_from(x);
                }
            }
        } else if self.best_position.is_empty() {
            self.best_position.clone_from(&xs[0]);
        }
        let mut sorted = costs.clone();
        sorted.sort_by(f64::total_cmp);
        let m = sorted.len();
        let record = IterationRecord {
            iteration: self.history.len() + 1,
            evaluations: self.evaluations,
            best_cost: self.best_cost,
            best_position: self.best_position.clone(),
            iteration_best: sorted[0],
            iteration_median: 0.5 * (sorted[(m - 1) / 2] + sorted[m / 2]),
            failed: evals.iter().filter(|e| e.failed()).count(),
        };
        let progress = Progress {
            record: &record,
            iterations: self.batches,
            elapsed_s: self.start.elapsed().as_secs_f64(),
        };
        if self.observer.on_iteration(&progress).is_break() {
            self.stopped = true;
            self.interrupted = true;
        }
        self.history.push(record);
        Ok(Some(evals))
    }

    pub(super) fn into_result(self) -> (PsoResult, Option<String>) {
        let stopped_early = self.interrupted;
        (
            PsoResult {
                best_position: self.best_position,
                best_cost: self.best_cost,
                history: self.history,
                evaluations: self.evaluations,
                stopped_early,
                wall_time_s: self.start.elapsed().as_secs_f64(),
            },
            self.last_infeasible,
        )
    }
}

/// Stops the inner PSO loop once the tracker has stopped.
pub(super) struct StopFlag<'a>(pub(super) &'a AtomicBool);

impl Observer for StopFlag<'_> {
    fn on_iteration(&mut self, _: &Progress<'_>) -> ControlFlow<()> {
        if self.0.load(Ordering::Relaxed) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}
