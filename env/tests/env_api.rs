//! The environment API: determinism, vector env equivalence, episode ends (and the rounding of
//! their length), cancellation, bad input.

use proptest::prelude::*;
use quadsmc_env::*;

fn config(name: &str) -> EnvConfig {
    EnvConfig::new(Scenario::preset(name).unwrap())
}

/// A fixed pseudo-random action sequence around hover (no RNG crate needed).
fn action(k: u64, env: usize, hover: f64) -> [f64; 4] {
    std::array::from_fn(|i| {
        let x = ((k * 7919 + env as u64 * 104_729 + i as u64 * 31) % 1000) as f64 / 1000.0;
        hover + 0.1 * (x - 0.5)
    })
}

fn rollout(cfg: &EnvConfig, seed: u64, steps: u64) -> Vec<(Vec<f32>, f64, bool, bool)> {
    let mut env = QuadEnv::new(cfg.clone()).unwrap();
    let mut out = vec![(env.reset(Some(seed)).to_vec(), 0.0, false, false)];
    let hover = env.hover_action()[0];
    for k in 0..steps {
        let r = env.step(&action(k, 0, hover)).unwrap();
        out.push((r.obs.to_vec(), r.reward, r.terminated, r.truncated));
        if r.terminated || r.truncated {
            out.push((env.reset(None).to_vec(), 0.0, false, false));
        }
    }
    out
}

#[test]
fn same_seed_same_bits() {
    let mut cfg = config("noise");
    cfg.randomize = 0.2;
    cfg.episode_seconds = Some(0.7);
    for backend in [BackendKind::Rapier, BackendKind::Analytic] {
        cfg.sim.plant.backend = backend;
        let a = rollout(&cfg, 5, 200);
        let b = rollout(&cfg, 5, 200);
        assert!(a == b, "{backend:?}: two runs with one seed differ");
        let c = rollout(&cfg, 6, 200);
        assert!(a != c, "{backend:?}: another seed changes nothing");
    }
}

#[test]
fn vector_env_row_i_is_the_single_env_seeded_s_plus_i() {
    let mut cfg = config("noise");
    cfg.randomize = 0.1;
    cfg.episode_seconds = Some(0.35); // several auto-resets in 100 steps
    let n = 3;
    let seed = 40;
    let mut venv = VecEnv::new(cfg.clone(), n, None).unwrap();
    let mut singles: Vec<QuadEnv> = (0..n).map(|_| QuadEnv::new(cfg.clone()).unwrap()).collect();
    let first = venv.reset(Some(seed)).to_vec();
    for (i, env) in singles.iter_mut().enumerate() {
        assert_eq!(
            &first[i * OBS_DIM..(i + 1) * OBS_DIM],
            &env.reset(Some(seed + i as u64))[..]
        );
    }
    let hover = singles[0].hover_action()[0];
    let mut ends = 0;
    for k in 0..100 {
        let actions: Vec<f32> = (0..n)
            .flat_map(|i| action(k, i, hover).map(|a| a as f32))
            .collect();
        venv.step(&actions).unwrap();
        for (i, env) in singles.iter_mut().enumerate() {
            let a: Vec<f64> = actions[i * 4..i * 4 + 4]
                .iter()
                .map(|&x| x as f64)
                .collect();
            let r = env.step(&a).unwrap();
            let row = i * OBS_DIM..(i + 1) * OBS_DIM;
            assert_eq!(
                venv.rewards()[i],
                r.reward as f32,
                "reward env {i} step {k}"
            );
            assert_eq!(venv.terminated()[i], r.terminated);
            assert_eq!(venv.truncated()[i], r.truncated);
            assert_eq!(venv.infos()[i], r.info);
            if r.terminated || r.truncated {
                ends += 1;
                assert_eq!(
                    &venv.final_obs()[row.clone()],
                    &r.obs[..],
                    "final_obs env {i} step {k}"
                );
                assert_eq!(
                    &venv.obs()[row],
                    &env.reset(None)[..],
                    "auto-reset obs env {i}"
                );
            } else {
                assert_eq!(&venv.obs()[row], &r.obs[..], "obs env {i} step {k}");
            }
        }
    }
    assert!(ends >= 2 * n, "expected auto-resets, saw {ends}");
}

#[test]
fn hover_action_hovers() {
    let mut cfg = config("hover");
    cfg.scenario.initial_position = [0.0, 0.0, 1.0];
    for mode in [
        ActionMode::RotorSpeeds,
        ActionMode::Wrench,
        ActionMode::ThrustMoments,
    ] {
        cfg.action_mode = mode;
        let mut env = QuadEnv::new(cfg.clone()).unwrap();
        env.reset(Some(0));
        let a = env.hover_action();
        for _ in 0..100 {
            let r = env.step(&a).unwrap();
            assert!(!r.terminated);
        }
        let z = env.simulator().truth().position[2];
        assert!((z - 1.0).abs() < 1e-6, "{mode:?}: z = {z}");
    }
}

#[test]
fn episodes_end_with_a_reason() {
    // Free fall from 5 m: ~9.9 m/s at the ground.
    let mut cfg = config("hover");
    cfg.scenario.initial_position = [0.0, 0.0, 5.0];
    let mut env = QuadEnv::new(cfg.clone()).unwrap();
    env.reset(Some(0));
    let end = (0..500).find_map(|_| env.step(&[-1.0; 4]).unwrap().info.end);
    assert_eq!(end, Some(EndReason::GroundImpact));
    let err = env.step(&[0.0; 4]).unwrap_err();
    assert!(matches!(err, StepError::EpisodeOver { .. }), "{err}");
    assert!(err.to_string().contains("ground_impact"));

    // Full roll moment: flips.
    cfg.action_mode = ActionMode::Wrench;
    let mut env = QuadEnv::new(cfg.clone()).unwrap();
    env.reset(Some(0));
    let hover = env.hover_action()[0];
    let end = (0..500).find_map(|_| env.step(&[hover, 1.0, 0.0, 0.0]).unwrap().info.end);
    assert_eq!(end, Some(EndReason::Tilt));

    // Full thrust: leaves the box through the ceiling.
    let mut env = QuadEnv::new(cfg.clone()).unwrap();
    env.reset(Some(0));
    let end = (0..1000).find_map(|_| env.step(&[1.0, 0.0, 0.0, 0.0]).unwrap().info.end);
    assert_eq!(end, Some(EndReason::OutOfBounds));

    // The time limit truncates, and the next episode is clean.
    cfg.episode_seconds = Some(0.5);
    let mut env = QuadEnv::new(cfg).unwrap();
    env.reset(Some(0));
    let hover = env.hover_action();
    let last = (0..50).map(|_| env.step(&hover).unwrap()).last().unwrap();
    assert!(last.truncated && !last.terminated);
    assert_eq!(last.info.end, Some(EndReason::TimeLimit));
    assert_eq!(last.info.stats.steps, 50);
    assert!((last.info.stats.seconds - 0.5).abs() < 1e-12);
    env.reset(None);
    assert!(env.step(&hover).is_ok());
}

#[test]
fn bad_actions_and_order_are_errors() {
    let mut env = QuadEnv::new(config("hover")).unwrap();
    assert_eq!(env.step(&[0.0; 4]).unwrap_err(), StepError::NotReset);
    env.reset(Some(1));
    assert_eq!(
        env.step(&[0.0; 3]).unwrap_err(),
        StepError::ActionShape {
            expected: 4,
            got: 3
        }
    );
    let e = env.step(&[0.0, f64::NAN, 0.0, 0.0]).unwrap_err();
    assert!(
        matches!(e, StepError::NonFiniteAction { index: 1, .. }),
        "{e}"
    );
    let mut venv = VecEnv::new(config("hover"), 2, None).unwrap();
    assert_eq!(venv.step(&[0.0; 8]).unwrap_err(), StepError::NotReset);
    venv.reset(Some(0));
    assert!(matches!(
        venv.step(&[0.0; 7]).unwrap_err(),
        StepError::ActionShape {
            expected: 8,
            got: 7
        }
    ));
    let mut a = [0.0f32; 8];
    a[5] = f32::INFINITY;
    assert!(matches!(
        venv.step(&a).unwrap_err(),
        StepError::NonFiniteAction { index: 5, .. }
    ));
}

#[test]
fn bad_configs_name_the_field() {
    type Mutation = Box<dyn Fn(&mut EnvConfig)>;
    let cases: Vec<(Mutation, &str)> = vec![
        (Box::new(|c| c.sim.physics_dt = 0.0), "physics_dt"),
        (Box::new(|c| c.sim.physics_dt = f64::NAN), "physics_dt"),
        (Box::new(|c| c.sim.nominal.m = -1.0), "params.m"),
        (Box::new(|c| c.substeps = 0), "substeps"),
        (Box::new(|c| c.scenario.duration = -2.0), "duration"),
        (
            Box::new(|c| {
                c.scenario
                    .params
                    .overrides
                    .insert("mass".into(), 1.0)
                    .map(|_| ())
                    .unwrap_or(())
            }),
            "mass",
        ),
        (
            Box::new(|c| c.scenario.reference.z = Signal::PiecewiseLinear { points: vec![] }),
            "reference.z.points",
        ),
        (Box::new(|c| c.randomize = 1.5), "randomize"),
        (Box::new(|c| c.sim.actuator.omega_max = -5.0), "omega_max"),
        // Valid alone, but randomisation could draw a mass past its maximum
        // (`limits::MAX_PARAMS`, 10⁴ kg; before the limits: an infinite one): refused up front.
        (
            Box::new(|c| {
                c.sim.nominal.m = 9e3;
                c.randomize = 0.5;
            }),
            "randomize",
        ),
        // A hold shorter than a physics step never shows and would draw without end.
        (
            Box::new(|c| {
                c.scenario.noise = Some(NoiseSpec {
                    power: 0.01,
                    sample_time: 1e-12,
                    seed: None,
                })
            }),
            "noise.sample_time",
        ),
    ];
    for (mutate, field) in cases {
        let mut c = config("hover");
        mutate(&mut c);
        let e = QuadEnv::new(c).unwrap_err().to_string();
        assert!(e.contains(field), "`{e}` should name {field}");
    }
    assert!("attitude".parse::<ActionMode>().is_ok());
    let e = "atitude".parse::<ActionMode>().unwrap_err().to_string();
    assert!(e.contains("atitude") && e.contains("rotor_speeds"), "{e}");
    let mut c = config("hover");
    c.action_mode = ActionMode::Attitude;
    assert!(QuadEnv::new(c)
        .unwrap_err()
        .to_string()
        .contains("attitude loop"));
    assert!(EnvConfig::new(Scenario::preset("hover").unwrap())
        .with_rates(1000.0, 300.0)
        .is_err());
    assert_eq!(
        EnvConfig::new(Scenario::preset("hover").unwrap())
            .with_rates(1000.0, 250.0)
            .unwrap()
            .substeps,
        4
    );
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1e3..1e3f64,
        Just(0.0),
        Just(-0.0),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(1e300),
        Just(-1e-300),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    /// Random configurations and actions: an error or a run, never a panic, never a NaN out.
    #[test]
    fn random_configs_never_panic(
        dt in any_f64(), m in any_f64(), iz in any_f64(), substeps in 0usize..4,
        ep in any_f64(), omega in any_f64(), rnd in any_f64(),
        actions in proptest::collection::vec(any_f64(), 0..12),
        backend in prop_oneof![Just(BackendKind::Rapier), Just(BackendKind::Analytic)],
    ) {
        let mut c = config("circle_disturbed");
        c.sim.physics_dt = dt.abs().min(0.05);
        c.sim.nominal.m = m;
        c.sim.nominal.iz = iz;
        c.substeps = substeps;
        c.episode_seconds = Some(ep);
        c.sim.actuator.omega_max = omega;
        c.randomize = rnd;
        c.sim.plant.backend = backend;
        if let Ok(mut env) = QuadEnv::new(c) {
            env.reset(Some(0));
            for chunk in actions.chunks(4) {
                match env.step(chunk) {
                    Ok(r) => {
                        prop_assert!(r.obs.iter().all(|x| x.is_finite()));
                        prop_assert!(r.reward.is_finite());
                        if r.terminated || r.truncated { env.reset(None); }
                    }
                    Err(e) => prop_assert!(!e.to_string().is_empty()),
                }
            }
        }
    }
}

#[test]
fn observation_saturates_instead_of_overflowing() {
    let m = Measurement {
        velocity: [1e300, -1e300, 0.0],
        ..Default::default()
    };
    let o = observation(&m, &RefPoint::default());
    assert!(o.iter().all(|x| x.is_finite()));
    assert_eq!(o[3], f32::MAX);
    assert_eq!(o[4], -f32::MAX);
}

#[test]
fn action_scale_round_trips() {
    let mixer = RotorMixer::new(&QuadParams::default());
    for mode in [
        ActionMode::RotorSpeeds,
        ActionMode::Wrench,
        ActionMode::ThrustMoments,
        ActionMode::Attitude,
    ] {
        let mut cfg = config("hover");
        cfg.action_mode = mode;
        let scale = ActionScale::new(&cfg);
        let a = [0.3, -0.2, 0.1, 0.05];
        let sp = scale.attitude_setpoint(&a, 1.5);
        let back = scale.action(scale.command(&a), sp, 1.5, &mixer);
        for i in 0..4 {
            assert!((back[i] - a[i]).abs() < 1e-12, "{mode:?} {i}: {back:?}");
        }
    }
}

#[test]
fn observation_inverts_to_the_errors_a_controller_needs() {
    let mut env = QuadEnv::new(config("circle_disturbed")).unwrap();
    env.reset(Some(0));
    let hover = env.hover_action();
    for _ in 0..30 {
        env.step(&[hover[0] + 0.01, hover[1] - 0.01, hover[2], hover[3] + 0.005])
            .unwrap();
    }
    let truth = env.simulator().truth();
    let r = env.simulator().reference();
    let obs = env.last_obs().base().map(|x| x as f64);
    let (m, back) = measurement_from_observation(&obs, truth.time);
    for i in 0..3 {
        assert!((m.position[i] - (truth.position[i] - r.position[i])).abs() < 1e-6);
        assert!((m.euler[i] - truth.euler[i]).abs() < 1e-5 || i == 2);
        assert!((back.acceleration[i] - r.acceleration[i]).abs() < 1e-5);
    }
    let yaw_err = m.euler[2] - back.yaw[0];
    assert!((yaw_err - (truth.euler[2] - r.yaw[0])).abs() < 1e-5);
}

#[test]
fn thrust_moments_asks_the_clamped_rotors_for_the_wrench() {
    // The same normalised wrench: ideal in `wrench` mode, through the mixer and the rotor
    // limit in `thrust_moments` (full thrust with a full yaw moment is beyond the rotors).
    let a = [1.0, 0.0, 0.0, 1.0];
    let applied = |mode| {
        let mut cfg = config("hover");
        cfg.action_mode = mode;
        let mut env = QuadEnv::new(cfg).unwrap();
        env.reset(Some(0));
        env.step(&a).unwrap();
        *env.simulator().actuator().output()
    };
    let ideal = applied(ActionMode::Wrench);
    let rotors = applied(ActionMode::ThrustMoments);
    let wmax = config("hover").sim.actuator.omega_max;
    assert!(
        rotors.rotor_speeds.iter().all(|w| (0.0..=wmax).contains(w)),
        "{rotors:?}"
    );
    assert!(
        ideal.wrench[3] > rotors.wrench[3],
        "{ideal:?} vs {rotors:?}"
    );
    let mixer = RotorMixer::new(&QuadParams::default());
    let realised = mixer.wrench(rotors.rotor_speeds);
    for i in 0..4 {
        assert!(
            (realised[i] - rotors.wrench[i]).abs() < 1e-9,
            "{i}: {realised:?}"
        );
    }
}

#[test]
fn a_cancelled_vector_step_stops_and_needs_a_reset() {
    let c = EnvConfig::new(Scenario::preset("hover").unwrap());
    let mut venv = VecEnv::new(c, 4, None).unwrap();
    venv.reset(Some(0));
    let scope = CancelScope::new();
    scope.cancel();
    let a = vec![0.0f32; 16];
    assert_eq!(
        venv.step_cancellable(&a, scope.token()),
        Err(StepError::Interrupted)
    );
    assert_eq!(venv.step(&a), Err(StepError::NotReset));
}

#[test]
fn rounded_episodes_say_so() {
    let mut c = EnvConfig::new(Scenario::preset("hover").unwrap());
    c.episode_seconds = Some(1.004);
    assert_eq!(c.max_steps(), 100);
    let d = c.episode_rounding().unwrap();
    assert!((d + 0.004).abs() < 1e-9, "{d}");
    c.episode_seconds = Some(1.0);
    assert_eq!(c.episode_rounding(), None);
}

#[test]
fn a_random_task_wider_than_the_observation_holds_is_refused_naming_it() {
    for (name, set) in [
        (
            "task.start",
            RandomTask {
                start: 1e300,
                ..RandomTask::default()
            },
        ),
        (
            "task.setpoint_yaw",
            RandomTask {
                setpoint_yaw: 1e4,
                ..RandomTask::default()
            },
        ),
    ] {
        let mut c = EnvConfig::new(Scenario::preset("hover").unwrap());
        c.task = set;
        let e = QuadEnv::new(c).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains("<= 1e3"), "{e}");
    }
}
