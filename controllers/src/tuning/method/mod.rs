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

use serde::{Deserialize, Serialize};

mod log_box;
mod stages;
mod tracker;

pub use log_box::LOG_FLOOR;

use super::cmaes::{self, CmaesConfig};
use super::executor::{Executor, Local};
use super::observer::Observer;
use super::pso::PsoConfig;
use super::{check, finish, tune_on, TuningError, TuningProblem, TuningResult};
use log_box::LogBox;
use stages::{feasible_pso, staged, sub_pso, Stage};
use tracker::Tracker;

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
            // One generation is the least it can fly; a smaller budget would end with nothing.
            let lambda = 4 + (3.0 * (problem.dims() as f64).ln()).floor() as usize;
            if budget < lambda {
                return Err(TuningError::invalid(
                    "iterations",
                    format!(
                        "cmaes (and auto) fly generations of {lambda} candidates for {} gains: \
                         particles × iterations = {budget} is less than one",
                        problem.dims()
                    ),
                ));
            }
            let scale = LogBox::new(&pso.bounds);
            let config = CmaesConfig {
                dims: problem.dims(),
                budget,
                // A warm start searches near its gains (×/÷ 2.4 per σ), a cold start the box.
                sigma0: if pso.initial.is_empty() { 0.3 } else { 0.05 },
                population: None,
                // A warm start (`TuneOptions::warm_start`, `initial_gains`) is the first mean;
                // restarts draw theirs.
                mean: pso.initial.first().map(|g| scale.unit_at_gains(g)),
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
}
