//! The optimiser's settings ([`PsoConfig`]: swarm, box, coefficients, seed, warm start) and
//! what happens at the box's walls ([`BoundaryHandling`]), with their validation.

use serde::{Deserialize, Serialize};

use crate::tuning::TuningError;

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
