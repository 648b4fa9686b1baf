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
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::ops::ControlFlow;
use std::time::Instant;

use super::TuningError;

/// What happens to a position component that leaves its `[lo, hi]` interval after a move.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundaryHandling {
    /// The component is put on the violated bound and its velocity set to zero (the particle
    /// "sticks" to the wall until the attraction terms pull it back in). The default: MATLAB's
    /// `particleswarm` behaves so, and it lets a gain settle exactly on a bound, as several of
    /// the paper's Table 2 gains (0.00001) suggest theirs did.
    #[default]
    Absorb,
    /// The component is put on the violated bound; its velocity is kept (argmin's behaviour).
    Clamp,
    /// The component is mirrored back into the interval (folding as often as needed); its
    /// velocity is reversed after an odd number of wall hits (once, normally).
    Reflect,
}

quadsmc_env::named_enum!(BoundaryHandling {
    Absorb => "absorb",
    Clamp => "clamp",
    Reflect => "reflect",
});

impl std::str::FromStr for BoundaryHandling {
    type Err = TuningError;
    fn from_str(s: &str) -> Result<Self, TuningError> {
        Self::from_name(s).ok_or_else(|| {
            TuningError::invalid(
                "boundary",
                format!(
                    "unknown `{s}` (expected one of: {})",
                    Self::NAMES.join(", ")
                ),
            )
        })
    }
}

/// The optimiser's settings. [`PsoConfig::paper`] gives the paper's; every field may be changed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PsoConfig {
    /// Swarm size (the paper: 200).
    pub particles: usize,
    /// Swarm evaluations, the first being the initial swarm (the paper: 50).
    pub iterations: usize,
    /// `[lo, hi]` per dimension (the paper: `[0, 500]` in every dimension). `lo == hi` pins a
    /// dimension.
    pub bounds: Vec<[f64; 2]>,
    /// Inertia weight `w` (the paper: 0.8).
    pub inertia: f64,
    /// Cognitive coefficient `c1`, pull towards the particle's own best (the paper: 0.8).
    pub cognitive: f64,
    /// Social coefficient `c2`, pull towards the swarm's best (the paper: 1.2).
    pub social: f64,
    /// Largest velocity component as a fraction of the dimension's range; `None` (the paper's,
    /// which states none) leaves velocities unlimited.
    #[serde(default)]
    pub velocity_clamp: Option<f64>,
    /// Initial velocity components uniform in `±initial_velocity · (hi − lo)`; 0 starts at rest.
    /// **Choice**: the paper does not say; at rest is the default (random initial velocities
    /// mostly throw particles against the box in the first move).
    #[serde(default)]
    pub initial_velocity: f64,
    /// What happens at the box's walls (default [`BoundaryHandling::Absorb`]).
    #[serde(default)]
    pub boundary: BoundaryHandling,
    /// Seed of the one random generator.
    #[serde(default)]
    pub seed: u64,
    /// Positions replacing the first random particles (e.g. published gains as a warm start).
    /// Each must have one value per dimension, inside the bounds; at most `particles` of them.
    #[serde(default)]
    pub initial: Vec<Vec<f64>>,
}

impl PsoConfig {
    /// The paper's settings in `dims` dimensions: 200 particles, 50 iterations, `[0, 500]`,
    /// w = 0.8, c1 = 0.8, c2 = 1.2, no velocity clamp, absorbing bounds, seed 0.
    pub fn paper(dims: usize) -> Self {
        Self {
            particles: 200,
            iterations: 50,
            bounds: vec![[0.0, 500.0]; dims],
            inertia: 0.8,
            cognitive: 0.8,
            social: 1.2,
            velocity_clamp: None,
            initial_velocity: 0.0,
            boundary: BoundaryHandling::Absorb,
            seed: 0,
            initial: Vec::new(),
        }
    }

    /// The search space's dimensions (one per bound).
    pub fn dims(&self) -> usize {
        self.bounds.len()
    }

    /// Checks every field; the error names the first invalid one.
    pub fn validate(&self) -> Result<(), TuningError> {
        if self.particles == 0 {
            return Err(TuningError::invalid(
                "particles",
                "must be at least 1, got 0",
            ));
        }
        if self.iterations == 0 {
            return Err(TuningError::invalid(
                "iterations",
                "must be at least 1, got 0",
            ));
        }
        {
            use quadsmc_env::limits::{at_most, MAX_EVALUATIONS, MAX_ITERATIONS, MAX_PARTICLES};
            at_most("particles", self.particles, MAX_PARTICLES)?;
            at_most("iterations", self.iterations, MAX_ITERATIONS)?;
            let flights = self.particles as f64 * self.iterations as f64;
            if flights > MAX_EVALUATIONS {
                return Err(TuningError::invalid(
                    "iterations",
                    format!(
                        "particles × iterations = {flights:e} evaluations, more than {MAX_EVALUATIONS:e}"
                    ),
                ));
            }
        }
        if self.bounds.is_empty() {
            return Err(TuningError::invalid(
                "bounds",
                "must have at least one dimension",
            ));
        }
        for (d, [lo, hi]) in self.bounds.iter().enumerate() {
            if !lo.is_finite() || !hi.is_finite() {
                return Err(TuningError::invalid(
                    format!("bounds[{d}]"),
                    format!("must be finite, got [{lo}, {hi}]"),
                ));
            }
            if lo > hi {
                return Err(TuningError::invalid(
                    format!("bounds[{d}]"),
                    format!("lower bound {lo} is above upper bound {hi}"),
                ));
            }
        }
        non_negative("inertia", self.inertia)?;
        non_negative("cognitive", self.cognitive)?;
        non_negative("social", self.social)?;
        non_negative("initial_velocity", self.initial_velocity)?;
        if let Some(c) = self.velocity_clamp {
            if !c.is_finite() || c <= 0.0 {
                return Err(TuningError::invalid(
                    "velocity_clamp",
                    format!("must be finite and > 0 (or absent), got {c}"),
                ));
            }
        }
        if self.initial.len() > self.particles {
            return Err(TuningError::invalid(
                "initial",
                format!(
                    "{} positions given for {} particles",
                    self.initial.len(),
                    self.particles
                ),
            ));
        }
        for (i, x) in self.initial.iter().enumerate() {
            if x.len() != self.dims() {
                return Err(TuningError::invalid(
                    format!("initial[{i}]"),
                    format!("has {} values, expected {}", x.len(), self.dims()),
                ));
            }
            for (d, (v, [lo, hi])) in x.iter().zip(&self.bounds).enumerate() {
                if !(v >= lo && v <= hi) {
                    return Err(TuningError::invalid(
                        format!("initial[{i}][{d}]"),
                        format!("{v} is outside the bounds [{lo}, {hi}]"),
                    ));
                }
            }
        }
        Ok(())
    }
}

fn non_negative(field: &str, v: f64) -> Result<(), TuningError> {
    if !v.is_finite() || v < 0.0 {
        return Err(TuningError::invalid(
            field,
            format!("must be finite and >= 0, got {v}"),
        ));
    }
    Ok(())
}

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

/// Evaluates `f` on every position in parallel (current rayon pool), results in position
/// order, ticking the observer after each evaluation.
pub(crate) fn evaluate_parallel<T, F, O>(positions: &[Vec<f64>], observer: &O, f: F) -> Vec<T>
where
    T: Send,
    F: Fn(&[f64]) -> T + Sync,
    O: Observer,
{
    let done = std::sync::atomic::AtomicUsize::new(0);
    let n = positions.len();
    positions
        .par_iter()
        .map(|x| {
            let out = f(x);
            let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            observer.on_evaluation(k, n);
            out
        })
        .collect()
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

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere(x: &[f64]) -> f64 {
        x.iter().map(|v| v * v).sum()
    }

    fn small(dims: usize, lo: f64, hi: f64) -> PsoConfig {
        PsoConfig {
            particles: 20,
            iterations: 30,
            bounds: vec![[lo, hi]; dims],
            ..PsoConfig::paper(dims)
        }
    }

    #[test]
    fn paper_defaults() {
        let c = PsoConfig::paper(18);
        assert_eq!((c.particles, c.iterations, c.dims()), (200, 50, 18));
        assert_eq!((c.inertia, c.cognitive, c.social), (0.8, 0.8, 1.2));
        assert!(c.bounds.iter().all(|b| *b == [0.0, 500.0]));
        assert_eq!(c.velocity_clamp, None);
        assert_eq!(c.boundary, BoundaryHandling::Absorb);
        c.validate().unwrap();
    }

    #[test]
    fn invalid_fields_are_named() {
        let base = small(3, -1.0, 1.0);
        let cases: Vec<(PsoConfig, &str)> = vec![
            (
                PsoConfig {
                    particles: 0,
                    ..base.clone()
                },
                "particles",
            ),
            (
                PsoConfig {
                    iterations: 0,
                    ..base.clone()
                },
                "iterations",
            ),
            (
                PsoConfig {
                    bounds: vec![],
                    ..base.clone()
                },
                "bounds",
            ),
            (
                PsoConfig {
                    bounds: vec![[0.0, 1.0], [2.0, 1.0]],
                    ..base.clone()
                },
                "bounds[1]",
            ),
            (
                PsoConfig {
                    bounds: vec![[f64::NAN, 1.0]],
                    ..base.clone()
                },
                "bounds[0]",
            ),
            (
                PsoConfig {
                    bounds: vec![[0.0, f64::INFINITY]],
                    ..base.clone()
                },
                "bounds[0]",
            ),
            (
                PsoConfig {
                    inertia: f64::NAN,
                    ..base.clone()
                },
                "inertia",
            ),
            (
                PsoConfig {
                    cognitive: -0.1,
                    ..base.clone()
                },
                "cognitive",
            ),
            (
                PsoConfig {
                    social: f64::NAN,
                    ..base.clone()
                },
                "social",
            ),
            (
                PsoConfig {
                    velocity_clamp: Some(0.0),
                    ..base.clone()
                },
                "velocity_clamp",
            ),
            (
                PsoConfig {
                    initial_velocity: f64::NAN,
                    ..base.clone()
                },
                "initial_velocity",
            ),
            (
                PsoConfig {
                    initial: vec![vec![0.0; 2]],
                    ..base.clone()
                },
                "initial[0]",
            ),
            (
                PsoConfig {
                    initial: vec![vec![0.0, 0.0, 3.0]],
                    ..base.clone()
                },
                "initial[0][2]",
            ),
        ];
        for (config, field) in cases {
            let e = config.validate().unwrap_err();
            let msg = e.to_string();
            assert!(msg.contains(&format!("`{field}`")), "{field}: {msg}");
            // The optimiser refuses it too, without calling the cost.
            let r = minimize(&config, |_: &[f64]| panic!("must not be called"), &mut ());
            assert!(r.is_err());
        }
    }

    #[test]
    fn runs_exactly_particles_times_iterations() {
        let config = small(2, -3.0, 3.0);
        let calls = std::sync::atomic::AtomicUsize::new(0);
        let r = minimize(
            &config,
            |x: &[f64]| {
                calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                sphere(x)
            },
            &mut (),
        )
        .unwrap();
        assert_eq!(calls.into_inner(), 600);
        assert_eq!(r.evaluations, 600);
        assert_eq!(r.history.len(), 30);
        assert_eq!(r.history[0].iteration, 1);
        // The best never gets worse.
        for w in r.history.windows(2) {
            assert!(w[1].best_cost <= w[0].best_cost);
        }
        assert_eq!(r.best_cost, r.history.last().unwrap().best_cost);
    }

    #[test]
    fn positions_stay_in_bounds_under_every_rule() {
        for boundary in [
            BoundaryHandling::Absorb,
            BoundaryHandling::Clamp,
            BoundaryHandling::Reflect,
        ] {
            let config = PsoConfig {
                boundary,
                initial_velocity: 3.0, // throws particles far out
                bounds: vec![[1.0, 2.0], [-4.0, 4.0], [0.5, 0.5]],
                ..small(3, 0.0, 0.0)
            };
            let out = std::sync::Mutex::new(0usize);
            minimize(
                &config,
                |x: &[f64]| {
                    let ok =
                        (1.0..=2.0).contains(&x[0]) && (-4.0..=4.0).contains(&x[1]) && x[2] == 0.5;
                    if !ok {
                        *out.lock().unwrap() += 1;
                    }
                    // Optimum outside the box: pushes particles against the walls.
                    (x[0] - 10.0).powi(2) + (x[1] + 10.0).powi(2)
                },
                &mut (),
            )
            .unwrap();
            assert_eq!(*out.lock().unwrap(), 0, "{boundary:?}");
        }
    }

    #[test]
    fn confine_rules() {
        assert_eq!(
            confine(2.5, 1.0, 0.0, 2.0, BoundaryHandling::Absorb),
            (2.0, 0.0)
        );
        assert_eq!(
            confine(-0.5, -1.0, 0.0, 2.0, BoundaryHandling::Clamp),
            (0.0, -1.0)
        );
        assert_eq!(
            confine(2.5, 1.0, 0.0, 2.0, BoundaryHandling::Reflect),
            (1.5, -1.0)
        );
        assert_eq!(
            confine(-0.5, -1.0, 0.0, 2.0, BoundaryHandling::Reflect),
            (0.5, 1.0)
        );
        // Far out: folded back into the box.
        let (x, _) = confine(7.5, 8.0, 0.0, 2.0, BoundaryHandling::Reflect);
        assert!((x - 0.5).abs() < 1e-12, "{x}");
        assert_eq!(
            confine(
                f64::INFINITY,
                f64::INFINITY,
                0.0,
                2.0,
                BoundaryHandling::Reflect
            ),
            (2.0, 0.0)
        );
        assert_eq!(
            confine(1.0, 0.3, 0.0, 2.0, BoundaryHandling::Reflect),
            (1.0, 0.3)
        );
    }

    #[test]
    fn velocity_clamp_limits_steps() {
        let config = PsoConfig {
            velocity_clamp: Some(0.01),
            initial_velocity: 1.0,
            ..small(1, 0.0, 100.0)
        };
        let seen = std::sync::Mutex::new(Vec::new());
        minimize(
            &PsoConfig {
                particles: 1,
                ..config
            },
            |x: &[f64]| {
                seen.lock().unwrap().push(x[0]);
                (x[0] - 100.0).abs()
            },
            &mut (),
        )
        .unwrap();
        let seen = seen.into_inner().unwrap();
        for w in seen.windows(2) {
            assert!((w[1] - w[0]).abs() <= 1.0 + 1e-12, "{w:?}");
        }
    }

    #[test]
    fn nan_costs_never_win() {
        let config = small(2, -1.0, 1.0);
        let r = minimize(
            &config,
            |x: &[f64]| {
                if x[0] > 0.0 {
                    f64::NAN
                } else {
                    1.0 + x[0] * x[0]
                }
            },
            &mut (),
        )
        .unwrap();
        assert!(r.best_cost.is_finite());
        assert!(r.best_position[0] <= 0.0);
    }

    #[test]
    fn warm_start_is_used() {
        let config = PsoConfig {
            initial: vec![vec![0.0, 0.0]],
            iterations: 1,
            ..small(2, -5.0, 5.0)
        };
        let r = minimize(&config, sphere, &mut ()).unwrap();
        assert_eq!(r.best_cost, 0.0);
        assert_eq!(r.best_position, vec![0.0, 0.0]);
    }

    #[test]
    fn batch_and_parallel_agree_and_wrong_length_is_an_error() {
        let config = small(3, -2.0, 2.0);
        let a = minimize(&config, sphere, &mut ()).unwrap();
        let b = minimize_batch(
            &config,
            |xs: &[Vec<f64>]| xs.iter().map(|x| sphere(x)).collect(),
            &mut (),
        )
        .unwrap();
        assert_eq!(a.history, b.history);
        let e = minimize_batch(&config, |_: &[Vec<f64>]| vec![0.0], &mut ()).unwrap_err();
        assert!(e.to_string().contains("expected 20"), "{e}");
    }

    #[test]
    fn observer_sees_every_iteration_and_can_stop() {
        struct Stop {
            seen: Vec<usize>,
            evals: std::sync::atomic::AtomicUsize,
        }
        impl Observer for Stop {
            fn on_evaluation(&self, _: usize, _: usize) {
                self.evals
                    .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }
            fn on_iteration(&mut self, p: &Progress<'_>) -> ControlFlow<()> {
                self.seen.push(p.record.iteration);
                if p.record.iteration == 5 {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            }
        }
        let mut obs = Stop {
            seen: vec![],
            evals: 0.into(),
        };
        let r = minimize(&small(2, -1.0, 1.0), sphere, &mut obs).unwrap();
        assert_eq!(obs.seen, vec![1, 2, 3, 4, 5]);
        assert_eq!(obs.evals.into_inner(), 100);
        assert!(r.stopped_early);
        assert_eq!(r.history.len(), 5);
    }
}
