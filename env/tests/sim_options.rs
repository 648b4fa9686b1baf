//! `SimOptions` and `control_substeps`: the simulator settings the front ends build by name.

use std::collections::BTreeMap;

use quadsmc_env::*;

#[test]
fn default_options_build_the_default_simulator() {
    assert_eq!(SimOptions::default().build().unwrap(), SimConfig::default());
}

#[test]
fn options_set_every_field() {
    let o = SimOptions {
        backend: BackendKind::Analytic,
        physics_hz: 500.0,
        actuator: ActuatorMode::RotorSpeeds,
        vehicle: None,
        omega_max: Some(600.0),
        motor_time_constant: Some(0.02),
        params: BTreeMap::from([("m".to_string(), 0.7)]),
        ground: false,
        aero: quadsmc_env::AeroOptions::of(quadsmc_env::AeroModel::Full),
    };
    let sim = o.build().unwrap();
    assert_eq!(sim.physics_dt, 1.0 / 500.0);
    assert_eq!(sim.plant.backend, BackendKind::Analytic);
    assert!(!sim.plant.ground);
    assert_eq!(sim.actuator.mode, ActuatorMode::RotorSpeeds);
    assert_eq!(sim.actuator.omega_max, 600.0);
    assert_eq!(sim.actuator.motor_time_constant, Some(0.02));
    assert_eq!(sim.nominal.m, 0.7);
    let back: SimOptions = serde_json::from_str(&serde_json::to_string(&o).unwrap()).unwrap();
    assert_eq!(back, o);
}

#[test]
fn bad_options_name_the_field() {
    let bad = |o: SimOptions, needle: &str| {
        let e = o.build().unwrap_err().to_string();
        assert!(e.contains(needle), "{needle}: {e}");
    };
    bad(
        SimOptions {
            physics_hz: f64::NAN,
            ..SimOptions::default()
        },
        "physics_hz",
    );
    bad(
        SimOptions {
            omega_max: Some(0.0),
            ..SimOptions::default()
        },
        "omega_max",
    );
    bad(
        SimOptions {
            params: BTreeMap::from([("mass".to_string(), 1.0)]),
            ..SimOptions::default()
        },
        "mass",
    );
    assert!(serde_json::from_str::<SimOptions>(r#"{"physics": 1000}"#).is_err());
}

#[test]
fn control_substeps_need_a_whole_ratio() {
    assert_eq!(control_substeps(1000.0, 100.0).unwrap(), 10);
    assert_eq!(control_substeps(1000.0, 1000.0).unwrap(), 1);
    for (p, c, needle) in [
        (1000.0, 300.0, "whole multiple"),
        (100.0, 1000.0, "whole multiple"),
        (1000.0, 0.0, "control_hz"),
        (-1.0, 100.0, "physics_hz"),
    ] {
        let e = control_substeps(p, c).unwrap_err().to_string();
        assert!(e.contains(needle), "{p} {c}: {e}");
    }
    let config = EnvConfig::new(Scenario::preset("hover").unwrap())
        .with_rates(500.0, 50.0)
        .unwrap();
    assert_eq!(config.substeps, 10);
}

#[test]
fn user_facing_names_are_the_arguments() {
    let e = SimOptions {
        omega_max: Some(1e300),
        ..SimOptions::default()
    }
    .build()
    .unwrap_err()
    .to_string();
    assert!(e.contains("`omega_max`"), "{e}");
    let e = SimOptions {
        physics_hz: 1e30,
        ..SimOptions::default()
    }
    .build()
    .unwrap_err()
    .to_string();
    assert!(e.contains("`physics_hz`"), "{e}");
}
