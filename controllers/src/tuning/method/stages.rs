//! The PSO runs a cold-start method is made of ([`Stage`]: which gains, on which cost, with
//! how many flights, linear or log-scaled) and the two multi-stage procedures, `feasible-pso`
//! and `staged`.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::atomic::{AtomicBool, Ordering};

use super::log_box::{LogBox, LOG_FLOOR};
use super::tracker::{StopFlag, Tracker};
use crate::tuning::observer::Observer;
use crate::tuning::pso::{self, Batch};
use crate::tuning::{PsoConfig, TuningError, TuningProblem};

/// One PSO run inside a method: which dimensions of the main problem it searches (the others
/// held at `x0`, gain units), on which problem (cost), with how many flights.
pub(super) struct Stage<'s> {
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
    pub(super) fn log(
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
pub(super) fn sub_pso<O: Observer>(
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
pub(super) fn feasible_pso<O: Observer>(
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
pub(super) fn staged<O: Observer>(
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
