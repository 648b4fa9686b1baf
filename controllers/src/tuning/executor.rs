//! [`Executor`]: where a batch of fitness evaluations runs.
//!
//! Every tuning method hands each batch it wants flown (a PSO iteration's swarm, a CMA-ES
//! generation) to one executor: "the evaluation of each of these positions, in order". The
//! search itself (random numbers, updates, reductions) stays on the calling thread, so any
//! executor that returns the same evaluations gives the same run, bit for bit.
//!
//! * [`Local`] (the default): the batch in parallel on the current rayon pool.
//! * Anything else implements the trait: the Python binding's executor sends the batch, split
//!   into chunks, to Ray tasks, each of which calls [`evaluate_batch`] on its own cores with
//!   the problem it received as JSON (`TuningProblem` is serialisable and its floats read back
//!   exactly, so a chunk's evaluations are those of the local path).
//!
//! ```
//! use quadsmc_controllers::tuning::{evaluate_batch, Evaluation, Executor, TuneOptions, TuningError, TuningProblem};
//! use quadsmc_env::Scenario;
//!
//! /// Evaluates batches two positions at a time, sequentially (a stand-in for remote workers).
//! struct Pairs;
//! impl Executor for Pairs {
//!     fn evaluate(&mut self, problem: &TuningProblem, xs: &[Vec<f64>], _tick: &(dyn Fn(usize, usize) + Sync))
//!         -> Result<Vec<Evaluation>, TuningError> {
//!         Ok(xs.chunks(2).flat_map(|c| evaluate_batch(problem, c)).collect())
//!     }
//!     fn threads(&self) -> usize { 1 }
//! }
//! let opts: TuneOptions = serde_json::from_str(r#"{"particles": 4, "iterations": 2, "duration": 0.3, "upper": 50}"#)?;
//! let (problem, pso) = opts.build(Scenario::preset("hover")?)?;
//! let local = opts.run(&problem, &pso, &mut ())?;
//! let paired = opts.run_on(&problem, &pso, &mut (), &mut Pairs)?;
//! assert_eq!(local.gains, paired.gains);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use super::fitness::{Evaluation, TuningProblem};
use super::observer::Observer;
use super::parallel::evaluate_parallel;
use super::TuningError;

/// Flies batches of positions for a tuning run.
pub trait Executor {
    /// The evaluation of every position of `positions` (gain units, the problem's
    /// dimensions), one per position, in order. `tick(done, of)` may be called as evaluations
    /// finish (from any thread), for progress displays. An error stops the run.
    fn evaluate(
        &mut self,
        problem: &TuningProblem,
        positions: &[Vec<f64>],
        tick: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Vec<Evaluation>, TuningError>;

    /// Worker threads (or processes) the batches run on, for the report.
    fn threads(&self) -> usize;
}

/// The batch in parallel on the current rayon pool (`ThreadPool::install` chooses it).
#[derive(Clone, Copy, Debug, Default)]
pub struct Local;

impl Executor for Local {
    fn evaluate(
        &mut self,
        problem: &TuningProblem,
        positions: &[Vec<f64>],
        tick: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Vec<Evaluation>, TuningError> {
        Ok(evaluate_parallel(positions, &Tick(tick), |x| {
            problem.evaluate(x)
        }))
    }

    fn threads(&self) -> usize {
        rayon::current_num_threads()
    }
}

/// The evaluations of `positions` for `problem`, in order, in parallel on the current rayon
/// pool: what a remote worker runs for one chunk of a batch (the same flights as [`Local`]).
pub fn evaluate_batch(problem: &TuningProblem, positions: &[Vec<f64>]) -> Vec<Evaluation> {
    evaluate_parallel(positions, &(), |x| problem.evaluate(x))
}

/// Checks an executor's answer: one evaluation per position.
pub(crate) fn checked(
    evals: Vec<Evaluation>,
    expected: usize,
) -> Result<Vec<Evaluation>, TuningError> {
    if evals.len() == expected {
        Ok(evals)
    } else {
        Err(TuningError::CostCount {
            expected,
            got: evals.len(),
        })
    }
}

/// The tick callback as an [`Observer`] (the parallel loop reports through one).
struct Tick<'a>(&'a (dyn Fn(usize, usize) + Sync));

impl Observer for Tick<'_> {
    fn on_evaluation(&self, done: usize, of: usize) {
        (self.0)(done, of)
    }
}
