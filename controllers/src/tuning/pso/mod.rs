//! Particle swarm optimisation with inertia weight (the paper's eq 50), synchronous and
//! reproducible.
//!
//! ```text
//! v ← w v + c1 r1 ⊙ (p_i − x) + c2 r2 ⊙ (g − x)      r1, r2 ~ U[0, 1) per particle and dimension
//! x ← x + v
//! ```
//!
//! # Semantics
//!
//! * **Iterations count evaluations of the whole swarm.** Iteration 1 evaluates the initial
//!   random swarm; each later iteration moves every particle once and evaluates it. A run costs
//!   exactly `particles × iterations` evaluations (the paper's 200 × 50 = 10 000 flights).
//! * **Initialisation.** Positions uniform in the box; velocities uniform in
//!   `±initial_velocity · (hi − lo)` (0, the default, starts the swarm at rest). Positions given
//!   in [`PsoConfig::initial`] replace the first random ones (warm start).
//! * **Synchronous best.** Personal and global bests are updated only after the whole swarm has
//!   been evaluated, in particle-index order, with a strict `<`: a tie keeps the earlier best,
//!   and among equal new costs the lowest index wins. Every particle of an iteration is moved
//!   towards the global best of the previous iteration.
//! * **Velocity clamp** ([`PsoConfig::velocity_clamp`], off by default as in the paper): each
//!   component is limited to `±clamp · (hi − lo)` after the update, before the move.
//! * **Boundary handling** ([`BoundaryHandling`], default [`BoundaryHandling::Absorb`]): what happens to a
//!   component that leaves `[lo, hi]` after the move.
//! * **Non-finite costs.** A NaN cost is ranked as `+∞`: it never becomes a personal or global
//!   best over a finite cost. (The closed-loop fitness never returns one: diverged flights get
//!   a finite penalty, see [`super::Penalty`].)
//!
//! # Reproducibility
//!
//! Every random number comes from one ChaCha8 generator seeded with [`PsoConfig::seed`], drawn
//! on the calling thread in a fixed order: initial positions (particle by particle, dimension by
//! dimension), initial velocities (same order), then per iteration `r1, r2` for each particle and
//! dimension. Evaluation may run on any number of threads; the costs come back in particle order
//! and the reduction is sequential, so a seed gives bit-for-bit the same history and best
//! position whatever the thread count.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::time::Instant;

mod config;
#[cfg(test)]
mod tests;

pub use config::{BoundaryHandling, PsoConfig};

use super::observer::{IterationRecord, Observer, Progress};
use super::parallel::evaluate_parallel;
use super::TuningError;

/// What a run returns.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PsoResult {
    /// The best position found.
    pub best_position: Vec<f64>,
    /// Its cost.
    pub best_cost: f64,
    /// One record per iteration run.
    pub history: Vec<IterationRecord>,
    /// Cost evaluations of the run.
    pub evaluations: usize,
    /// Whether an observer stopped the run before the last iteration.
    pub stopped_early: bool,
    /// Wall time of the run, s (not part of the deterministic output).
    pub wall_time_s: f64,
}

impl PsoResult {
    /// Evaluations per second of wall time.
    pub fn evaluations_per_s(&self) -> f64 {
        self.evaluations as f64 / self.wall_time_s.max(1e-12)
    }

    /// The best cost after each iteration.
    pub fn best_costs(&self) -> Vec<f64> {
        self.history.iter().map(|r| r.best_cost).collect()
    }
}

/// Minimises `cost` (one position → one cost), evaluating the swarm in parallel on the current
/// rayon pool (use `ThreadPool::install` to choose it).
///
/// ```
/// use quadsmc_controllers::tuning::{minimize, PsoConfig};
/// let mut config = PsoConfig::paper(2);
/// config.bounds = vec![[-5.0, 5.0]; 2];
/// config.particles = 30;
/// config.iterations = 60;
/// let r = minimize(&config, |x: &[f64]| x.iter().map(|v| v * v).sum(), &mut ()).unwrap();
/// assert!(r.best_cost < 1e-6);
/// ```
pub fn minimize<F, O>(
    config: &PsoConfig,
    cost: F,
    observer: &mut O,
) -> Result<PsoResult, TuningError>
where
    F: Fn(&[f64]) -> f64 + Sync,
    O: Observer,
{
    run(config, observer, |positions, obs| {
        let costs = evaluate_parallel(positions, obs, |x| cost(x));
        Ok(Batch {
            costs,
            failed: None,
        })
    })
}

/// Minimises with a batch cost: all positions of an iteration in, one cost per position out
/// (in the same order). For callers that parallelise themselves (vectorised environments,
/// Python). The batch function is called on the calling thread.
pub fn minimize_batch<F, O>(
    config: &PsoConfig,
    mut cost: F,
    observer: &mut O,
) -> Result<PsoResult, TuningError>
where
    F: FnMut(&[Vec<f64>]) -> Vec<f64>,
    O: Observer,
{
    run(config, observer, |positions, _| {
        Ok(Batch {
            costs: cost(positions),
            failed: None,
        })
    })
}

/// One evaluated swarm: a cost per particle, in particle order, and how many evaluations
/// failed (`None`: count the non-finite costs).
pub(crate) struct Batch {
    pub costs: Vec<f64>,
    pub failed: Option<usize>,
}

/// Sanitised cost: NaN ranks as +∞.
#[inline]
fn rank(c: f64) -> f64 {
    if c.is_nan() {
        f64::INFINITY
    } else {
        c
    }
}

fn median(costs: &[f64]) -> f64 {
    let mut v: Vec<f64> = costs.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The PSO loop, generic over how a swarm is evaluated.
pub(crate) fn run<O, E>(
    config: &PsoConfig,
    observer: &mut O,
    mut evaluate: E,
) -> Result<PsoResult, TuningError>
where
    O: Observer,
    E: FnMut(&[Vec<f64>], &O) -> Result<Batch, TuningError>,
{
    config.validate()?;
    let start = Instant::now();
    let n = config.particles;
    let dims = config.dims();
    let lo: Vec<f64> = config.bounds.iter().map(|b| b[0]).collect();
    let hi: Vec<f64> = config.bounds.iter().map(|b| b[1]).collect();
    let range: Vec<f64> = lo.iter().zip(&hi).map(|(l, h)| h - l).collect();
    let vmax: Option<Vec<f64>> = config
        .velocity_clamp
        .map(|c| range.iter().map(|r| c * r).collect());

    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let mut x: Vec<Vec<f64>> = (0..n)
        .map(|_| {
            (0..dims)
                .map(|d| lo[d] + rng.random::<f64>() * range[d])
                .collect()
        })
        .collect();
    for (xi, given) in x.iter_mut().zip(&config.initial) {
        xi.clone_from(given);
    }
    let mut v: Vec<Vec<f64>> = (0..n)
        .map(|_| {
            (0..dims)
                .map(|d| config.initial_velocity * range[d] * (2.0 * rng.random::<f64>() - 1.0))
                .collect()
        })
        .collect();

    let mut evaluations = 0;
    let mut history = Vec::with_capacity(config.iterations);
    let mut pbest = x.clone();
    let mut pbest_cost = vec![f64::INFINITY; n];
    let mut gbest = x[0].clone();
    let mut gbest_cost = f64::INFINITY;
    let mut gbest_index: Option<usize> = None;
    let mut stopped_early = false;

    for iteration in 1..=config.iterations {
        if iteration > 1 {
            for i in 0..n {
                for d in 0..dims {
                    let r1 = rng.random::<f64>();
                    let r2 = rng.random::<f64>();
                    let mut vd = config.inertia * v[i][d]
                        + config.cognitive * r1 * (pbest[i][d] - x[i][d])
                        + config.social * r2 * (gbest[d] - x[i][d]);
                    if let Some(vmax) = &vmax {
                        vd = vd.clamp(-vmax[d], vmax[d]);
                    }
                    let (xd, vd) = confine(x[i][d] + vd, vd, lo[d], hi[d], config.boundary);
                    x[i][d] = xd;
                    v[i][d] = vd;
                }
            }
        }

        let Batch { costs, failed } = evaluate(&x, observer)?;
        if costs.len() != n {
            return Err(TuningError::CostCount {
                expected: n,
                got: costs.len(),
            });
        }
        evaluations += n;
        let failed = failed.unwrap_or_else(|| costs.iter().filter(|c| !c.is_finite()).count());
        let costs: Vec<f64> = costs.into_iter().map(rank).collect();
        for i in 0..n {
            if costs[i] < pbest_cost[i] || iteration == 1 {
                pbest_cost[i] = costs[i];
                pbest[i].clone_from(&x[i]);
            }
        }
        for i in 0..n {
            if pbest_cost[i] < gbest_cost || gbest_index.is_none() {
                gbest_cost = pbest_cost[i];
                gbest.clone_from(&pbest[i]);
                gbest_index = Some(i);
            }
        }
        let record = IterationRecord {
            iteration,
            evaluations,
            best_cost: gbest_cost,
            best_position: gbest.clone(),
            iteration_best: costs.iter().copied().fold(f64::INFINITY, f64::min),
            iteration_median: median(&costs),
            failed,
        };
        let progress = Progress {
            record: &record,
            iterations: config.iterations,
            elapsed_s: start.elapsed().as_secs_f64(),
        };
        let flow = observer.on_iteration(&progress);
        history.push(record);
        if flow.is_break() && iteration < config.iterations {
            stopped_early = true;
            break;
        }
    }

    Ok(PsoResult {
        best_position: gbest,
        best_cost: gbest_cost,
        history,
        evaluations,
        stopped_early,
        wall_time_s: start.elapsed().as_secs_f64(),
    })
}

/// Applies the boundary rule to one component after a move; returns (position, velocity).
fn confine(x: f64, v: f64, lo: f64, hi: f64, rule: BoundaryHandling) -> (f64, f64) {
    if x >= lo && x <= hi {
        return (x, v);
    }
    if !x.is_finite() || lo == hi {
        // An overflowed velocity cannot be folded meaningfully: park on the nearer bound.
        let edge = if x > hi { hi } else { lo };
        return (edge, 0.0);
    }
    match rule {
        BoundaryHandling::Absorb => (x.clamp(lo, hi), 0.0),
        BoundaryHandling::Clamp => (x.clamp(lo, hi), v),
        BoundaryHandling::Reflect => {
            // Fold into [lo, hi]: unrolled, the box repeats with period 2·range, every other
            // copy mirrored. Landing in a mirrored copy means an odd number of wall hits, which
            // reverses the velocity.
            let range = hi - lo;
            let u = (x - lo).rem_euclid(2.0 * range);
            let (pos, vel) = if u <= range {
                (lo + u, v)
            } else {
                (hi - (u - range), -v)
            };
            (pos.clamp(lo, hi), vel)
        }
    }
}
