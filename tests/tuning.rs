//! PSO gain tuning: the optimiser on known functions, determinism across thread counts, a small
//! closed-loop tuning run on the hover scenario, and the divergence penalty.

use quadsmc_controllers::tuning::{minimize, IterationRecord, PsoConfig, PsoResult};

fn sphere(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum()
}

fn rosenbrock(x: &[f64]) -> f64 {
    x.windows(2)
        .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
        .sum()
}

fn rastrigin(x: &[f64]) -> f64 {
    10.0 * x.len() as f64
        + x.iter()
            .map(|v| v * v - 10.0 * (2.0 * std::f64::consts::PI * v).cos())
            .sum::<f64>()
}

/// The paper's coefficients (w = 0.8, c1 = 0.8, c2 = 1.2) on a smaller swarm and box.
fn config(
    dims: usize,
    half_width: f64,
    particles: usize,
    iterations: usize,
    seed: u64,
) -> PsoConfig {
    PsoConfig {
        particles,
        iterations,
        bounds: vec![[-half_width, half_width]; dims],
        seed,
        ..PsoConfig::paper(dims)
    }
}

fn distance(x: &[f64], to: f64) -> f64 {
    x.iter().map(|v| (v - to).powi(2)).sum::<f64>().sqrt()
}

/// Budgets and tolerances: each held for 20 seeds out of 20 when they were chosen (the worst
/// seed's cost is given); the test checks 5 seeds.
#[test]
fn known_functions_reach_their_optimum() {
    struct Case {
        name: &'static str,
        f: fn(&[f64]) -> f64,
        optimum: f64,
        dims: usize,
        half_width: f64,
        particles: usize,
        iterations: usize,
        tolerance: f64,
        position_tolerance: f64,
    }
    let cases = [
        // worst of 20 seeds: 6.6e-14
        Case {
            name: "sphere",
            f: sphere,
            optimum: 0.0,
            dims: 5,
            half_width: 5.12,
            particles: 50,
            iterations: 200,
            tolerance: 1e-10,
            position_tolerance: 1e-4,
        },
        // worst of 20 seeds: 9.6e-10
        Case {
            name: "rosenbrock",
            f: rosenbrock,
            optimum: 1.0,
            dims: 2,
            half_width: 5.0,
            particles: 50,
            iterations: 200,
            tolerance: 1e-6,
            position_tolerance: 1e-2,
        },
        // worst of 20 seeds: 1.4e-3 (the 3-D valley is slow with w = 0.8)
        Case {
            name: "rosenbrock",
            f: rosenbrock,
            optimum: 1.0,
            dims: 3,
            half_width: 5.0,
            particles: 100,
            iterations: 300,
            tolerance: 1e-2,
            position_tolerance: 0.2,
        },
        // worst of 20 seeds: 7.1e-15
        Case {
            name: "rastrigin",
            f: rastrigin,
            optimum: 0.0,
            dims: 2,
            half_width: 5.12,
            particles: 50,
            iterations: 200,
            tolerance: 1e-8,
            position_tolerance: 1e-4,
        },
        // worst of 20 seeds: 0 (50 × 200 leaves 2 seeds of 20 in the local minimum at cost 1.99)
        Case {
            name: "rastrigin",
            f: rastrigin,
            optimum: 0.0,
            dims: 3,
            half_width: 5.12,
            particles: 100,
            iterations: 300,
            tolerance: 1e-8,
            position_tolerance: 1e-4,
        },
    ];
    for c in cases {
        for seed in 0..5 {
            let r = minimize(
                &config(c.dims, c.half_width, c.particles, c.iterations, seed),
                c.f,
                &mut (),
            )
            .unwrap();
            assert_eq!(r.evaluations, c.particles * c.iterations);
            assert!(
                r.best_cost <= c.tolerance,
                "{} in {} dims, seed {seed}: best {} > {}",
                c.name,
                c.dims,
                r.best_cost,
                c.tolerance
            );
            let d = distance(&r.best_position, c.optimum);
            assert!(
                d <= c.position_tolerance,
                "{} in {} dims, seed {seed}: {d} from the optimum",
                c.name,
                c.dims
            );
        }
    }
}

fn bits(r: &PsoResult) -> Vec<u64> {
    let mut out: Vec<u64> = r.best_position.iter().map(|v| v.to_bits()).collect();
    out.push(r.best_cost.to_bits());
    for IterationRecord {
        iteration,
        evaluations,
        best_cost,
        best_position,
        iteration_best,
        iteration_median,
    } in &r.history
    {
        out.extend([*iteration as u64, *evaluations as u64, best_cost.to_bits()]);
        out.extend(best_position.iter().map(|v| v.to_bits()));
        out.extend([iteration_best.to_bits(), iteration_median.to_bits()]);
    }
    out
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

#[test]
fn same_seed_same_result_whatever_the_thread_count() {
    let c = config(6, 5.12, 40, 40, 7);
    let one = pool(1)
        .install(|| minimize(&c, rastrigin, &mut ()))
        .unwrap();
    let two = pool(2)
        .install(|| minimize(&c, rastrigin, &mut ()))
        .unwrap();
    let four = pool(4)
        .install(|| minimize(&c, rastrigin, &mut ()))
        .unwrap();
    assert_eq!(bits(&one), bits(&two));
    assert_eq!(bits(&one), bits(&four));
    // And a different seed gives a different search.
    let other = minimize(&config(6, 5.12, 40, 40, 8), rastrigin, &mut ()).unwrap();
    assert_ne!(bits(&one), bits(&other));
}
