//! Vehicles: the closed forms of each preset's rotors, the paper preset's flights unchanged, the
//! per-vehicle `rotors` gains flying their vehicle, and bad vehicle files refused by name.

mod common;

use common::final_position_error;
use quadsmc_controllers::*;
use quadsmc_env::*;

fn vehicle_sim(name: &str, actuator: ActuatorMode) -> SimConfig {
    SimOptions {
        vehicle: Some(VehicleChoice::Named(name.to_string())),
        actuator,
        ground: false,
        ..SimOptions::default()
    }
    .build()
    .unwrap()
}

#[test]
fn hover_rotor_speed_of_each_preset_is_sqrt_mg_over_sum_kf() {
    for name in Vehicle::PRESETS {
        let v = Vehicle::load(name).unwrap();
        let p = &v.params;
        let sum_kf: f64 = p.rotors.rotors.iter().map(|r| r.thrust_scale * p.b).sum();
        let expect = (p.m * p.g / sum_kf).sqrt();
        for w in v.mixer().hover_speeds(p.m * p.g) {
            assert!(
                (w - expect).abs() < 1e-9 * expect,
                "{name}: {w} vs {expect}"
            );
        }
        // And the hover's wrench is pure thrust.
        let u = v.mixer().wrench(v.mixer().hover_speeds(p.m * p.g));
        assert!((u[0] - p.m * p.g).abs() < 1e-9 * u[0], "{name}: {u:?}");
        for (i, ui) in u.iter().enumerate().skip(1) {
            assert!(ui.abs() < 1e-9 * u[0], "{name}: U{} = {ui}", i + 1);
        }
    }
}

/// Roll, pitch and yaw torques of a chosen rotor pattern, from the positions and spins by hand:
/// `τx = Σ y_i b ω_i²`, `τy = −Σ x_i b ω_i²`, `τz = Σ s_i d ω_i²`; the plant applies `l U2`,
/// `l U3`, `U4`.
#[test]
fn torques_of_the_x_and_plus_layouts_for_a_rotor_pattern() {
    let w = [1200.0, 1000.0, 900.0, 1100.0];
    let s = w.map(|x: f64| x * x);
    // The crazyflie: X frame, arm l, every lever l/√2.
    let cf = Vehicle::load("crazyflie").unwrap();
    let (b, d, l) = (cf.params.b, cf.params.d, cf.params.l);
    let u = cf.mixer().wrench(w);
    let h = l / 2f64.sqrt();
    // Rotor 1 front-right (+h, −h), 2 back-right (−h, −h), 3 back-left (−h, +h), 4 front-left.
    let tau_x = b * h * (-s[0] - s[1] + s[2] + s[3]);
    let tau_y = -b * h * (s[0] - s[1] - s[2] + s[3]);
    let tau_z = d * (s[0] - s[1] + s[2] - s[3]);
    assert!(
        (l * u[1] - tau_x).abs() < 1e-12 * tau_x.abs().max(1e-9),
        "{u:?}"
    );
    assert!(
        (l * u[2] - tau_y).abs() < 1e-12 * tau_y.abs().max(1e-9),
        "{u:?}"
    );
    assert!((u[3] - tau_z).abs() < 1e-15, "{u:?}");
    assert!((u[0] - b * s.iter().sum::<f64>()).abs() < 1e-12);
    // The paper's + frame: arms on the axes with the whole lever l (eq 24).
    let p = QuadParams::default();
    let u = RotorMixer::new(&p).wrench(w);
    assert_eq!([u[1], u[2]], [p.b * (s[3] - s[1]), p.b * (s[2] - s[0])]);
    assert_eq!(u[3], p.d * (s[0] - s[1] + s[2] - s[3]));
    // The Iris: its own hub positions (m) and spins, front-right counter-clockwise.
    let iris = Vehicle::load("iris").unwrap();
    let (b, d, l) = (iris.params.b, iris.params.d, iris.params.l);
    let hubs = [[0.13, -0.22], [-0.13, -0.20], [-0.13, 0.20], [0.13, 0.22]];
    let spin = [-1.0, 1.0, -1.0, 1.0];
    let u = iris.mixer().wrench(w);
    let tau_x: f64 = (0..4).map(|i| hubs[i][1] * b * s[i]).sum();
    let tau_y: f64 = (0..4).map(|i| -hubs[i][0] * b * s[i]).sum();
    let tau_z: f64 = (0..4).map(|i| spin[i] * d * s[i]).sum();
    assert!(
        (l * u[1] - tau_x).abs() < 1e-12 * tau_x.abs(),
        "{} vs {tau_x}",
        l * u[1]
    );
    assert!(
        (l * u[2] - tau_y).abs() < 1e-12 * tau_y.abs(),
        "{} vs {tau_y}",
        l * u[2]
    );
    assert!(
        (u[3] - tau_z).abs() < 1e-12 * tau_z.abs(),
        "{} vs {tau_z}",
        u[3]
    );
}

#[test]
fn allocation_inverts_the_mixer_where_no_rotor_clamps() {
    for name in Vehicle::PRESETS {
        let v = Vehicle::load(name).unwrap();
        let m = v.mixer();
        let p = &v.params;
        let hover = m.hover_speeds(p.m * p.g)[0];
        // Small moments about hover: every rotor within its range.
        let u = [
            1.1 * p.m * p.g,
            0.02 * p.m * p.g,
            -0.015 * p.m * p.g,
            0.001 * p.m * p.g * p.l,
        ];
        for w in [
            m.prioritised_speeds(u, v.motor.omega_min, v.motor.omega_max),
            m.rotor_speeds(u, v.motor.omega_max),
        ] {
            assert!(
                w.iter().all(|x| *x > 0.5 * hover && *x < v.motor.omega_max),
                "{name}: {w:?}"
            );
            let back = m.wrench(w);
            for i in 0..4 {
                assert!(
                    (back[i] - u[i]).abs() < 1e-9 * u[0],
                    "{name}: U{} {} vs {}",
                    i + 1,
                    back[i],
                    u[i]
                );
            }
        }
    }
}

/// The paper preset is the default vehicle: the same configuration, and the same flight bit for
/// bit, whether it is named or not.
#[test]
fn paper_preset_flies_todays_flights_bit_for_bit() {
    let default = SimOptions {
        actuator: ActuatorMode::RotorSpeeds,
        ..SimOptions::default()
    }
    .build()
    .unwrap();
    let named = SimOptions {
        actuator: ActuatorMode::RotorSpeeds,
        vehicle: Some(VehicleChoice::Named("paper".into())),
        ..SimOptions::default()
    }
    .build()
    .unwrap();
    assert_eq!(default, named);
    let mut legacy = SimConfig::default();
    legacy.actuator.mode = ActuatorMode::RotorSpeeds;
    assert_eq!(default, legacy);
    for sim in [default, named] {
        let job = FlightJob::new(
            sim,
            Scenario::preset("circle_disturbed").unwrap(),
            ControllerSpec::rotors(LawKind::ModifiedExponential),
        );
        let f = job.fly().unwrap();
        let again = FlightJob::new(
            legacy,
            Scenario::preset("circle_disturbed").unwrap(),
            ControllerSpec::rotors(LawKind::ModifiedExponential),
        )
        .fly()
        .unwrap();
        assert_eq!(f.signals.errors, again.signals.errors);
        assert_eq!(f.signals.rotor_speeds, again.signals.rotor_speeds);
    }
}

/// Each shipped per-vehicle SMC preset flies hover and the disturbed circle to the end on its
/// vehicle's rotors (limits, lag and full aerodynamics), on the rapier plant.
#[test]
fn vehicle_rotor_presets_fly_hover_and_the_disturbed_circle() {
    let mut jobs = Vec::new();
    for vehicle in [VehicleKind::Crazyflie, VehicleKind::Iris] {
        let sim = vehicle_sim(vehicle.name(), ActuatorMode::RotorSpeeds);
        assert_eq!(sim.vehicle, vehicle);
        for law in LawKind::ALL {
            let spec = ControllerSpec::rotors_for(vehicle, law).unwrap();
            for scenario in ["hover", "circle_disturbed"] {
                let mut job =
                    FlightJob::new(sim, Scenario::preset(scenario).unwrap(), spec.clone());
                job.options.stop = StopConditions::divergence();
                jobs.push((vehicle, spec.name(), scenario, job));
            }
        }
    }
    let only: Vec<FlightJob> = jobs.iter().map(|j| j.3.clone()).collect();
    for (flight, (vehicle, name, scenario, _)) in fly_batch(&only).into_iter().zip(&jobs) {
        let f = flight.unwrap();
        let e = final_position_error(&f);
        eprintln!(
            "{vehicle:?} {name} {scenario}: {:?}, final |e_pos| {e:.4} m",
            f.stop
        );
        assert!(
            f.completed(),
            "{vehicle:?} {name} on {scenario}: {:?}",
            f.stop
        );
        // Hover ends on its set-point; the circle's final point is where the reference lands.
        assert!(
            e < 0.6,
            "{vehicle:?} {name} on {scenario}: {e} m off at the end"
        );
    }
}

#[test]
fn gains_rotors_resolve_for_the_vehicle_flown() {
    let cf = vehicle_sim("crazyflie", ActuatorMode::RotorSpeeds);
    let spec = GainsChoice::Named("rotors".into())
        .apply(
            ControllerSpec::by_name("msmc").unwrap(),
            &cf.nominal,
            cf.vehicle,
        )
        .unwrap();
    assert_eq!(
        spec,
        ControllerSpec::rotors_for(VehicleKind::Crazyflie, LawKind::ModifiedExponential).unwrap()
    );
    assert_ne!(spec, ControllerSpec::rotors(LawKind::ModifiedExponential));
    let e = SmcGains::rotors_for(VehicleKind::Custom, LawKind::Sign)
        .unwrap_err()
        .to_string();
    assert!(e.contains("custom") && e.contains("crazyflie"), "{e}");
}

fn spec_with(edit: impl FnOnce(&mut VehicleSpec)) -> Result<Vehicle, ConfigError> {
    let text = include_str!("../env/vehicles/crazyflie.toml");
    let mut spec = VehicleSpec::parse(text, true).unwrap();
    edit(&mut spec);
    spec.build()
}

fn rotors_of(positions: [[f64; 2]; 4], spins: [Spin; 4]) -> Vec<quadsmc_env::vehicle::RotorSpec> {
    (0..4)
        .map(|i| quadsmc_env::vehicle::RotorSpec {
            position: positions[i],
            spin: spins[i],
            thrust_coefficient: None,
            torque_coefficient: None,
        })
        .collect()
}

#[test]
fn bad_vehicle_files_are_refused_naming_the_field() {
    let err = |r: Result<Vehicle, ConfigError>| r.unwrap_err().to_string();
    let e = err(spec_with(|s| s.mass = -1.0));
    assert!(e.contains("vehicle.mass"), "{e}");
    let e = err(spec_with(|s| s.inertia[2] = f64::NAN));
    assert!(e.contains("vehicle.inertia[2]"), "{e}");
    let e = err(spec_with(|s| s.motor.omega_max = 500.0));
    assert!(
        e.contains("vehicle.motor.omega_max") && e.contains("hover"),
        "{e}"
    );
    let e = err(spec_with(|s| s.motor.omega_min = 3000.0));
    assert!(e.contains("vehicle.motor.omega_min"), "{e}");
    let e = err(spec_with(|s| s.aero.rotor_radius = -0.1));
    assert!(e.contains("vehicle.aero.rotor_radius"), "{e}");
    // Rotors all on one side of the centre of mass: the hover would need a rotor to push down.
    let one_side = rotors_of(
        [[0.1, -0.05], [0.05, -0.05], [0.05, 0.05], [0.1, 0.05]],
        [Spin::Cw, Spin::Ccw, Spin::Cw, Spin::Ccw],
    );
    let e = err(spec_with(|s| {
        s.frame = None;
        s.arm = None;
        s.rotors = Some(one_side);
    }));
    assert!(e.contains("vehicle.rotors"), "{e}");
    // All turning the same way: no yaw moment, a singular allocation.
    let same_spin = rotors_of(
        [[0.03, -0.03], [-0.03, -0.03], [-0.03, 0.03], [0.03, 0.03]],
        [Spin::Cw; 4],
    );
    let e = err(spec_with(|s| {
        s.frame = None;
        s.arm = None;
        s.rotors = Some(same_spin);
    }));
    assert!(
        e.contains("vehicle.rotors") && e.contains("singular"),
        "{e}"
    );
    let e = err(spec_with(|s| {
        s.rotors = Some(rotors_of([[0.03, 0.0]; 4], [Spin::Cw; 4]));
    }));
    assert!(e.contains("not both"), "{e}");
    let e = err(spec_with(|s| s.frame = Some("h".into())));
    assert!(e.contains("vehicle.frame") && e.contains("plus"), "{e}");
    // A file that is not a vehicle, and one with an unknown field.
    let dir = std::env::temp_dir().join(format!("quadsmc-vehicles-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("typo.toml");
    std::fs::write(
        &path,
        include_str!("../env/vehicles/crazyflie.toml").replace("mass =", "mas ="),
    )
    .unwrap();
    let e = Vehicle::load(path.to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("typo.toml") && e.contains("mas"), "{e}");
    let e = Vehicle::load("zeppelin").unwrap_err().to_string();
    assert!(e.contains("zeppelin") && e.contains("iris"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_vehicle_file_flies_like_its_preset() {
    let dir = std::env::temp_dir().join(format!("quadsmc-vehicle-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("my_iris.toml");
    std::fs::write(&path, include_str!("../env/vehicles/iris.toml")).unwrap();
    let file = Vehicle::load(path.to_str().unwrap()).unwrap();
    let preset = Vehicle::load("iris").unwrap();
    assert_eq!(file.params, preset.params);
    assert_eq!(file.kind, VehicleKind::Custom);
    std::fs::remove_dir_all(&dir).ok();
}

fn env_of(vehicle: &str, mode: ActionMode, hover_centred: bool) -> QuadEnv {
    let opts = EnvOptions {
        sim: SimOptions {
            vehicle: Some(VehicleChoice::Named(vehicle.into())),
            ..SimOptions::default()
        },
        action_mode: mode,
        hover_centred,
        ..EnvOptions::default()
    };
    QuadEnv::new(opts.build(Scenario::preset("hover").unwrap()).unwrap()).unwrap()
}

/// The env's action box follows the vehicle: rotor speeds map onto its `[ω_min, ω_max]`, and
/// with `hover_centred` the action 0 is its hover, both ways.
#[test]
fn action_scaling_follows_the_vehicle() {
    for name in Vehicle::PRESETS {
        let v = Vehicle::load(name).unwrap();
        let hover = v.mixer().hover_speeds(v.params.m * v.params.g);
        let env = env_of(name, ActionMode::RotorSpeeds, false);
        let expect = 2.0 * hover[0] / v.motor.omega_max - 1.0;
        assert!((env.hover_action()[0] - expect).abs() < 1e-12, "{name}");
        for mode in [
            ActionMode::RotorSpeeds,
            ActionMode::Wrench,
            ActionMode::ThrustMoments,
        ] {
            let env = env_of(name, mode, true);
            for a in env.hover_action() {
                assert!(a.abs() < 1e-9, "{name} {mode:?}: {:?}", env.hover_action());
            }
            let scale = ActionScale::new(env.config());
            for a0 in [-1.0, -0.4, 0.0, 0.3, 1.0] {
                let a = [a0, -a0 * 0.5, 0.2, -0.1];
                let back = scale.action(scale.command(&a), [0.0; 3], 0.0, &v.mixer());
                for i in 0..4 {
                    assert!(
                        (back[i] - a[i]).abs() < 1e-9,
                        "{name} {mode:?}: {a:?} -> {back:?}"
                    );
                }
            }
            if mode == ActionMode::RotorSpeeds {
                let Command::RotorSpeeds(lo) = scale.command(&[-1.0; 4]) else {
                    unreachable!()
                };
                let Command::RotorSpeeds(hi) = scale.command(&[1.0; 4]) else {
                    unreachable!()
                };
                assert_eq!(
                    (lo[0], hi[0]),
                    (v.motor.omega_min, v.motor.omega_max),
                    "{name}"
                );
            }
        }
    }
}
