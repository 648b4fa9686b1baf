//! The two baselines, cascaded PID and geometric SE(3), with their default gains, through every
//! scenario.

mod common;

use common::*;
use quadsmc_controllers::*;
use quadsmc_env::*;

fn every_scenario(sim: SimConfig, spec: &ControllerSpec) -> Vec<Flight> {
    let jobs: Vec<FlightJob> = Scenario::PRESETS
        .iter()
        .map(|name| {
            let mut job = FlightJob::new(sim, Scenario::preset(name).unwrap(), spec.clone());
            job.options.stop = StopConditions::divergence();
            job
        })
        .collect();
    fly_batch(&jobs).into_iter().map(Result::unwrap).collect()
}

/// Ideal wrench actuation (the paper's): both baselines fly all eight scenarios to the end
/// without a divergence stop (|e| < 10 m, tilt < 90°), nothing non-finite, and after 10 s track
/// within 1.5 m (the worst case is "param_plus": the plant's mass doubled while the controllers
/// keep the nominal one, which halves their position gains on a y reference that accelerates at
/// 4 m/s²; everywhere else within 0.75 m, in the noise scenario with 18 cm of held position noise).
#[test]
fn pid_and_se3_fly_every_scenario_with_ideal_actuation() {
    let sim = paper_sim(BackendKind::Rapier);
    let mut failures = Vec::new();
    for spec in [
        ControllerSpec::by_name("pid").unwrap(),
        ControllerSpec::by_name("se3").unwrap(),
    ] {
        for f in every_scenario(sim, &spec) {
            let late = max_position_error_from(&f, 10.0);
            let m = f.metrics(&MetricOptions::cheap());
            eprintln!(
                "{:4} {:17} {:?} max position error after 10 s {late:.3} m, CF1 {:.2}, CF2 {:.3}",
                f.controller, f.scenario, f.stop, m.cf1, m.cf2
            );
            let bound = if f.scenario == "param_plus" {
                1.5
            } else {
                0.75
            };
            if !f.completed() || !all_finite(&f) || late > bound {
                failures.push(format!(
                    "{} {}: {:?}, {late}",
                    f.controller, f.scenario, f.stop
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Rotor-speed actuation (ω ∈ [0, 400] rad/s, ground on): PID flies every scenario; SE(3) all but
/// "param_minus" (every plant parameter halved, so the nominal mixer's torques come out at a
/// quarter and the thrust at half), where it tips over when the climb ends at 4 s. Asserted as
/// measured, so that a change shows.
#[test]
fn baselines_with_clamped_rotors() {
    let mut sim = SimConfig::default();
    sim.actuator.mode = ActuatorMode::RotorSpeeds;
    for spec in [
        ControllerSpec::by_name("pid").unwrap(),
        ControllerSpec::by_name("se3").unwrap(),
    ] {
        for f in every_scenario(sim, &spec) {
            let late = max_position_error_from(&f, 10.0);
            eprintln!(
                "{:4} {:17} {:?} at {:.2} s, max position error after 10 s {late:.3} m",
                f.controller,
                f.scenario,
                f.stop,
                f.time_flown()
            );
            let expected_failure = f.controller == "SE3" && f.scenario == "param_minus";
            assert_eq!(
                f.completed(),
                !expected_failure,
                "{} {}: {:?}",
                f.controller,
                f.scenario,
                f.stop
            );
            if f.completed() {
                assert!(late < 1.25, "{} {}: {late}", f.controller, f.scenario);
            }
        }
    }
}
