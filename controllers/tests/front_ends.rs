//! What the front ends (the examples, the Python binding) build from the core: tuning options,
//! partial gain dicts, the attitude-mode environment, the flight-size guard.

use proptest::prelude::*;
use quadsmc_controllers::tuning::{
    tune, BoundaryHandling, Cost, PsoConfig, TuneOptions, TuningProblem,
};
use quadsmc_controllers::*;
use quadsmc_env::limits::MAX_PARTICLES;
use quadsmc_env::*;

#[test]
fn tune_options_default_to_the_papers_settings() {
    let o = TuneOptions::default();
    let scenario = Scenario::preset("hover").unwrap();
    let (problem, pso) = o.build(scenario.clone()).unwrap();
    let paper = TuningProblem::paper(
        LawKind::ModifiedExponential,
        scenario,
        BackendKind::Analytic,
    );
    assert_eq!(problem, paper);
    assert_eq!(pso, paper.pso_config(0));
    assert_eq!(pso, PsoConfig::paper(18));
    assert!(!problem.sim.plant.ground);
}

#[test]
fn tune_options_are_serde_with_unknown_fields_refused() {
    let o: TuneOptions = serde_json::from_str(
        r#"{"controller": "sign", "particles": 7, "fix": [["lambda", 10.0]], "bounds": [["k", [0.0, 5.0]]]}"#,
    )
    .unwrap();
    assert_eq!(o.controller, LawKind::Sign);
    assert_eq!(o.particles, 7);
    assert_eq!(o.iterations, TuneOptions::default().iterations);
    let back: TuneOptions = serde_json::from_str(&serde_json::to_string(&o).unwrap()).unwrap();
    assert_eq!(back, o);
    let err = serde_json::from_str::<TuneOptions>(r#"{"particle": 7}"#).unwrap_err();
    assert!(err.to_string().contains("particle"), "{err}");
}

#[test]
fn tune_options_apply_fix_and_bounds_in_order() {
    let o = TuneOptions {
        controller: LawKind::Sign,
        fix: vec![("lambda".into(), 10.0)],
        bounds: vec![("k".into(), [0.0, 5.0]), ("k_psi".into(), [1.0, 2.0])],
        lower: 0.5,
        upper: 50.0,
        boundary: BoundaryHandling::Reflect,
        sim: SimOptions {
            ground: true,
            ..TuneOptions::default().sim
        },
        cost: Some(Cost::Cf2),
        ..TuneOptions::default()
    };
    let (problem, pso) = o.build(Scenario::preset("hover").unwrap()).unwrap();
    // λ fixed: only the six k are searched.
    assert_eq!(problem.dims(), 6);
    assert_eq!(problem.space.gains(&[1.0; 6]).unwrap().lambda, [10.0; 6]);
    let k3 = problem.space.dimension("k_psi").unwrap();
    for (d, b) in pso.bounds.iter().enumerate() {
        assert_eq!(*b, if d == k3 { [1.0, 2.0] } else { [0.0, 5.0] });
    }
    assert_eq!(pso.boundary, BoundaryHandling::Reflect);
    assert!(problem.sim.plant.ground);
    assert_eq!(problem.cost, Cost::Cf2);
}

#[test]
fn tune_options_errors_name_the_option() {
    let hover = || Scenario::preset("hover").unwrap();
    let cases: [(TuneOptions, &str); 4] = [
        (
            TuneOptions {
                threads: Some(0),
                ..TuneOptions::default()
            },
            "threads",
        ),
        (
            TuneOptions {
                particles: 0,
                ..TuneOptions::default()
            },
            "particles",
        ),
        (
            TuneOptions {
                fix: vec![("lambda9".into(), 1.0)],
                ..TuneOptions::default()
            },
            "lambda9",
        ),
        (
            TuneOptions {
                bounds: vec![("q".into(), [0.0, 1.0])],
                ..TuneOptions::default()
            },
            "`q`",
        ),
    ];
    for (o, needle) in cases {
        let e = o.build(hover()).unwrap_err().to_string();
        assert!(e.contains(needle), "{needle}: {e}");
    }
}

#[test]
fn tune_options_run_is_tune_on_the_built_problem() {
    let o = TuneOptions {
        particles: 4,
        iterations: 2,
        duration: Some(0.5),
        warm_start: true,
        threads: Some(2),
        ..TuneOptions::default()
    };
    let (problem, pso) = o.build(Scenario::preset("hover").unwrap()).unwrap();
    let a = o.run(&problem, &pso, &mut ()).unwrap();
    let b = tune(&problem, &pso, &mut ()).unwrap();
    assert_eq!(a.gains, b.gains);
    assert_eq!(a.best_cost.to_bits(), b.best_cost.to_bits());
    assert_eq!(a.threads, 2);
}

#[test]
fn a_partial_gains_patch_keeps_the_other_gains() {
    let p = QuadParams::default();
    let patch = |text: &str| serde_json::from_str::<serde_json::Map<_, _>>(text).unwrap();
    let spec = ControllerSpec::paper(LawKind::ModifiedExponential)
        .with_gains_patch(patch(r#"{"lambda": [1, 2, 3, 4, 5, 6]}"#), &p)
        .unwrap();
    let ControllerSpec::Smc { gains, .. } = spec else {
        panic!("an SMC stays an SMC")
    };
    let paper = SmcGains::paper(LawKind::ModifiedExponential);
    assert_eq!(gains.lambda, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    assert_eq!((gains.k, gains.r), (paper.k, paper.r));

    let se3 = ControllerSpec::by_name("se3")
        .unwrap()
        .with_gains_patch(patch(r#"{"yaw_step_limit": 0.5}"#), &p)
        .unwrap();
    let ControllerSpec::Se3 { gains: Some(g) } = se3 else {
        panic!("SE(3) gets explicit gains")
    };
    let mut expected = Se3Gains::for_params(&p);
    expected.yaw_step_limit = 0.5;
    assert_eq!(g, expected);

    for name in ["msmc", "pid", "se3"] {
        let e = ControllerSpec::by_name(name)
            .unwrap()
            .with_gains_patch(patch(r#"{"lamda": 1.0}"#), &p)
            .unwrap_err();
        assert!(e.to_string().contains("lamda"), "{name}: {e}");
    }
}

#[test]
fn env_with_inner_loop_builds_every_action_mode() {
    for mode in [
        ActionMode::RotorSpeeds,
        ActionMode::Wrench,
        ActionMode::ThrustMoments,
        ActionMode::Attitude,
        ActionMode::Residual,
    ] {
        let mut config = EnvConfig::new(Scenario::preset("hover").unwrap());
        config.action_mode = mode;
        assert_eq!(
            env_inner_loop(&config).unwrap().is_some(),
            matches!(mode, ActionMode::Attitude | ActionMode::Residual)
        );
        let mut env = env_with_inner_loop(config.clone()).unwrap();
        env.reset(Some(0));
        let step = env.step(&env.hover_action()).unwrap();
        assert!(step.reward.is_finite());
        let v = vec_env_with_inner_loop(config, 2).unwrap();
        assert_eq!(v.num_envs(), 2);
    }
    // Without the loop the core refuses the attitude and residual modes, naming the mode.
    for mode in [ActionMode::Attitude, ActionMode::Residual] {
        let mut config = EnvConfig::new(Scenario::preset("hover").unwrap());
        config.action_mode = mode;
        let e = QuadEnv::new(config).unwrap_err().to_string();
        assert!(e.contains("action_mode") && e.contains(mode.name()), "{e}");
    }
}

#[test]
fn flight_size_guard_names_the_setting() {
    let e = check_flight_size(1e6, 1e-4, None).unwrap_err().to_string();
    assert!(e.contains("`duration`"), "{e}");
    let e = check_flight_size(f64::NAN, 1e-3, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("finite"), "{e}");
    let e = check_flight_size(1e4, 1e-3, Some(1))
        .unwrap_err()
        .to_string();
    assert!(e.contains("`record_every`"), "{e}");
    assert!(check_flight_size(20.0, 1e-3, Some(10)).is_ok());
    let mut job = FlightJob::new(
        paper_sim(BackendKind::Analytic),
        Scenario::preset("hover").unwrap(),
        ControllerSpec::paper(LawKind::Sign),
    );
    assert!(job.check_size().is_ok());
    job.options.duration = Some(1e9);
    assert!(job.check_size().is_err());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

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
