//! CMA-ES (Hansen's covariance matrix adaptation evolution strategy, the `(μ/μ_w, λ)` form of
//! Hansen 2016, "The CMA Evolution Strategy: A Tutorial") with IPOP restarts, in the unit box
//! `[0, 1]ⁿ`, synchronous and reproducible.
//!
//! **Why written out and not the `cmaes` crate**: `cmaes` 0.2.2 (the one maintained Rust
//! implementation) depends on nalgebra 0.33, rand 0.8, rand_chacha 0.3 and statrs; the
//! workspace uses nalgebra 0.35 (through rapier) and rand 0.10, so it would bring a second copy
//! of each and a second seeding path. It also has no box bounds (the gains must stay in the
//! search box and positive) and evaluates a generation only through its own rayon call, with
//! no budget in evaluations that a caller can share between stages. The algorithm below is the
//! tutorial's, about 200 lines; the eigen-decomposition is a cyclic Jacobi (n ≤ 18 here).
//!
//! # Semantics
//! * Sampling: `x = m + σ B D z`, `z ~ N(0, I)`, each component then clipped into `[0, 1]`
//!   (the repaired point is both evaluated and used in the update, "Lamarckian" repair).
//! * Ranking only: costs are compared, never scaled, so the penalty's magnitude is irrelevant;
//!   NaN ranks last.
//! * Restarts (IPOP): when σ·max(D) < 10⁻⁸, the condition of C passes 10¹⁴, or the best cost
//!   has not improved for `10 + ⌈30 n / λ⌉` generations, the run restarts from a new random
//!   mean with the population doubled.
//! * Reproducibility: one ChaCha8 generator seeded with `seed`, drawn on the calling thread
//!   (initial mean, then per generation the `λ × n` normals); the batch is evaluated by the
//!   caller, costs in sample order; every reduction is sequential.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::TuningError;

/// Settings of a CMA-ES run in the unit box.
#[derive(Clone, Debug, PartialEq)]
pub struct CmaesConfig {
    /// Dimensions.
    pub dims: usize,
    /// Largest number of evaluations; a generation that would pass it is not sampled.
    pub budget: usize,
    /// Initial step size as a fraction of the box's side (0.3: a third of the box).
    pub sigma0: f64,
    /// Population λ of the first run; `None`: the default `4 + ⌊3 ln n⌋`.
    pub population: Option<usize>,
    /// Initial mean; `None`: uniform in the box (and every restart draws a new one).
    pub mean: Option<Vec<f64>>,
    /// Seed of the one random generator.
    pub seed: u64,
}

impl CmaesConfig {
    /// Checks every field; the error names the first invalid one.
    pub fn validate(&self) -> Result<(), TuningError> {
        if self.dims == 0 {
            return Err(TuningError::invalid("dims", "must be at least 1, got 0"));
        }
        if !(self.sigma0.is_finite() && self.sigma0 > 0.0) {
            return Err(TuningError::invalid(
                "sigma0",
                format!("must be finite and > 0, got {}", self.sigma0),
            ));
        }
        if let Some(p) = self.population {
            if p < 2 {
                return Err(TuningError::invalid(
                    "population",
                    format!("must be at least 2, got {p}"),
                ));
            }
        }
        if let Some(m) = &self.mean {
            if m.len() != self.dims || m.iter().any(|v| !(0.0..=1.0).contains(v)) {
                return Err(TuningError::invalid(
                    "mean",
                    format!("must have {} values in [0, 1], got {m:?}", self.dims),
                ));
            }
        }
        Ok(())
    }
}

/// Runs CMA-ES. `evaluate` gets one generation's points (in `[0, 1]ⁿ`) and returns their costs
/// in the same order, or `None` to stop the run.
pub fn minimize_unit<E>(config: &CmaesConfig, mut evaluate: E) -> Result<(), TuningError>
where
    E: FnMut(&[Vec<f64>]) -> Result<Option<Vec<f64>>, TuningError>,
{
    config.validate()?;
    let n = config.dims;
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let mut lambda = config
        .population
        .unwrap_or(4 + (3.0 * (n as f64).ln()).floor() as usize);
    let mut used = 0;
    let mut first = true;
    loop {
        let mean = match (&config.mean, first) {
            (Some(m), true) => m.clone(),
            _ => (0..n).map(|_| rng.random::<f64>()).collect(),
        };
        first = false;
        match run_once(config, lambda, mean, &mut rng, &mut used, &mut evaluate)? {
            End::Restart => lambda *= 2,
            End::Done => return Ok(()),
        }
    }
}

enum End {
    Restart,
    Done,
}

fn run_once<E>(
    config: &CmaesConfig,
    lambda: usize,
    mut mean: Vec<f64>,
    rng: &mut ChaCha8Rng,
    used: &mut usize,
    evaluate: &mut E,
) -> Result<End, TuningError>
where
    E: FnMut(&[Vec<f64>]) -> Result<Option<Vec<f64>>, TuningError>,
{
    let n = config.dims;
    let nf = n as f64;
    let mu = lambda / 2;
    let raw: Vec<f64> = (0..mu)
        .map(|i| (mu as f64 + 0.5).ln() - ((i + 1) as f64).ln())
        .collect();
    let sum: f64 = raw.iter().sum();
    let w: Vec<f64> = raw.iter().map(|v| v / sum).collect();
    let mueff = 1.0 / w.iter().map(|v| v * v).sum::<f64>();
    let cc = (4.0 + mueff / nf) / (nf + 4.0 + 2.0 * mueff / nf);
    let cs = (mueff + 2.0) / (nf + mueff + 5.0);
    let c1 = 2.0 / ((nf + 1.3).powi(2) + mueff);
    let cmu = (1.0 - c1).min(2.0 * (mueff - 2.0 + 1.0 / mueff) / ((nf + 2.0).powi(2) + mueff));
    let damps = 1.0 + 2.0 * (((mueff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + cs;
    let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));

    let mut sigma = config.sigma0;
    let mut c = identity(n);
    let mut b = identity(n);
    let mut d = vec![1.0; n];
    let mut pc = vec![0.0; n];
    let mut ps = vec![0.0; n];
    let mut best = f64::INFINITY;
    let mut stale = 0;
    let patience = 10 + (30 * n).div_ceil(lambda);
    let mut generation = 0usize;

    loop {
        if *used + lambda > config.budget {
            return Ok(End::Done);
        }
        // Sample and repair.
        let mut xs = Vec::with_capacity(lambda);
        for _ in 0..lambda {
            let z: Vec<f64> = (0..n).map(|_| StandardNormal.sample(rng)).collect();
            let x: Vec<f64> = (0..n)
                .map(|i| {
                    let y: f64 = (0..n).map(|j| b[i][j] * d[j] * z[j]).sum();
                    (mean[i] + sigma * y).clamp(0.0, 1.0)
                })
                .collect();
            xs.push(x);
        }
        let Some(costs) = evaluate(&xs)? else {
            return Ok(End::Done);
        };
        if costs.len() != lambda {
            return Err(TuningError::CostCount {
                expected: lambda,
                got: costs.len(),
            });
        }
        *used += lambda;
        generation += 1;
        let mut order: Vec<usize> = (0..lambda).collect();
        let rank = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
        // Stable sort: among equal costs the earlier sample ranks first.
        order.sort_by(|&i, &j| rank(costs[i]).total_cmp(&rank(costs[j])));
        let gen_best = rank(costs[order[0]]);
        if gen_best < best {
            best = gen_best;
            stale = 0;
        } else {
            stale += 1;
        }

        let old = mean.clone();
        mean = (0..n)
            .map(|i| (0..mu).map(|k| w[k] * xs[order[k]][i]).sum())
            .collect();
        let step: Vec<f64> = (0..n).map(|i| (mean[i] - old[i]) / sigma).collect();
        // C^{-1/2} step = B D^{-1} Bᵀ step.
        let bt_step: Vec<f64> = (0..n)
            .map(|j| (0..n).map(|i| b[i][j] * step[i]).sum::<f64>() / d[j])
            .collect();
        let inv_sqrt_step: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| b[i][j] * bt_step[j]).sum())
            .collect();
        let k_s = (cs * (2.0 - cs) * mueff).sqrt();
        for i in 0..n {
            ps[i] = (1.0 - cs) * ps[i] + k_s * inv_sqrt_step[i];
        }
        let ps_norm = ps.iter().map(|v| v * v).sum::<f64>().sqrt();
        let hsig = ps_norm / (1.0 - (1.0 - cs).powi(2 * generation as i32)).sqrt() / chi_n
            < 1.4 + 2.0 / (nf + 1.0);
        let k_c = (cc * (2.0 - cc) * mueff).sqrt();
        for i in 0..n {
            pc[i] = (1.0 - cc) * pc[i] + if hsig { k_c * step[i] } else { 0.0 };
        }
        let ys: Vec<Vec<f64>> = (0..mu)
            .map(|k| (0..n).map(|i| (xs[order[k]][i] - old[i]) / sigma).collect())
            .collect();
        let dh = if hsig { 0.0 } else { cc * (2.0 - cc) };
        for i in 0..n {
            for j in 0..=i {
                let rank_mu: f64 = (0..mu).map(|k| w[k] * ys[k][i] * ys[k][j]).sum();
                let v = (1.0 - c1 - cmu) * c[i][j]
                    + c1 * (pc[i] * pc[j] + dh * c[i][j])
                    + cmu * rank_mu;
                c[i][j] = v;
                c[j][i] = v;
            }
        }
        sigma *= ((cs / damps) * (ps_norm / chi_n - 1.0)).exp();
        sigma = sigma.min(1.0);
        let (values, vectors) = jacobi_eigen(&c);
        b = vectors;
        d = values.iter().map(|v| v.max(1e-300).sqrt()).collect();
        let dmax = d.iter().copied().fold(0.0, f64::max);
        let dmin = d.iter().copied().fold(f64::INFINITY, f64::min);
        let degenerate = sigma * dmax < 1e-8 || (dmax / dmin).powi(2) > 1e14 || !sigma.is_finite();
        if degenerate || stale >= patience {
            return Ok(End::Restart);
        }
    }
}

fn identity(n: usize) -> Vec<Vec<f64>> {
    (0..n)
        .map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
        .collect()
}

/// Eigenvalues and eigenvectors (columns) of a symmetric matrix by cyclic Jacobi rotations.
// Index loops: a rotation touches rows and columns p and q of the same matrix.
#[allow(clippy::needless_range_loop)]
fn jacobi_eigen(m: &[Vec<f64>]) -> (Vec<f64>, Vec<Vec<f64>>) {
    let n = m.len();
    let mut a: Vec<Vec<f64>> = m.to_vec();
    let mut v = identity(n);
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        let diag: f64 = (0..n).map(|i| a[i][i] * a[i][i]).sum();
        if off <= 1e-30 * diag.max(1e-300) {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[p][q].abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let cos = 1.0 / (t * t + 1.0).sqrt();
                let sin = t * cos;
                for k in 0..n {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = cos * akp - sin * akq;
                    a[k][q] = sin * akp + cos * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = cos * apk - sin * aqk;
                    a[q][k] = sin * apk + cos * aqk;
                }
                for row in v.iter_mut() {
                    let (vkp, vkq) = (row[p], row[q]);
                    row[p] = cos * vkp - sin * vkq;
                    row[q] = sin * vkp + cos * vkq;
                }
            }
        }
    }
    ((0..n).map(|i| a[i][i]).collect(), v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobi_reconstructs_the_matrix() {
        let m = vec![
            vec![4.0, 1.0, 0.5],
            vec![1.0, 3.0, 0.2],
            vec![0.5, 0.2, 1.0],
        ];
        let (d, v) = jacobi_eigen(&m);
        for i in 0..3 {
            for j in 0..3 {
                let r: f64 = (0..3).map(|k| v[i][k] * d[k] * v[j][k]).sum();
                assert!((r - m[i][j]).abs() < 1e-12, "{i} {j}: {r}");
            }
        }
    }

    fn run(seed: u64, f: impl Fn(&[f64]) -> f64) -> (f64, usize) {
        let config = CmaesConfig {
            dims: 8,
            budget: 4000,
            sigma0: 0.3,
            population: None,
            mean: None,
            seed,
        };
        let mut best = f64::INFINITY;
        let mut used = 0;
        minimize_unit(&config, |xs| {
            used += xs.len();
            let c: Vec<f64> = xs.iter().map(|x| f(x)).collect();
            best = c.iter().copied().fold(best, f64::min);
            Ok(Some(c))
        })
        .unwrap();
        (best, used)
    }

    #[test]
    fn solves_an_ill_conditioned_ellipsoid_within_its_budget() {
        // Optimum at 0.3 in every coordinate, axis scales spanning 10³.
        let ellipsoid = |x: &[f64]| {
            x.iter()
                .enumerate()
                .map(|(i, v)| 1e3f64.powf(i as f64 / 7.0) * (v - 0.3).powi(2))
                .sum::<f64>()
        };
        for seed in 0..3 {
            let (best, used) = run(seed, ellipsoid);
            assert!(best < 1e-10, "seed {seed}: {best}");
            assert!(used <= 4000);
        }
        assert_eq!(run(5, ellipsoid), run(5, ellipsoid));
    }

    #[test]
    fn bad_settings_are_named() {
        let mut c = CmaesConfig {
            dims: 2,
            budget: 10,
            sigma0: 0.0,
            population: None,
            mean: None,
            seed: 0,
        };
        let e = minimize_unit(&c, |_| Ok(None)).unwrap_err().to_string();
        assert!(e.contains("sigma0"), "{e}");
        c.sigma0 = 0.3;
        c.mean = Some(vec![2.0, 0.0]);
        let e = minimize_unit(&c, |_| Ok(None)).unwrap_err().to_string();
        assert!(e.contains("mean"), "{e}");
    }
}
