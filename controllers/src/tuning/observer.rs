//! The progress protocol every tuning method reports through: one [`IterationRecord`] per
//! evaluated batch (a swarm iteration, a CMA-ES generation, a stage's swarm), handed to an
//! [`Observer`] as [`Progress`], which may stop the run. Progress bars, logs, Python callbacks
//! and the Ctrl-C handling of the front ends are observers.

use serde::{Deserialize, Serialize};
use std::ops::ControlFlow;

/// The state of the search after one iteration. Deterministic given the seed (no timings).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    /// 1-based; iteration 1 is the initial swarm.
    pub iteration: usize,
    /// Evaluations so far.
    pub evaluations: usize,
    /// Best cost found so far (the global best).
    pub best_cost: f64,
    /// Where it was found.
    pub best_position: Vec<f64>,
    /// Lowest cost among this iteration's evaluations.
    pub iteration_best: f64,
    /// Median cost of this iteration's evaluations.
    pub iteration_median: f64,
    /// Evaluations of this iteration that failed: a non-finite cost for a plain function, a
    /// diverged or infeasible flight for the closed-loop fitness (which penalises them).
    pub failed: usize,
}

/// Progress reported to an [`Observer`].
#[derive(Clone, Copy, Debug)]
pub struct Progress<'a> {
    /// The iteration just finished.
    pub record: &'a IterationRecord,
    /// Iterations of the whole run.
    pub iterations: usize,
    /// Wall time since the start of the run, s.
    pub elapsed_s: f64,
}

/// Watches a run. Both methods have do-nothing defaults; `()` observes nothing.
pub trait Observer: Sync {
    /// After each evaluation, from the thread that ran it (any order). `done` counts the
    /// evaluations finished in this iteration so far, out of `of`.
    fn on_evaluation(&self, _done: usize, _of: usize) {}

    /// After each iteration, on the calling thread. `Break` stops the run (the result is
    /// marked `stopped_early`).
    fn on_iteration(&mut self, _progress: &Progress<'_>) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

impl Observer for () {}

/// An [`Observer`] from a closure called after every iteration.
pub struct OnIteration<F>(pub F);

impl<F: FnMut(&Progress<'_>) + Sync> Observer for OnIteration<F> {
    fn on_iteration(&mut self, progress: &Progress<'_>) -> ControlFlow<()> {
        (self.0)(progress);
        ControlFlow::Continue(())
    }
}
