//! Tuning methods (`--method`): the cold-start searches beat the paper's PSO where it fails, every
//! method is bit-identical across thread counts, `paper` is exactly `tune`, bad names are named.

use quadsmc_controllers::tuning::{
    tune, tune_with, ActuatorDemand, Outcome, PsoConfig, TuneMethod, TuningProblem, TuningResult,
};
use quadsmc_controllers::{LawKind, SmcGains};
use quadsmc_env::{ActuatorMode, BackendKind, Scenario};

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

/// The whole deterministic output: gains, best cost, evaluations and history. serde_json writes
/// the shortest representation that parses back to the same f64, so equal text is equal bits.
fn bits(r: &TuningResult) -> String {
    serde_json::to_string(&(&r.gains, r.best_cost, r.pso.evaluations, &r.pso.history)).unwrap()
}

/// SSF-SMC hover on the analytic backend with the paper's box `[0, 500]`, shortened flights.
fn cold(
    duration: f64,
    particles: usize,
    iterations: usize,
    seed: u64,
) -> (TuningProblem, PsoConfig) {
    let mut problem = TuningProblem::paper(
        LawKind::SmoothSign,
        Scenario::preset("hover").unwrap(),
        BackendKind::Analytic,
    );
    problem.flight.duration = Some(duration);
    let mut pso = problem.pso_config(seed);
    pso.particles = particles;
    pso.iterations = iterations;
    (problem, pso)
}

#[test]
fn cold_start_search_beats_the_paper_pso_on_the_paper_box() {
    // 24 × 8 = 192 flights in the paper's box (uniform draws finish in < 0.2 % of cases,
    // docs/TUNING.md); the log-scaled CMA-ES (`auto`) starts among flyable gains.
    let (problem, pso) = cold(5.0, 24, 8, 3);
    let paper = tune(&problem, &pso, &mut ()).unwrap();
    let auto = tune_with(&problem, &pso, TuneMethod::Auto, &mut ()).unwrap();
    let table2 = problem
        .evaluate_gains(&SmcGains::paper(LawKind::SmoothSign))
        .cost;
    // The task is one the paper's PSO fails: after 192 flights it is more than 10× above Table 2
    // (CF1 94 against 3.67 here); `auto` from the same seed gets at least twice as close (14.7).
    assert!(paper.best_cost > 10.0 * table2, "paper {}", paper.best_cost);
    assert!(
        auto.best_cost < 0.5 * paper.best_cost,
        "auto {} vs paper {}",
        auto.best_cost,
        paper.best_cost
    );
    assert!(auto.pso.evaluations <= 192, "{}", auto.pso.evaluations);
    assert!(
        matches!(auto.best.outcome, Outcome::Finished { .. }),
        "{:?}",
        auto.best
    );
    assert!(
        auto.best_cost < paper.best_cost,
        "auto {} vs paper {}",
        auto.best_cost,
        paper.best_cost
    );
    // Every one of the improvements on its own also beats the paper here.
    for method in [TuneMethod::LogPso, TuneMethod::Cmaes, TuneMethod::Staged] {
        let r = tune_with(&problem, &pso, method, &mut ()).unwrap();
        assert!(r.best_cost < paper.best_cost, "{method}: {}", r.best_cost);
    }
}

#[test]
fn paper_method_is_exactly_tune() {
    let (problem, pso) = cold(2.0, 10, 3, 5);
    let a = tune(&problem, &pso, &mut ()).unwrap();
    let b = tune_with(&problem, &pso, TuneMethod::Paper, &mut ()).unwrap();
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(TuneMethod::default(), TuneMethod::Paper);
}

#[test]
fn every_method_is_the_same_on_one_and_two_threads_and_keeps_its_budget() {
    let (problem, pso) = cold(2.0, 10, 5, 9);
    for method in TuneMethod::ALL {
        let one = pool(1)
            .install(|| tune_with(&problem, &pso, method, &mut ()))
            .unwrap();
        let two = pool(2)
            .install(|| tune_with(&problem, &pso, method, &mut ()))
            .unwrap();
        assert_eq!((one.threads, two.threads), (1, 2));
        assert_eq!(bits(&one), bits(&two), "{method}");
        assert!(
            one.pso.evaluations <= 50,
            "{method}: {}",
            one.pso.evaluations
        );
        assert!(!one.pso.history.is_empty(), "{method}");
        // A different seed searches differently.
        let other = tune_with(
            &problem,
            &problem.pso_config(10).with_budget(10, 5),
            method,
            &mut (),
        )
        .unwrap();
        assert_ne!(bits(&one), bits(&other), "{method}");
    }
}

trait Budget {
    fn with_budget(self, particles: usize, iterations: usize) -> Self;
}

impl Budget for PsoConfig {
    fn with_budget(mut self, particles: usize, iterations: usize) -> Self {
        self.particles = particles;
        self.iterations = iterations;
        self
    }
}

#[test]
fn bad_method_names_are_errors_listing_the_names() {
    let e = "pso".parse::<TuneMethod>().unwrap_err().to_string();
    assert!(e.contains("`pso`"), "{e}");
    for name in TuneMethod::NAMES {
        assert!(e.contains(name), "{e}");
    }
    // A log-scaled search in a box below the floor is refused, naming the bound.
    let (problem, mut pso) = cold(1.0, 4, 2, 0);
    pso.bounds[3] = [0.0, 1e-7];
    let e = tune_with(&problem, &pso, TuneMethod::Cmaes, &mut ())
        .unwrap_err()
        .to_string();
    assert!(e.contains("bounds[3]"), "{e}");
}

#[test]
fn actuator_demand_of_table_2_with_rotors_and_ideal_actuation() {
    let mut problem = TuningProblem::paper(
        LawKind::SmoothSign,
        Scenario::preset("hover").unwrap(),
        BackendKind::Analytic,
    );
    problem.flight.duration = Some(3.0);
    let gains = SmcGains::paper(LawKind::SmoothSign);
    let ideal = ActuatorDemand::of_gains(&problem, &gains).unwrap();
    problem.sim.actuator.mode = ActuatorMode::RotorSpeeds;
    let rotors = ActuatorDemand::of_gains(&problem, &gains).unwrap();
    assert!((ideal.duration - 3.0).abs() < 1e-9, "{ideal:?}");
    assert!(
        rotors.duration > 0.0 && rotors.duration <= 3.0 + 1e-9,
        "{rotors:?}"
    );
    for d in [&ideal, &rotors] {
        assert!((0.0..=1.0).contains(&d.saturation_share), "{d:?}");
        assert!(d.rotor_rms.iter().all(|w| *w > 0.0 && *w <= d.rotor_peak));
        // Saturated steps exist exactly when the peak reaches ω_max.
        assert_eq!(
            d.saturation_share > 0.0,
            d.rotor_peak >= d.omega_max * (1.0 - 1e-9),
            "{d:?}"
        );
    }
    // Clamped rotors never exceed ω_max; Table 2's step asks for more than it (ideal
    // actuation), so the clamped rotors sit on the limit for part of the flight.
    assert!(rotors.rotor_peak <= problem.sim.actuator.omega_max + 1e-9);
    assert!(ideal.rotor_peak > ideal.omega_max, "{ideal:?}");
    assert!(rotors.saturation_share > 0.0, "{rotors:?}");
}
