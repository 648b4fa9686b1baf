//! The residual action mode: a policy's bounded correction added to a base controller that runs
//! inside the environment at the physics rate. With a zero correction the env flies exactly the
//! base controller's closed-loop flight; a correction reaches the rotors through the same
//! allocation; bad settings are refused naming the field.

use quadsmc_controllers::*;
use quadsmc_env::*;
use rand::{Rng, RngExt};
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn residual_options(controller: &str) -> EnvOptions {
    EnvOptions {
        action_mode: ActionMode::Residual,
        residual: Some(ResidualOptions {
            controller: controller.into(),
            ..ResidualOptions::default()
        }),
        ..EnvOptions::default()
    }
}

/// The runner's flight of `controller` (rotor-tuned gains, rotor actuator, the env's default
/// simulator) on `scenario` with seed `seed`.
fn runner_flight(controller: &str, scenario: &Scenario, seed: u64) -> Flight {
    let sim = SimOptions {
        actuator: ActuatorMode::RotorSpeeds,
        ..SimOptions::default()
    };
    FlyOptions {
        controller: controller.into(),
        gains: Some(GainsChoice::Named("rotors".into())),
        seed,
        sim,
        ..FlyOptions::default()
    }
    .build(scenario.clone())
    .unwrap()
    .fly()
    .unwrap()
}

#[test]
fn zero_correction_flies_the_base_controller_bit_for_bit() {
    for controller in ["ssf-smc", "msmc"] {
        for name in ["hover", "circle_disturbed", "noise", "param_plus"] {
            let mut scenario = Scenario::preset(name).unwrap();
            if name == "circle_disturbed" {
                // Dryden turbulence, seeded by the episode seed: the seed path is checked too.
                scenario.wind = Some(
                    serde_json::from_str(r#"{"model": "dryden", "intensity": "light"}"#).unwrap(),
                );
            }
            let config = residual_options(controller)
                .build(scenario.clone())
                .unwrap();
            let mut env = env_with_inner_loop(config).unwrap();
            env.set_recording(true);
            env.reset(Some(7));
            let mut steps = 0;
            loop {
                let s = env.step(&[0.0; 4]).unwrap();
                steps += 1;
                assert!(!s.terminated, "{controller} on {name}: {:?}", s.info.end);
                if s.truncated {
                    break;
                }
            }
            // The env's episode seed: the first draw of its generator seeded with 7.
            let episode_seed = ChaCha8Rng::seed_from_u64(7).next_u64();
            let flight = runner_flight(controller, &scenario, episode_seed);
            let rec = env.recording().unwrap();
            assert_eq!(
                rec.len(),
                flight.steps,
                "{controller} on {name} ({steps} env steps)"
            );
            for i in 0..4 {
                assert!(
                    rec.rotor_speeds[i] == flight.signals.rotor_speeds[i],
                    "{controller} on {name}: rotor {i} differs"
                );
                assert!(rec.wrench[i] == flight.signals.wrench[i]);
            }
            // x, y, z errors against the reference, true state: the env records them after each
            // physics step, the runner before it.
            for c in 3..6 {
                let n = rec.len();
                assert!(
                    rec.errors[c][..n - 1] == flight.signals.errors[c][1..],
                    "{controller} on {name}: channel {c}"
                );
            }
        }
    }
}

#[test]
fn the_correction_is_bounded_and_reaches_the_rotors_through_the_allocation() {
    let mut opts = residual_options("ssf-smc");
    opts.sim.motor_time_constant = Some(0.0); // motors set at once: the first step shows δU
    let mut start = Scenario::preset("hover").unwrap();
    // At the set-point, in the air: the base asks for about the hover, far from the limits.
    let r0 = start.reference.sample(0.0);
    start.initial_position = r0.position;
    start.initial_yaw = r0.yaw[0];
    let config = opts.build(start).unwrap();
    let scale = ActionScale::new(&config);
    let p = config.sim.nominal;
    let w2 = config.sim.actuator.omega_max.powi(2);
    let beta = config.residual.bound;
    let most = [2.0 * p.b * w2, p.b * w2, p.b * w2, 2.0 * p.d * w2].map(|h| beta * h);
    let at_bound = scale.residual(&[1.0, -1.0, 1.0, -1.0]);
    for (i, want) in [most[0], -most[1], most[2], -most[3]]
        .into_iter()
        .enumerate()
    {
        assert!((at_bound[i] - want).abs() <= 1e-12 * want.abs(), "{i}");
    }

    let first_wrench = |a: [f64; 4]| {
        let mut env = env_with_inner_loop(config.clone()).unwrap();
        env.set_recording(true);
        env.reset(Some(0));
        env.step(&a).unwrap();
        let r = env.recording().unwrap();
        std::array::from_fn::<f64, 4, _>(|i| r.wrench[i][0])
    };
    let base = first_wrench([0.0; 4]);
    for a in [
        [0.5, 0.0, 0.0, 0.0],
        [0.0, 0.3, -0.2, 0.1],
        [-1.0, 0.0, 0.0, 0.0],
    ] {
        let got = first_wrench(a);
        let delta = scale.residual(&a);
        for i in 0..4 {
            let want = base[i] + delta[i];
            assert!(
                (got[i] - want).abs() <= 1e-9 * (1.0 + want.abs()),
                "component {i} of {a:?}: {} vs {want}",
                got[i]
            );
        }
    }
    // Actions outside [-1, 1] are clipped: the same flight as at the bound.
    assert_eq!(
        first_wrench([7.0, 0.0, 0.0, 0.0]),
        first_wrench([1.0, 0.0, 0.0, 0.0])
    );
    // A correction the rotors cannot give is cut down by the allocation, never beyond ω_max.
    let mut env = env_with_inner_loop(config.clone()).unwrap();
    env.set_recording(true);
    env.reset(Some(0));
    for _ in 0..20 {
        if env.step(&[1.0, 1.0, 1.0, 1.0]).unwrap().terminated {
            break;
        }
    }
    let r = env.recording().unwrap();
    let omega_max = config.sim.actuator.omega_max;
    assert!(r
        .rotor_speeds
        .iter()
        .flatten()
        .all(|w| (0.0..=omega_max).contains(w)));
}

#[test]
fn residual_settings_are_refused_naming_the_field() {
    let hover = || Scenario::preset("hover").unwrap();
    let build = |o: EnvOptions| o.build(hover());
    // Residual settings with another action mode.
    let mut o = residual_options("msmc");
    o.action_mode = ActionMode::Wrench;
    let e = build(o).unwrap_err().to_string();
    assert!(e.contains("`residual`") && e.contains("wrench"), "{e}");
    for bound in [0.0, -0.1, 1.5, f64::NAN, f64::INFINITY] {
        let mut o = residual_options("msmc");
        o.residual.as_mut().unwrap().bound = bound;
        let e = build(o).unwrap_err().to_string();
        assert!(e.contains("residual.bound"), "{bound}: {e}");
    }
    // Names the controllers crate resolves.
    let config = residual_options("lqr").build(hover()).unwrap();
    let e = env_with_inner_loop(config).unwrap_err().to_string();
    assert!(
        e.contains("residual.controller") && e.contains("lqr"),
        "{e}"
    );
    let mut o = residual_options("msmc");
    o.residual.as_mut().unwrap().gains = "tuned_by_hand".into();
    let e = env_with_inner_loop(o.build(hover()).unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("residual.gains"), "{e}");
    // Unknown fields of the residual section.
    let r: Result<EnvOptions, _> =
        serde_json::from_str(r#"{"action_mode": "residual", "residual": {"base": "msmc"}}"#);
    assert!(r.unwrap_err().to_string().contains("base"));
}

#[test]
fn the_vector_env_flies_the_residual_mode_as_the_single_env() {
    let config = residual_options("ssf-smc")
        .build(Scenario::preset("circle_disturbed").unwrap())
        .unwrap();
    let mut venv = vec_env_with_inner_loop(config.clone(), 3).unwrap();
    venv.reset(Some(11));
    let mut singles: Vec<QuadEnv> = (0..3)
        .map(|i| {
            let mut e = env_with_inner_loop(config.clone()).unwrap();
            e.reset(Some(11 + i));
            e
        })
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..150 {
        let acts: Vec<f32> = (0..12).map(|_| rng.random_range(-0.3f32..0.3)).collect();
        venv.step(&acts).unwrap();
        for (i, env) in singles.iter_mut().enumerate() {
            let a: Vec<f64> = acts[4 * i..4 * i + 4].iter().map(|&x| x as f64).collect();
            let s = env.step(&a).unwrap();
            assert!(!s.terminated, "env {i}");
            assert_eq!(venv.envs()[i].last_obs(), env.last_obs(), "env {i}");
        }
    }
}
