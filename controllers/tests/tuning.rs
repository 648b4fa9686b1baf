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
        failed,
    } in &r.history
    {
        out.extend([
            *iteration as u64,
            *evaluations as u64,
            *failed as u64,
            best_cost.to_bits(),
        ]);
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

// ---------------------------------------------------------------------------------------------
// Closed-loop tuning on the hover scenario.

use quadsmc_controllers::tuning::{tune, Outcome, TuningProblem, TuningResult};
use quadsmc_controllers::{LawKind, SmcGains};
use quadsmc_env::{BackendKind, Scenario};

/// SSF-SMC on hover, CF1, with a box around sensible gains (the paper's [0, 500] box leaves a
/// 24-particle swarm without a single finished flight in its first iteration).
fn hover_problem(backend: BackendKind) -> (TuningProblem, quadsmc_controllers::tuning::PsoConfig) {
    let problem = TuningProblem::paper(
        LawKind::SmoothSign,
        Scenario::preset("hover").unwrap(),
        backend,
    );
    let mut pso = problem.pso_config(11);
    pso.particles = 24;
    pso.iterations = 8;
    // [λφ λθ λψ λx λy λz | kφ kθ kψ kx ky kz]
    pso.bounds = vec![
        [20.0, 250.0],
        [20.0, 250.0],
        [20.0, 250.0],
        [0.5, 10.0],
        [0.5, 10.0],
        [0.5, 10.0],
        [0.0, 20.0],
        [0.0, 20.0],
        [0.0, 20.0],
        [0.0, 10.0],
        [0.0, 10.0],
        [0.0, 10.0],
    ];
    (problem, pso)
}

fn temp_path(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("quadsmc-tuning-{}-{name}", std::process::id()))
}

#[test]
fn small_hover_run_improves_and_its_gains_reload_to_the_same_cost() {
    let (problem, pso) = hover_problem(BackendKind::Analytic);
    let result = tune(&problem, &pso, &mut ()).unwrap();
    let costs = result.pso.best_costs();
    assert_eq!(costs.len(), 8);
    assert_eq!(result.pso.evaluations, 24 * 8);
    assert!(
        costs[0] < problem.penalty.base,
        "no finished flight in the first iteration: {costs:?}"
    );
    assert!(
        costs[7] < costs[0],
        "no improvement over the first iteration: {costs:?}"
    );
    for w in costs.windows(2) {
        assert!(w[1] <= w[0]);
    }
    // The re-flown best is the best the swarm saw, and it is a finished CF1.
    assert_eq!(result.best.cost.to_bits(), result.best_cost.to_bits());
    assert!(matches!(result.best.outcome, Outcome::Finished { .. }));
    let m = result.best_metrics.as_ref().unwrap();
    assert!((m.cf1 - result.best_cost).abs() < 1e-12);

    // Saved as a preset, reloaded by the controllers, flown again: the same cost, bit for bit.
    let path = temp_path("ssf_smc_hover.json");
    result.gains.save(&path).unwrap();
    let loaded = SmcGains::load(path.to_str().unwrap()).unwrap();
    assert_eq!(loaded, result.gains);
    let again = problem.evaluate_gains(&loaded);
    assert_eq!(again.cost.to_bits(), result.best_cost.to_bits());
    // And the report is written beside it.
    let report = temp_path("ssf_smc_hover.report.json");
    result.report(&problem, &pso).save(&report).unwrap();
    let text = std::fs::read_to_string(&report).unwrap();
    assert!(text.contains("\"best_costs\""));
    let _ = std::fs::remove_file(path);
    let _ = std::fs::remove_file(report);
}

fn tuning_bits(r: &TuningResult) -> Vec<u64> {
    let mut out = bits(&r.pso);
    out.extend(r.gains.to_vector().iter().map(|v| v.to_bits()));
    out
}

#[test]
fn closed_loop_tuning_is_the_same_on_one_and_two_threads() {
    for backend in [BackendKind::Analytic, BackendKind::Rapier] {
        let (mut problem, mut pso) = hover_problem(backend);
        problem.flight.duration = Some(3.0);
        pso.particles = 10;
        pso.iterations = 4;
        let one = pool(1).install(|| tune(&problem, &pso, &mut ())).unwrap();
        let two = pool(2).install(|| tune(&problem, &pso, &mut ())).unwrap();
        assert_eq!((one.threads, two.threads), (1, 2));
        assert_eq!(tuning_bits(&one), tuning_bits(&two), "{backend:?}");
        assert_eq!(one.gains, two.gains);
    }
}

/// λx = kx = 500 with the paper's attitude gains tips the vehicle over within a few
/// hundredths of a second. Its truncated flight has a *smaller* CF1 than any finished hover
/// (little time to accumulate error), so only the penalty keeps it from winning.
#[test]
fn a_diverging_particle_never_becomes_the_best() {
    let (problem, mut pso) = hover_problem(BackendKind::Analytic);
    let paper = problem
        .space
        .position(&SmcGains::paper(LawKind::SmoothSign))
        .unwrap();
    let mut unstable = paper.clone();
    unstable[3] = 500.0; // λx
    unstable[9] = 500.0; // kx
    pso.bounds[3] = [0.5, 500.0];
    pso.bounds[9] = [0.0, 500.0];
    pso.initial = vec![unstable.clone(), paper];

    let e = problem.evaluate(&unstable);
    let Outcome::Diverged { time, .. } = e.outcome else {
        panic!("expected a divergence: {e:?}")
    };
    assert!(time < 1.0, "{time}");
    assert!(e.cost > problem.penalty.base);
    let (_, truncated) = problem
        .fly(&problem.space.gains(&unstable).unwrap())
        .unwrap();

    let result = tune(&problem, &pso, &mut ()).unwrap();
    assert!(
        truncated.cf1 < result.best_cost,
        "the truncated flight ({}) would have won without the penalty (best {})",
        truncated.cf1,
        result.best_cost
    );
    assert_ne!(result.pso.best_position, unstable);
    assert!(
        matches!(result.best.outcome, Outcome::Finished { .. }),
        "{:?}",
        result.best
    );
    assert!(result.pso.history[0].failed >= 1);
    for r in &result.pso.history {
        assert!(
            r.best_cost < problem.penalty.base,
            "iteration {}: {}",
            r.iteration,
            r.best_cost
        );
    }

    // The same search through the generic optimiser, logging every evaluation: the same
    // history, and every failed flight cost more than every finished one.
    let log = std::sync::Mutex::new(Vec::new());
    let plain = minimize(
        &pso,
        |x: &[f64]| {
            let e = problem.evaluate(x);
            log.lock().unwrap().push(e.clone());
            e.cost
        },
        &mut (),
    )
    .unwrap();
    // (`failed` differs: a plain function's failures are its non-finite costs.)
    let mut tuned = result.pso.clone();
    tuned.history.iter_mut().for_each(|r| r.failed = 0);
    assert_eq!(bits(&plain), bits(&tuned));
    let log = log.into_inner().unwrap();
    let worst_finished = log
        .iter()
        .filter(|e| !e.failed())
        .map(|e| e.cost)
        .fold(f64::MIN, f64::max);
    let best_failed = log
        .iter()
        .filter(|e| e.failed())
        .map(|e| e.cost)
        .fold(f64::MAX, f64::min);
    let failed = log.iter().filter(|e| e.failed()).count();
    assert!(failed > 0);
    assert!(
        worst_finished < best_failed,
        "{worst_finished} vs {best_failed}"
    );
}

// ---------------------------------------------------------------------------------------------
// Executors: a batch flown elsewhere gives the local run, bit for bit.

use quadsmc_controllers::tuning::{
    evaluate_batch, tune_with_on, Evaluation, Executor, Local, TuneMethod, TuningError,
};

/// What a remote executor does: the problem and the positions cross a process boundary as
/// JSON, the batch is split into chunks evaluated one after another, the evaluations come
/// back as JSON.
struct Remote {
    chunk: usize,
    batches: usize,
}

impl Executor for Remote {
    fn evaluate(
        &mut self,
        problem: &TuningProblem,
        positions: &[Vec<f64>],
        _tick: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Vec<Evaluation>, TuningError> {
        self.batches += 1;
        let sent = serde_json::to_string(problem).unwrap();
        let mut out = Vec::new();
        for chunk in positions.chunks(self.chunk) {
            let problem: TuningProblem = serde_json::from_str(&sent).unwrap();
            let xs: Vec<Vec<f64>> =
                serde_json::from_str(&serde_json::to_string(chunk).unwrap()).unwrap();
            let back = serde_json::to_string(&evaluate_batch(&problem, &xs)).unwrap();
            out.extend(serde_json::from_str::<Vec<Evaluation>>(&back).unwrap());
        }
        Ok(out)
    }

    fn threads(&self) -> usize {
        3
    }
}

/// Returns one evaluation too few.
struct Short;

impl Executor for Short {
    fn evaluate(
        &mut self,
        problem: &TuningProblem,
        positions: &[Vec<f64>],
        _tick: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Vec<Evaluation>, TuningError> {
        Ok(evaluate_batch(problem, &positions[1..]))
    }

    fn threads(&self) -> usize {
        1
    }
}

#[test]
fn a_remote_executor_gives_the_local_run_for_every_method() {
    let (mut problem, mut pso) = hover_problem(BackendKind::Analytic);
    problem.flight.duration = Some(2.0);
    pso.particles = 8;
    pso.iterations = 3;
    for method in [TuneMethod::Paper, TuneMethod::Cmaes, TuneMethod::Staged] {
        let local = tune_with_on(&problem, &pso, method, &mut (), &mut Local).unwrap();
        let mut remote = Remote {
            chunk: 3,
            batches: 0,
        };
        let far = tune_with_on(&problem, &pso, method, &mut (), &mut remote).unwrap();
        assert!(
            remote.batches >= 2,
            "{method:?}: {} batches",
            remote.batches
        );
        assert_eq!(tuning_bits(&local), tuning_bits(&far), "{method:?}");
        assert_eq!(local.gains, far.gains, "{method:?}");
        assert_eq!(far.threads, 3);
    }
    let e = tune_with_on(&problem, &pso, TuneMethod::Paper, &mut (), &mut Short).unwrap_err();
    assert!(e.to_string().contains("expected 8"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// No free lunch: the tuner cannot win by not flying.

use quadsmc_controllers::tuning::TuneOptions;
use quadsmc_env::SimConfig;

/// Class 7: the tuner cannot win by not flying. An empty flight is refused; a flight stopped at
/// its first step costs more than any finished flight.
#[test]
fn no_free_lunch_for_the_tuner() {
    let scenario = Scenario::preset("hover").unwrap();
    let mut problem = TuningProblem::paper(
        LawKind::ModifiedExponential,
        scenario,
        BackendKind::Analytic,
    );
    problem.flight.duration = Some(2.0);
    let real = problem.evaluate_gains(&SmcGains::paper(LawKind::ModifiedExponential));
    assert!(matches!(real.outcome, Outcome::Finished { .. }), "{real:?}");

    // An empty flight: refused before anything flies.
    let mut empty = problem.clone();
    empty.flight.duration = Some(1e-9);
    let e = empty.validate().unwrap_err().to_string();
    assert!(e.contains("`duration`"), "{e}");
    let mut opts = TuneOptions {
        duration: Some(1e-9),
        particles: 2,
        iterations: 1,
        ..TuneOptions::default()
    };
    assert!(opts.build(Scenario::preset("hover").unwrap()).is_err());
    // A physics rate so low that the flight has no step.
    opts.duration = None;
    let mut slow = problem.clone();
    slow.sim = SimConfig {
        physics_dt: 0.9,
        ..slow.sim
    };
    slow.flight.duration = Some(0.4);
    assert!(slow.validate().is_err());

    // Gains that stop the flight at step 0 (a tight error bound fires at once).
    let mut stopped = problem.clone();
    stopped.flight.stop.max_abs_error = Some([1e-12; 6]);
    let first = stopped.evaluate_gains(&SmcGains::paper(LawKind::ModifiedExponential));
    assert!(
        matches!(first.outcome, Outcome::Diverged { time, .. } if time == 0.0),
        "{first:?}"
    );
    println!(
        "real flight cost {:.6}, stopped-at-step-0 cost {:.3e}",
        real.cost, first.cost
    );
    assert!(first.cost > real.cost);
    let r = tune(
        &stopped,
        &{
            let mut p = stopped.pso_config(1);
            p.particles = 4;
            p.iterations = 2;
            p
        },
        &mut (),
    )
    .unwrap();
    assert!(r.best_cost > real.cost, "{} <= {}", r.best_cost, real.cost);
}
