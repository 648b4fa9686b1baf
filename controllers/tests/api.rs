//! The public API: gain files, flat vectors, controller descriptions, runner options, the
//! errors bad input gets, the bounds on a flight's length and cancellation (docs/LIMITS.md).

use std::time::{Duration, Instant};

use proptest::prelude::*;
use quadsmc_controllers::tuning::{tune, TuningProblem};
use quadsmc_controllers::*;
use quadsmc_env::limits::MAX_FLIGHT_STEPS;
use quadsmc_env::*;

#[test]
fn gains_round_trip_through_a_file() {
    let dir = std::env::temp_dir().join(format!("quadsmc-gains-{}", std::process::id()));
    for g in SmcGains::paper_all() {
        let path = dir.join(format!("{}.json", g.law.name()));
        g.save(&path).unwrap();
        assert_eq!(SmcGains::load(path.to_str().unwrap()).unwrap(), g);
        let spec = ControllerSpec::by_name(path.to_str().unwrap()).unwrap();
        assert_eq!(spec.name(), g.name);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn flat_vectors_build_controllers() {
    let p = QuadParams::default();
    let hover = Scenario::preset("hover").unwrap();
    for law in LawKind::ALL {
        let n = SmcGains::dims(law);
        assert_eq!(
            n,
            if law == LawKind::ModifiedExponential {
                18
            } else {
                12
            }
        );
        let v: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
        let g = SmcGains::from_vector(law, &v).unwrap();
        assert_eq!(g.to_vector(), v);
        assert_eq!(SmcGains::vector_names(law).len(), n);
        let c = ControllerSpec::smc(g)
            .build(&p, &hover, OutputMode::Wrench)
            .unwrap();
        assert_eq!(c.name(), law.controller_name());
    }
}

#[test]
fn bad_input_is_an_error_that_names_the_problem() {
    let expect = |r: Result<SmcGains, ControlError>, needle: &str| {
        let e = r.unwrap_err().to_string();
        assert!(e.contains(needle), "`{e}` does not mention `{needle}`");
    };
    let mut v = SmcGains::paper(LawKind::Sign).to_vector();
    v[4] = -1.0;
    expect(SmcGains::from_vector(LawKind::Sign, &v), "lambda[y]");
    v[4] = 1.0;
    v[6] = f64::NAN;
    expect(SmcGains::from_vector(LawKind::Sign, &v), "k[phi]");
    expect(
        SmcGains::from_vector(LawKind::ModifiedExponential, &v),
        "18",
    );
    expect(SmcGains::paper_by_name("tanh-smc"), "tanh-smc");
    expect(
        SmcGains::load("/nonexistent/gains.json"),
        "/nonexistent/gains.json",
    );
    let mut g = SmcGains::paper(LawKind::Saturation);
    g.mu = 0.0;
    expect(g.validate().map(|_| g.clone()), "mu");
    let mut g = SmcGains::paper(LawKind::SmoothSign);
    g.epsilon = Some(2.0);
    expect(g.validate().map(|_| g.clone()), "epsilon");

    let e = ControllerSpec::by_name("lqr").unwrap_err().to_string();
    assert!(e.contains("lqr") && e.contains("se3"), "{e}");
    let e = "sigmoid".parse::<LawKind>().unwrap_err().to_string();
    assert!(e.contains("sigmoid"), "{e}");
    let e = "round"
        .parse::<SmoothSignBoundary>()
        .unwrap_err()
        .to_string();
    assert!(e.contains("round") && e.contains("exp_inv_eps"), "{e}");
    let e = SlidingSurface::new(f64::NAN).unwrap_err().to_string();
    assert!(e.contains("lambda"), "{e}");
    let p = QuadParams::default();
    let e = PidController::new(
        PidGains {
            tilt_limit: -1.0,
            ..Default::default()
        },
        &p,
        OutputMode::Wrench,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("tilt_limit"), "{e}");
    let e = Se3Controller::new(
        Se3Gains {
            yaw_step_limit: 2.0,
            ..Se3Gains::for_params(&p)
        },
        &p,
        OutputMode::Wrench,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("yaw_step_limit"), "{e}");
    let out = OutputMode::RotorSpeeds {
        omega_max: 0.0,
        omega_min: 0.0,
        allocation: Allocation::Clamp,
    };
    let e = SlidingModeController::builder(SmcGains::paper(LawKind::Sign))
        .output(out)
        .build(&p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("omega_max"), "{e}");

    let mut job = FlightJob::new(
        SimConfig::default(),
        Scenario::preset("hover").unwrap(),
        ControllerSpec::by_name("pid").unwrap(),
    );
    job.options.control_every = 0;
    assert!(job.fly().unwrap_err().to_string().contains("control_every"));
    job.options.control_every = 1;
    job.options.duration = Some(-1.0);
    assert!(job.fly().unwrap_err().to_string().contains("duration"));
}

#[test]
fn controller_specs_serialise() {
    for spec in ControllerSpec::all() {
        let text = serde_json::to_string(&spec).unwrap();
        let back: ControllerSpec = serde_json::from_str(&text).unwrap();
        assert_eq!(back, spec);
    }
    let spec: ControllerSpec = serde_json::from_str(r#"{"type": "pid"}"#).unwrap();
    assert_eq!(spec.name(), "PID");
    let job = FlightJob::new(
        SimConfig::default(),
        Scenario::preset("hover").unwrap(),
        spec,
    );
    let text = serde_json::to_string(&job).unwrap();
    assert_eq!(serde_json::from_str::<FlightJob>(&text).unwrap(), job);
}

/// Recording modes and a slower control rate (zero-order hold): PID at 100 Hz still hovers.
#[test]
fn recording_and_control_rate() {
    let mut job = FlightJob::new(
        paper_sim(BackendKind::Rapier),
        Scenario::preset("hover").unwrap(),
        ControllerSpec::by_name("pid").unwrap(),
    );
    job.options.duration = Some(10.0);
    let off = job.fly().unwrap();
    assert!(off.samples.is_empty() && off.signals.len() == 10_000);
    job.options.record = Record::Every(10);
    let every = job.fly().unwrap();
    assert_eq!(every.samples.len(), 1000);
    assert_eq!(every.signals, off.signals);
    assert!((every.samples[1].time - 0.01).abs() < 1e-12);
    job.options.control_every = 10;
    job.options.duration = None;
    let slow = job.fly().unwrap();
    // Commands are held for 10 physics steps.
    let u = &slow.signals.wrench[1];
    assert!(u[1..10].iter().all(|x| *x == u[0]) && u[10] != u[9]);
    for i in 3..6 {
        assert!(slow.signals.errors[i].last().unwrap().abs() < 0.01);
    }
}

/// The cheap mode for tuning: early stop on an error bound, metrics without the FFTs.
#[test]
fn early_stop_on_an_error_bound() {
    let mut job = FlightJob::new(
        paper_sim(BackendKind::Analytic),
        Scenario::preset("hover").unwrap(),
        ControllerSpec::paper(LawKind::Sign),
    );
    job.options.stop.max_abs_error = Some([1.0, 1.0, 10.0, 10.0, 1.5, 10.0]);
    let f = job.fly().unwrap();
    match &f.stop {
        Some(StopReason::ErrorBound { channel, value }) => {
            assert!(channel == "y" && value.abs() > 1.5)
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(f.steps, 0);
    let m = f.metrics(&MetricOptions::cheap());
    assert_eq!(m.duration, 0.0);
}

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
