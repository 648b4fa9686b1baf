//! Scenario references, disturbance and noise against their definitions (docs/PAPER.md §5).

// The paper writes the period as 6.28 s, not 2π.
#![allow(clippy::approx_constant)]

use quadsmc_env::*;
use std::f64::consts::PI;

const TIMES: [f64; 6] = [0.0, 1.3, 4.0, 7.77, 16.5, 19.9];

fn zd(t: f64, rate: f64, h: f64) -> f64 {
    if t < 4.0 {
        rate * t
    } else if t <= 16.0 {
        h
    } else {
        rate * (20.0 - t)
    }
}

fn check(name: &str, f: impl Fn(f64) -> [f64; 4]) {
    let s = Scenario::preset(name).unwrap();
    for t in TIMES {
        let r = s.reference.sample(t);
        let got = [r.position[0], r.position[1], r.position[2], r.yaw[0]];
        let want = f(t);
        for i in 0..4 {
            assert!(
                (got[i] - want[i]).abs() < 1e-12,
                "{name} t={t} ch{i}: {} vs {}",
                got[i],
                want[i]
            );
        }
    }
}

#[test]
fn references_match_model_md() {
    check("hover", |_| [1.0, 2.0, 2.0, 5.0]);
    let circle = |t: f64| {
        let w = 2.0 * PI * t / 10.0;
        [
            1.0 + w.sin(),
            2.0 + 2.0 * (w - PI / 2.0).sin(),
            zd(t, 0.625, 2.5),
            5.0,
        ]
    };
    check("circle", circle);
    check("circle_disturbed", circle);
    let variation = |t: f64| {
        let w = 2.0 * PI * t / 6.28;
        [
            1.0 + 2.0 * w.sin(),
            2.0 + 4.0 * (w - PI / 2.0).sin(),
            zd(t, 1.25, 5.0),
            10.0,
        ]
    };
    for name in ["input_variation", "noise", "param_plus", "param_minus"] {
        check(name, variation);
    }
    check("half_input", |t: f64| {
        let w = 2.0 * PI * t / 6.28;
        [
            1.0 + 0.5 * w.sin(),
            2.0 + (w - PI / 2.0).sin(),
            zd(t, 0.375, 1.5),
            2.5,
        ]
    });
}

#[test]
fn reference_derivatives_are_consistent() {
    // Closed-form velocity and acceleration against central differences of the position.
    for name in Scenario::PRESETS {
        let s = Scenario::preset(name).unwrap();
        for t in [1.3, 7.77, 12.1, 17.5] {
            let h = 1e-5;
            let (a, b, c) = (
                s.reference.sample(t - h),
                s.reference.sample(t),
                s.reference.sample(t + h),
            );
            for i in 0..3 {
                let v = (c.position[i] - a.position[i]) / (2.0 * h);
                let acc = (c.position[i] - 2.0 * b.position[i] + a.position[i]) / (h * h);
                assert!((v - b.velocity[i]).abs() < 1e-6, "{name} v{i} at {t}");
                assert!((acc - b.acceleration[i]).abs() < 1e-3, "{name} a{i} at {t}");
            }
        }
    }
}

#[test]
fn disturbance_and_parameter_variation_as_the_paper() {
    let undisturbed = ["hover", "circle"];
    for name in Scenario::PRESETS {
        let s = Scenario::preset(name).unwrap();
        assert_eq!(
            s.disturbance.is_none(),
            undisturbed.contains(&name),
            "{name}"
        );
        if let Some(d) = s.disturbance {
            for t in [0.0, 3.0, 11.0] {
                assert_eq!(d.at(t), [(0.5 * t).sin(); 6]);
            }
        }
        assert_eq!(s.noise.is_some(), name == "noise");
        let expected_eps = if name == "hover" { 0.1 } else { 0.2 };
        assert_eq!(s.epsilon, expected_eps, "{name}");
    }
    let nominal = QuadParams::default();
    let plus = Scenario::preset("param_plus")
        .unwrap()
        .params
        .apply(&nominal)
        .unwrap();
    let minus = Scenario::preset("param_minus")
        .unwrap()
        .params
        .apply(&nominal)
        .unwrap();
    assert_eq!((plus.m, plus.iz, plus.g), (1.3, 0.026, nominal.g));
    assert_eq!((minus.b, minus.l), (nominal.b * 0.5, nominal.l * 0.5));
}

#[test]
fn noise_statistics_match_the_definition() {
    let spec = NoiseSpec::paper();
    let mut stream = NoiseStream::new(spec, 0);
    let dt = 1e-3;
    let holds = 20_000usize;
    let steps_per_hold = (spec.sample_time / dt).round() as usize;
    let mut samples = Vec::with_capacity(holds);
    let mut k = 0usize;
    for _ in 0..holds {
        let first = stream.sample(k as f64 * dt);
        for j in 1..steps_per_hold {
            // Held for exactly sample_time.
            assert_eq!(
                stream.sample((k + j) as f64 * dt),
                first,
                "changed inside a hold at step {}",
                k + j
            );
        }
        k += steps_per_hold;
        let next = stream.sample(k as f64 * dt);
        assert_ne!(next, first, "did not change at the hold boundary");
        samples.push(first);
    }
    let var_expected = spec.power / spec.sample_time;
    for ch in 0..6 {
        let n = samples.len() as f64;
        let mean = samples.iter().map(|s| s[ch]).sum::<f64>() / n;
        let var = samples.iter().map(|s| (s[ch] - mean).powi(2)).sum::<f64>() / (n - 1.0);
        // Standard errors with 20 000 holds: mean σ/√n ≈ 0.0013, variance σ²√(2/n) ≈ 0.00033;
        // bounds at about 4 standard errors.
        assert!(mean.abs() < 0.0055, "ch{ch} mean {mean}");
        assert!(
            (var - var_expected).abs() < 0.0014,
            "ch{ch} var {var} vs {var_expected}"
        );
    }
}

#[test]
fn noise_stream_is_reproducible_by_seed() {
    let take = |spec: NoiseSpec, seed| {
        let mut s = NoiseStream::new(spec, seed);
        (0..50)
            .map(|i| s.sample(i as f64 * 0.3))
            .collect::<Vec<_>>()
    };
    let free = NoiseSpec {
        seed: None,
        ..NoiseSpec::paper()
    };
    assert_eq!(take(free, 1), take(free, 1));
    assert_ne!(take(free, 1), take(free, 2));
    // A fixed seed (the paper's 23341) wins over the episode seed.
    assert_eq!(take(NoiseSpec::paper(), 1), take(NoiseSpec::paper(), 2));
}

#[test]
fn noise_reaches_the_measurement_not_the_truth() {
    let mut sim = Simulator::new(SimConfig::default(), Scenario::preset("noise").unwrap()).unwrap();
    sim.reset(3);
    let truth = sim.truth();
    let measured = sim.measure();
    assert_eq!(truth.position, [0.0; 3]);
    assert_ne!(measured.position, truth.position);
    assert_eq!(measured.velocity, truth.velocity);
}

#[test]
fn custom_scenario_from_toml_file() {
    let dir = std::env::temp_dir().join(format!("quadsmc-scn-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("step.toml");
    std::fs::write(
        &path,
        r#"
name = "step_and_sine"
duration = 8.0
epsilon = 0.15
[reference]
x = { type = "step", time = 1.0, to = 1.5 }
y = { type = "sine", offset = 0.5, amplitude = 1.0, period = 4.0 }
z = { type = "piecewise_linear", points = [[0.0, 0.0], [2.0, 1.0]] }
yaw = { type = "constant", value = 0.3 }
[disturbance]
amplitude = [0.0, 0.0, 0.0, 0.5, 0.5, 0.0]
frequency = 1.0
[noise]
power = 0.001
sample_time = 0.1
[params]
scale = 1.1
m = 0.8
"#,
    )
    .unwrap();
    let s = Scenario::load(path.to_str().unwrap()).unwrap();
    assert_eq!(s.reference.sample(0.5).position[0], 0.0);
    assert_eq!(s.reference.sample(1.0).position[0], 1.5);
    assert_eq!(s.reference.sample(1.0).position[2], 0.5);
    let p = s.params.apply(&QuadParams::default()).unwrap();
    assert_eq!(p.m, 0.8);
    assert!((p.iz - 0.013 * 1.1).abs() < 1e-15);
    assert_eq!(s.noise.unwrap().seed, None);

    // Errors name the field and the file.
    std::fs::write(
        &path,
        "name = \"x\"\n[reference]\nx = { type = \"wobble\" }\n",
    )
    .unwrap();
    let e = Scenario::load(path.to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("step.toml") && e.contains("wobble"), "{e}");
    let e = Scenario::load("no_such_scenario").unwrap_err().to_string();
    assert!(e.contains("no_such_scenario") && e.contains("hover"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn initial_yaw_beyond_pi_is_kept_continuous() {
    let mut s = Scenario::preset("hover").unwrap();
    s.initial_yaw = 5.0;
    let mut sim = Simulator::new(SimConfig::default(), s).unwrap();
    sim.reset(0);
    assert!(
        (sim.truth().euler[2] - 5.0).abs() < 1e-12,
        "{}",
        sim.truth().euler[2]
    );
    let p = *sim.plant_params();
    sim.step(Command::Wrench([p.m * p.g, 0.0, 0.0, 0.0]));
    assert!((sim.truth().euler[2] - 5.0).abs() < 1e-9);
}
