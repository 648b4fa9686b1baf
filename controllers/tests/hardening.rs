//! Hostile inputs to the runner and the tuner, generated: sizes bounded with errors naming the
//! argument, no empty flight that scores perfectly, no free lunch for the tuner, and
//! cancellation that stops a long call at once (docs/LIMITS.md).

use std::time::{Duration, Instant};

use proptest::prelude::*;
use quadsmc_controllers::tuning::{tune, Outcome, TuneOptions, TuningProblem};
use quadsmc_controllers::*;
use quadsmc_env::limits::{MAX_FLIGHT_STEPS, MAX_PARTICLES};
use quadsmc_env::{BackendKind, CancelScope, Scenario, SimConfig};

fn job(duration: f64) -> FlightJob {
    let mut j = FlightJob::new(
        paper_sim(BackendKind::Analytic),
        Scenario::preset("hover").unwrap(),
        ControllerSpec::by_name("msmc").unwrap(),
    );
    j.options.duration = Some(duration);
    j
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// Classes 1 and 7: a flight of any duration is refused naming `duration` (empty or too
    /// long to record), or flies at least one step, quickly refused before any allocation.
    #[test]
    fn flight_lengths_are_bounded(duration in prop_oneof![1e-12f64..1e-3, 1e-3f64..0.05, 1e5f64..1e300]) {
        let j = job(duration);
        let t = Instant::now();
        match j.check_size().and_then(|_| j.fly()) {
            Ok(f) => {
                prop_assert!(f.steps >= 1);
                prop_assert!((f.steps as f64) <= MAX_FLIGHT_STEPS);
            }
            Err(e) => prop_assert!(e.to_string().contains("`duration`"), "{e}"),
        }
        prop_assert!(t.elapsed() < Duration::from_secs(5));
    }

    /// Classes 1 and 10: swarm sizes are bounded and negative or NaN stop bounds refused, each
    /// error naming the option.
    #[test]
    fn tuning_sizes_and_stop_bounds_are_checked(
        particles in prop_oneof![Just(0usize), MAX_PARTICLES + 1..usize::MAX / 2],
        bound in prop_oneof![-1e300f64..0.0, Just(f64::NAN)],
    ) {
        let opts = TuneOptions { particles, ..TuneOptions::default() };
        let e = opts.build(Scenario::preset("hover").unwrap()).unwrap_err().to_string();
        prop_assert!(e.contains("`particles`"), "{e}");
        let mut o = FlightOptions::default();
        o.stop.max_tilt = Some(bound);
        let e = o.validate().unwrap_err().to_string();
        prop_assert!(e.contains("`stop.max_tilt`"), "{e}");
    }
}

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

/// Class 3: a cancelled batch and tune stop at once with `Interrupted` (the Python test sends
/// SIGINT to running calls).
#[test]
fn cancelled_calls_stop_at_once() {
    let scope = CancelScope::new();
    let mut jobs: Vec<FlightJob> = (0..64).map(|_| job(20.0)).collect();
    for j in &mut jobs {
        j.options.cancel = scope.token();
    }
    scope.cancel();
    let t = Instant::now();
    let out = fly_batch(&jobs);
    assert!(out
        .iter()
        .all(|r| matches!(r, Err(ControlError::Interrupted))));
    assert!(
        t.elapsed() < Duration::from_millis(500),
        "{:?}",
        t.elapsed()
    );

    let mut problem = TuningProblem::paper(
        LawKind::ModifiedExponential,
        Scenario::preset("hover").unwrap(),
        BackendKind::Analytic,
    );
    problem.flight.cancel = scope.token();
    let pso = problem.pso_config(0);
    let t = Instant::now();
    let e = tune(&problem, &pso, &mut ()).unwrap_err();
    assert!(e.to_string().contains("interrupted"), "{e}");
    assert!(t.elapsed() < Duration::from_secs(1), "{:?}", t.elapsed());
}
