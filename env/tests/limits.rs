//! The limits of docs/LIMITS.md against hostile inputs, generated: every size and rate is
//! bounded with an error naming the argument, every configuration path (builders, JSON) checks
//! the same bounds, and a non-finite reference or measurement ends the episode with
//! `non_finite` instead of reaching the observation.

use std::time::{Duration, Instant};

use proptest::prelude::*;
use quadsmc_env::limits::*;
use quadsmc_env::*;

/// Each generated call must be quick: a bound that lets a call run for seconds is a hang.
fn quick<T>(what: &str, f: impl FnOnce() -> T) -> T {
    let t = Instant::now();
    let out = f();
    assert!(
        t.elapsed() < Duration::from_secs(2),
        "{what} took {:?}",
        t.elapsed()
    );
    out
}

/// Any positive or hostile rate: tiny, huge, NaN, infinite, negative.
fn rate() -> impl Strategy<Value = f64> {
    prop_oneof![
        1e-300f64..1e300,
        0.1f64..1e7,
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(-1.0),
        Just(0.0),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Class 2: the substep count of any pair of rates is bounded or refused, naming a rate.
    #[test]
    fn rates_are_bounded_or_refused(physics_hz in rate(), control_hz in rate()) {
        match control_substeps(physics_hz, control_hz) {
            Ok(k) => {
                prop_assert!((1..=MAX_SUBSTEPS).contains(&k));
                prop_assert!((MIN_PHYSICS_HZ..=MAX_PHYSICS_HZ).contains(&physics_hz));
            }
            Err(e) => {
                let e = e.to_string();
                prop_assert!(e.contains("`physics_hz`") || e.contains("`control_hz`"), "{e}");
            }
        }
    }

    /// Class 2: a configuration restored from JSON is checked like one built by name.
    #[test]
    fn json_configs_are_validated(physics_dt in rate(), substeps in 0usize..1_000_000_000) {
        let mut c = EnvConfig::new(Scenario::preset("hover").unwrap());
        c.sim.physics_dt = physics_dt;
        c.substeps = substeps;
        // NaN and infinities do not survive JSON; their refusal is the parser's.
        let Ok(text) = serde_json::to_string(&c) else { return Ok(()) };
        let Ok(back) = serde_json::from_str::<EnvConfig>(&text) else { return Ok(()) };
        match quick("QuadEnv::new", || QuadEnv::new(back)) {
            Ok(env) => {
                prop_assert!(env.config().substeps <= MAX_SUBSTEPS);
                prop_assert!(env.max_steps() as f64 <= MAX_EPISODE_STEPS);
            }
            Err(e) => {
                let e = e.to_string();
                prop_assert!(
                    ["`physics_dt`", "`substeps`", "`scenario.duration`"].iter().any(|f| e.contains(f)),
                    "{e}"
                );
            }
        }
    }

    /// Classes 4 and 5: any noise power or rotor limit is refused naming it, or every
    /// observation of an episode is finite unless the episode ended with `non_finite`.
    #[test]
    fn noise_and_omega_give_finite_observations_or_errors(
        power in prop_oneof![0.0f64..1.0, 1.0f64..1e300],
        omega in prop_oneof![1.0f64..2000.0, 1e3f64..1e300],
    ) {
        let mut scenario = Scenario::preset("hover").unwrap();
        scenario.noise = Some(NoiseSpec { power, sample_time: 0.01, seed: Some(1) });
        let mut c = EnvConfig::new(scenario);
        c.sim.actuator.omega_max = omega;
        c.episode_seconds = Some(0.2);
        match QuadEnv::new(c) {
            Err(e) => {
                let e = e.to_string();
                prop_assert!(e.contains("`noise.power`") || e.contains("`actuator.omega_max`"), "{e}");
                prop_assert!(power / 0.01 > MAX_NOISE_STD.powi(2) || omega > MAX_OMEGA, "{e}");
            }
            Ok(mut env) => quick("episode", || -> Result<(), TestCaseError> {
                let obs = env.reset(Some(3));
                prop_assert!(obs.iter().all(|v| v.is_finite()));
                let a = env.hover_action();
                loop {
                    let r = env.step(&a).unwrap();
                    prop_assert!(r.obs.iter().all(|v| v.is_finite()));
                    prop_assert!(r.reward.is_finite());
                    if r.terminated || r.truncated {
                        break;
                    }
                }
                Ok(())
            })?,
        }
    }

    /// Class 4: a sine reference of any period is refused naming the period, or samples finite.
    #[test]
    fn sine_references_are_finite_or_refused(
        period in prop_oneof![1e-320f64..1e-3, 1e-3f64..100.0],
        amplitude in -1e6f64..1e6,
    ) {
        let mut s = Scenario::preset("hover").unwrap();
        s.reference.x = Signal::Sine { offset: 0.0, amplitude, period, phase: 0.0 };
        match s.validate() {
            Err(e) => prop_assert!(e.to_string().contains("reference.x.period"), "{e}"),
            Ok(()) => {
                for k in 0..100 {
                    prop_assert!(s.reference.sample(k as f64 * 0.0137).is_finite());
                }
            }
        }
    }

    /// Class 1: a vector env of any size is refused naming `num_envs`, before allocating.
    #[test]
    fn num_envs_is_bounded(n in prop_oneof![Just(0usize), MAX_NUM_ENVS + 1..usize::MAX]) {
        let c = EnvConfig::new(Scenario::preset("hover").unwrap());
        let e = quick("VecEnv::new", || VecEnv::new(c, n, None)).unwrap_err().to_string();
        prop_assert!(e.contains("`num_envs`"), "{e}");
    }

    /// Class 5: a vehicle parameter past its maximum is refused naming it.
    #[test]
    fn params_have_physical_ranges(i in 0usize..15, factor in 1.5f64..1e300) {
        let (name, max) = MAX_PARAMS[i];
        let mut p = QuadParams::default();
        let e = p.set(name, max * factor).unwrap_err().to_string();
        prop_assert!(e.contains(&format!("`params.{name}`")), "{e}");
        prop_assert_eq!(p, QuadParams::default());
    }
}
