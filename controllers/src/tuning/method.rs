//! Tuning methods: the paper's PSO, and searches that find good gains from a cold start.
//!
//! Every method spends at most the PSO config's `particles × iterations` flights (the paper's
//! 200 × 50 = 10 000) and reads its box, coefficients and seed from the same [`PsoConfig`], so
//! methods compare at equal budget. All are seeded and bit-identical on any number of threads:
//! random numbers are drawn on the calling thread, flights run in parallel, results come back
//! in order and every reduction is sequential.
//!
//! | method | what it does |
//! |---|---|
//! | `paper` | [`tune`](super::tune): the paper's PSO, uniform in the box, exactly as before |
//! | `log-pso` | the same PSO on `ln(gain)`: the box `[max(lo, 10⁻⁵), hi]` searched in log scale |
//! | `feasible-pso` | the paper's PSO in the linear box, its initial swarm redrawn until it flies |
//! | `staged` | log-scale PSO on the attitude gains (position gains held slow), then on the position gains (attitude fixed), then all together |
//! | `restarts` | log-scale PSO as four independent swarms of a quarter of the particles |
//! | `cmaes` | CMA-ES with IPOP restarts on `ln(gain)` ([`super::cmaes`]) |
//! | `auto` | the best cold-start procedure measured (docs/TUNING.md): `cmaes` |

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use super::cmaes::{self, CmaesConfig};
use super::executor::{self, Executor, Local};
use super::pso::{self, Batch, IterationRecord, Observer, Progress, PsoConfig, PsoResult};
use super::{
    check, finish, tune_on, Evaluation, Outcome, TuningError, TuningProblem, TuningResult,
};

/// How gains are searched. See the [module docs](self) for what each does.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TuneMethod {
    /// The paper's PSO, uniform in the box (bit-identical to [`tune`](super::tune)).
    #[default]
    Paper,
    /// The best cold-start procedure measured: [`TuneMethod::Cmaes`].
    Auto,
    /// PSO in a log-scaled box.
    LogPso,
    /// The paper's PSO whose initial particles are redrawn until they fly.
    FeasiblePso,
    /// Attitude loops first, then position loops, then all (log-scale PSO in each stage).
    Staged,
    /// Log-scale PSO as four independent swarms.
    Restarts,
    /// CMA-ES with IPOP restarts in a log-scaled box.
    Cmaes,
}

quadsmc_env::named_enum!(TuneMethod {
    Paper => "paper",
    Auto => "auto",
    LogPso => "log-pso",
    FeasiblePso => "feasible-pso",
    Staged => "staged",
    Restarts => "restarts",
    Cmaes => "cmaes",
});

impl TuneMethod {
    /// Every method, in the order of [`TuneMethod::NAMES`].
    pub const ALL: [TuneMethod; 7] = [
        Self::Paper,
        Self::Auto,
        Self::LogPso,
        Self::FeasiblePso,
        Self::Staged,
        Self::Restarts,
        Self::Cmaes,
    ];

    /// What `auto` stands for; every other method is itself.
    pub fn resolved(self) -> Self {
        match self {
            Self::Auto => Self::Cmaes,
            m => m,
        }
    }
}

/// Any case, surrounding blanks ignored, `_` read as `-`.
impl std::str::FromStr for TuneMethod {
    type Err = TuningError;
    fn from_str(s: &str) -> Result<Self, TuningError> {
        let key = s.trim().to_ascii_lowercase().replace('_', "-");
        Self::from_name(&key).ok_or_else(|| {
            TuningError::invalid(
                "method",
                format!(
                    "unknown `{s}` (expected one of: {})",
                    Self::NAMES.join(", ")
                ),
            )
        })
    }
}

/// Smallest gain of the log-scaled box: Table 2's smallest entry (0.00001), which the paper's
/// swarm reached on the box's lower wall.
pub const LOG_FLOOR: f64 = 1e-5;

/// Tunes `problem` with `method`, on the budget, box, coefficients and seed of `pso`
/// (`particles × iterations` flights at most). `paper` is exactly [`tune`](super::tune).
///
/// The returned [`TuningResult::pso`] history has one record per evaluated batch (a swarm
/// iteration or a CMA-ES generation) with the best cost so far of the problem's own cost, and
/// the best position in gain units.
pub fn tune_with<O: Observer>(
    problem: &TuningProblem,
    pso: &PsoConfig,
    method: TuneMethod,
    observer: &mut O,
) -> Result<TuningResult, TuningError> {
    tune_with_on(problem, pso, method, observer, &mut Local)
}

/// [`tune_with`] with every batch of evaluations flown by `executor` (a swarm iteration, a
/// CMA-ES generation, a stage's swarm). The same evaluations give the same run, bit for bit.
pub fn tune_with_on<O: Observer>(
    problem: &TuningProblem,
    pso: &PsoConfig,
    method: TuneMethod,
    observer: &mut O,
    executor: &mut dyn Executor,
) -> Result<TuningResult, TuningError> {
    if method == TuneMethod::Paper {
        return tune_on(problem, pso, observer, executor);
    }
    check(problem, pso)?;
    if let Some((d, _)) = pso
        .bounds
        .iter()
        .enumerate()
        .find(|(_, [_, hi])| *hi < LOG_FLOOR)
        .filter(|_| method.resolved() != TuneMethod::FeasiblePso)
    {
        return Err(TuningError::invalid(
            format!("bounds[{d}]"),
            format!("a log-scaled search needs an upper bound of at least {LOG_FLOOR}"),
        ));
    }
    let budget = pso.particles * pso.iterations;
    let threads = executor.threads();
    let mut tracker = Tracker::new(problem, observer, executor, budget, pso.particles);
    let full: Vec<usize> = (0..problem.dims()).collect();
    match method.resolved() {
        TuneMethod::LogPso => {
            let x0 = vec![0.0; problem.dims()];
            sub_pso(
                &mut tracker,
                pso,
                Stage::log(problem, &full, &x0, budget, pso.seed),
            )?;
        }
        TuneMethod::FeasiblePso => feasible_pso(&mut tracker, problem, pso)?,
        TuneMethod::Staged => staged(&mut tracker, problem, pso)?,
        TuneMethod::Restarts => {
            let x0 = vec![0.0; problem.dims()];
            let runs = 4;
            let sub = PsoConfig {
                particles: (pso.particles / runs).max(1),
                ..pso.clone()
            };
            for r in 0..runs as u64 {
                let left = budget - tracker.evaluations;
                let seed = pso.seed.wrapping_mul(1000).wrapping_add(r);
                let stage = Stage::log(problem, &full, &x0, left / (runs - r as usize), seed);
                sub_pso(&mut tracker, &sub, stage)?;
            }
        }
        TuneMethod::Cmaes => {
            let scale = LogBox::new(&pso.bounds);
            let config = CmaesConfig {
                dims: problem.dims(),
                budget,
                sigma0: 0.3,
                population: None,
                mean: None,
                seed: pso.seed,
            };
            cmaes::minimize_unit(&config, |us| {
                let xs: Vec<Vec<f64>> = us.iter().map(|u| scale.gains_at_unit(u)).collect();
                Ok(tracker
                    .evaluate(problem, &xs, true)?
                    .map(|e| e.into_iter().map(|e| e.cost).collect()))
            })?;
        }
        TuneMethod::Paper | TuneMethod::Auto => unreachable!("resolved above"),
    }
    let (result, infeasible) = tracker.into_result();
    finish(problem, result, threads, infeasible)
}

/// The log-scaled box: per dimension `[ln max(lo, 10⁻⁵), ln max(hi, 10⁻⁵)]`.
struct LogBox {
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl LogBox {
    fn new(bounds: &[[f64; 2]]) -> Self {
        let ln = |v: f64| v.max(LOG_FLOOR).ln();
        Self {
            lo: bounds.iter().map(|b| ln(b[0])).collect(),
            hi: bounds.iter().map(|b| ln(b[1])).collect(),
        }
    }

    fn bounds(&self) -> Vec<[f64; 2]> {
        self.lo
            .iter()
            .zip(&self.hi)
            .map(|(l, h)| [*l, *h])
            .collect()
    }

    /// Gains from log coordinates.
    fn gains_at_log(&self, y: &[f64]) -> Vec<f64> {
        y.iter().map(|v| v.exp()).collect()
    }

    /// Gains from the unit box's coordinates.
    fn gains_at_unit(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .enumerate()
            .map(|(d, v)| (self.lo[d] + v * (self.hi[d] - self.lo[d])).exp())
            .collect()
    }
}

/// Counts flights against the budget, keeps the best of the problem's own cost, reports each
/// batch to the observer and writes the history.
struct Tracker<'a, O: Observer> {
    observer: &'a mut O,
    executor: &'a mut dyn Executor,
    start: Instant,
    budget: usize,
    /// Batches per run, for the progress display.
    batches: usize,
    evaluations: usize,
    best_cost: f64,
    best_position: Vec<f64>,
    history: Vec<IterationRecord>,
    stopped: bool,
    /// Whether the observer (not the budget) stopped the run.
    interrupted: bool,
    last_infeasible: Option<String>,
}

impl<'a, O: Observer> Tracker<'a, O> {
    fn new(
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
    fn evaluate(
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

    fn into_result(self) -> (PsoResult, Option<String>) {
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
struct StopFlag<'a>(&'a AtomicBool);

impl Observer for StopFlag<'_> {
    fn on_iteration(&mut self, _: &Progress<'_>) -> ControlFlow<()> {
        if self.0.load(Ordering::Relaxed) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

/// One PSO run inside a method: which dimensions of the main problem it searches (the others
/// held at `x0`, gain units), on which problem (cost), with how many flights.
struct Stage<'s> {
    /// The problem flown (the main one, or one with a stage cost).
    problem: &'s TuningProblem,
    dims: &'s [usize],
    x0: &'s [f64],
    /// Flights for this run; iterations are `budget / particles`.
    budget: usize,
    seed: u64,
    /// Search `ln(gain)` instead of the gain.
    log: bool,
    /// Warm-start positions, in the run's coordinates (log or linear).
    initial: Vec<Vec<f64>>,
    /// Whether the stage's cost is the main problem's (updates the best).
    counts: bool,
}

impl<'s> Stage<'s> {
    /// A log-scaled run on the main problem's cost, no warm start.
    fn log(
        problem: &'s TuningProblem,
        dims: &'s [usize],
        x0: &'s [f64],
        budget: usize,
        seed: u64,
    ) -> Self {
        Self {
            problem,
            dims,
            x0,
            budget,
            seed,
            log: true,
            initial: Vec::new(),
            counts: true,
        }
    }
}

/// Runs the PSO of `pso` (coefficients, particles) as `stage` says. Returns the best full
/// position of this run (gain units), if it flew anything.
fn sub_pso<O: Observer>(
    tracker: &mut Tracker<'_, O>,
    pso: &PsoConfig,
    stage: Stage<'_>,
) -> Result<Option<Vec<f64>>, TuningError> {
    let Stage {
        problem: stage,
        dims,
        x0,
        budget,
        seed,
        log,
        initial,
        counts,
    } = stage;
    let iterations = budget / pso.particles;
    if iterations == 0 {
        return Ok(None);
    }
    let sub_bounds: Vec<[f64; 2]> = dims.iter().map(|&d| pso.bounds[d]).collect();
    let logbox = LogBox::new(&sub_bounds);
    let config = PsoConfig {
        iterations,
        bounds: if log { logbox.bounds() } else { sub_bounds },
        seed,
        initial,
        ..pso.clone()
    };
    let stop = AtomicBool::new(false);
    let embed = |y: &[f64]| {
        let g = if log {
            logbox.gains_at_log(y)
        } else {
            y.to_vec()
        };
        let mut x = x0.to_vec();
        for (&d, v) in dims.iter().zip(g) {
            x[d] = v;
        }
        x
    };
    let mut best: Option<(f64, Vec<f64>)> = None;
    pso::run(&config, &mut StopFlag(&stop), |ys, _| {
        let xs: Vec<Vec<f64>> = ys.iter().map(|y| embed(y)).collect();
        match tracker.evaluate(stage, &xs, counts)? {
            Some(evals) => {
                for (x, e) in xs.iter().zip(&evals) {
                    if best.as_ref().is_none_or(|(c, _)| e.cost < *c) {
                        best = Some((e.cost, x.clone()));
                    }
                }
                Ok(Batch {
                    costs: evals.iter().map(|e| e.cost).collect(),
                    failed: Some(evals.iter().filter(|e| e.failed()).count()),
                })
            }
            None => {
                stop.store(true, Ordering::Relaxed);
                // Not flown: ranked last, and the loop stops after this iteration.
                Ok(Batch {
                    costs: vec![f64::INFINITY; ys.len()],
                    failed: Some(0),
                })
            }
        }
    })?;
    Ok(best.map(|(_, x)| x))
}

/// `feasible-pso`: draws uniform particles in the (linear) box in batches of `particles`,
/// keeping those whose flight finishes, until the swarm is full or half the budget is spent;
/// the swarm is completed by the longest-flying draws, then the paper's PSO runs on the rest.
fn feasible_pso<O: Observer>(
    tracker: &mut Tracker<'_, O>,
    problem: &TuningProblem,
    pso: &PsoConfig,
) -> Result<(), TuningError> {
    let n = pso.particles;
    let budget = tracker.budget;
    let mut rng = ChaCha8Rng::seed_from_u64(pso.seed);
    let mut flying: Vec<(f64, Vec<f64>)> = Vec::new();
    let mut failed: Vec<(f64, Vec<f64>)> = Vec::new();
    while flying.len() < n && tracker.evaluations + n <= budget / 2 {
        let xs: Vec<Vec<f64>> = (0..n)
            .map(|_| {
                pso.bounds
                    .iter()
                    .map(|[lo, hi]| lo + rng.random::<f64>() * (hi - lo))
                    .collect()
            })
            .collect();
        let Some(evals) = tracker.evaluate(problem, &xs, true)? else {
            return Ok(());
        };
        for (x, e) in xs.into_iter().zip(evals) {
            if e.failed() {
                failed.push((e.cost, x));
            } else {
                flying.push((e.cost, x));
            }
        }
    }
    // Best first; stable, so equal costs keep draw order.
    flying.sort_by(|a, b| a.0.total_cmp(&b.0));
    failed.sort_by(|a, b| a.0.total_cmp(&b.0));
    let initial: Vec<Vec<f64>> = flying
        .into_iter()
        .chain(failed)
        .take(n)
        .map(|(_, x)| x)
        .collect();
    let left = budget - tracker.evaluations;
    let dims: Vec<usize> = (0..problem.dims()).collect();
    let x0 = vec![0.0; problem.dims()];
    let seed = pso.seed.wrapping_add(1);
    let stage = Stage {
        log: false,
        initial,
        ..Stage::log(problem, &dims, &x0, left, seed)
    };
    sub_pso(tracker, pso, stage)?;
    Ok(())
}

/// `staged`: (1) the attitude gains (φ, θ, ψ: λ, k, R) in the log box, on the attitude part of
/// CF1 (`10 ISE_φ + 10 ISE_θ + ISE_ψ`), with every position gain held at 1 (a 1 s outer loop,
/// slow enough for any attitude loop that is stable to follow); 40 % of the budget.
/// (2) the position gains, attitude fixed at stage 1's best, on the problem's cost; 30 %.
/// (3) every gain, seeded with stage 2's best as particle 0, on the problem's cost; the rest.
fn staged<O: Observer>(
    tracker: &mut Tracker<'_, O>,
    problem: &TuningProblem,
    pso: &PsoConfig,
) -> Result<(), TuningError> {
    let budget = tracker.budget;
    let names = problem.space.names();
    let is_attitude = |n: &String| ["phi", "theta", "psi"].iter().any(|c| n.ends_with(c));
    let attitude: Vec<usize> = (0..names.len())
        .filter(|&d| is_attitude(&names[d]))
        .collect();
    let position: Vec<usize> = (0..names.len())
        .filter(|&d| !is_attitude(&names[d]))
        .collect();
    let x0: Vec<f64> = pso
        .bounds
        .iter()
        .map(|[lo, hi]| 1.0f64.clamp(lo.max(LOG_FLOOR), *hi))
        .collect();
    let mut stage1 = problem.clone();
    stage1.cost = "10*ise.phi + 10*ise.theta + ise.psi".parse()?;
    let mut x = x0.clone();
    if !attitude.is_empty() {
        let b1 = budget * 4 / 10;
        let stage = Stage {
            counts: false,
            ..Stage::log(&stage1, &attitude, &x, b1, pso.seed)
        };
        if let Some(best) = sub_pso(tracker, pso, stage)? {
            x = best;
        }
    }
    if !position.is_empty() {
        let b2 = budget * 3 / 10;
        let seed = pso.seed.wrapping_add(1);
        if let Some(best) = sub_pso(tracker, pso, Stage::log(problem, &position, &x, b2, seed))? {
            x = best;
        }
    }
    let all: Vec<usize> = (0..names.len()).collect();
    let logbox = LogBox::new(&pso.bounds);
    let start: Vec<f64> = x
        .iter()
        .zip(logbox.bounds())
        .map(|(v, [lo, hi])| v.max(LOG_FLOOR).ln().clamp(lo, hi))
        .collect();
    let left = budget - tracker.evaluations;
    let seed = pso.seed.wrapping_add(2);
    let stage = Stage {
        initial: vec![start],
        ..Stage::log(problem, &all, &x, left, seed)
    };
    sub_pso(tracker, pso, stage)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_bad_names_list_them() {
        for m in TuneMethod::ALL {
            assert_eq!(m.name().parse::<TuneMethod>().unwrap(), m);
            let json = serde_json::to_string(&m).unwrap();
            assert_eq!(json, format!("\"{}\"", m.name()));
        }
        assert_eq!("LOG_PSO".parse::<TuneMethod>().unwrap(), TuneMethod::LogPso);
        let e = "annealing".parse::<TuneMethod>().unwrap_err().to_string();
        assert!(e.contains("method") && e.contains("annealing"), "{e}");
        for n in TuneMethod::NAMES {
            assert!(e.contains(n), "{e}");
        }
    }

    #[test]
    fn log_box_maps_the_floor_and_the_top() {
        let b = LogBox::new(&[[0.0, 500.0]]);
        let g = b.gains_at_unit(&[0.0]);
        assert!((g[0] - LOG_FLOOR).abs() < 1e-18);
        assert!((b.gains_at_unit(&[1.0])[0] - 500.0).abs() < 1e-9);
    }
}
