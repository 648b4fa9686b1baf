//! Plant backends and actuator modes: the same controllers on rapier and on the exact
//! integrator, with ideal wrench and with clamped rotor speeds.

mod common;

use common::*;
use quadsmc_controllers::*;
use quadsmc_env::*;
use rayon::prelude::*;

/// The same flights on the rapier and the analytic backend.
///
/// Both integrate the same force model at 1 ms; rapier with its (semi-implicit, symplectic)
/// Euler scheme, the analytic plant with RK4 and an exact quaternion update. The difference is a
/// per-step truncation error of order `λ dt` for the fast loops (λ dt = 0.05–0.21), which shows in
/// the fast channels: yaw ISE/MSE differ by 1–4 % (tolerance 5 %), the position figures, dominated
/// by the slow loops (λ dt ≤ 0.007), by ≤ 1.1 % where they are not tiny (tolerance 3 %, or 1e-5
/// absolute), CF1 and CF2 by ≤ 1.7 % (tolerance 3 %), and the small attitude figures
/// (0.0001–0.01) by up to 10 % (tolerance 15 %).
/// MSMC's hover is the exception, documented rather than hidden: its y loop (k = 48) drives the
/// pitch set-point to 1.5 rad, within 4° of the Euler singularity, where the two integrators part:
/// its θ ISE doubles, CF1 rises 19 %, x ISE 3.9 %; only its position (5 %) and yaw ISEs are held
/// to tolerances.
#[test]
fn rapier_and_analytic_backends_agree() {
    let mut failures = Vec::new();
    for scenario in ["hover", "circle_disturbed"] {
        let flights: Vec<(LawKind, FlightMetrics, FlightMetrics)> = LawKind::ALL
            .par_iter()
            .map(|&law| {
                let m = |b| fly_paper(law, scenario, b).metrics(&MetricOptions::cheap());
                (law, m(BackendKind::Rapier), m(BackendKind::Analytic))
            })
            .collect();
        for (law, r, a) in flights {
            let (vr, va) = if scenario == "hover" {
                (r.ise(), a.ise())
            } else {
                (r.mse(), a.mse())
            };
            let (cr, ca) = if scenario == "hover" {
                (r.cf1, a.cf1)
            } else {
                (r.cf2, a.cf2)
            };
            let d: Vec<f64> = (0..6).map(|i| 100.0 * rel(va[i], vr[i])).collect();
            eprintln!(
                "{scenario:17} {:8} analytic vs rapier: {d:+.1?} %, CF {:+.2} %",
                law.controller_name(),
                100.0 * rel(ca, cr)
            );
            let msmc_hover = law == LawKind::ModifiedExponential && scenario == "hover";
            // Relative tolerance, or 1e-5 absolute (rad², m²; ·s for ISE): differences below a
            // 3 mm / 3 mrad RMS are below what these figures are read for.
            let mut check = |what: &str, a: f64, r: f64, tol: f64| {
                if (a - r).abs() > tol * r.abs() && (a - r).abs() > 1e-5 {
                    failures.push(format!(
                        "{scenario} {law:?} {what}: {:+.1} %",
                        100.0 * rel(a, r)
                    ));
                }
            };
            let pos_tol = if msmc_hover { 0.05 } else { 0.03 };
            for i in 3..6 {
                check(CHANNELS[i], va[i], vr[i], pos_tol);
            }
            check("psi", va[2], vr[2], 0.05);
            if !msmc_hover {
                check("CF", ca, cr, 0.03);
                for i in 0..2 {
                    check(CHANNELS[i], va[i], vr[i], 0.15);
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// A hover held by every controller under rotor-speed actuation (ω ∈ [0, 400] rad/s, ground on),
/// from rest at the set-point with a 1 rad yaw step: all six end within 1 cm and 0.5° of it.
/// The paper's gains ask for far more than the rotors give (S-SMC's yaw loop alone asks
/// `Iz λ² · 1 rad ≈ 70 N·m` against ≈ 0.1 N·m available), so the recorded rotor speeds sit at 0 or
/// ω_max for a visible share of the flight.
///
/// The yaw set-point is the paper's heading, 5 rad; the flight starts 1 rad short of it.
#[test]
fn every_controller_holds_a_hover_with_clamped_rotors() {
    let psi0 = 5.0;
    let mut scenario = Scenario::preset("hover").unwrap();
    scenario.reference.yaw = Signal::Constant { value: psi0 };
    scenario.initial_position = [1.0, 2.0, 2.0];
    scenario.initial_yaw = psi0 - 1.0;
    let mut sim = SimConfig::default();
    sim.actuator.mode = ActuatorMode::RotorSpeeds;
    let omega_max = sim.actuator.omega_max;
    let jobs: Vec<FlightJob> = ControllerSpec::all()
        .into_iter()
        .map(|spec| FlightJob::new(sim, scenario.clone(), spec))
        .collect();
    for f in fly_batch(&jobs) {
        let f = f.unwrap();
        let n = f.signals.len();
        let saturated = (0..n)
            .filter(|&k| {
                (0..4).any(|i| {
                    let w = f.signals.rotor_speeds[i][k];
                    w >= omega_max - 1e-9 || w <= 1e-9
                })
            })
            .count() as f64
            / n as f64;
        let e = final_abs_errors(&f);
        eprintln!(
            "{:8} final |e| {e:.4?}, rotors saturated on {:.1} % of the samples",
            f.controller,
            100.0 * saturated
        );
        assert!(
            f.completed() && all_finite(&f),
            "{}: {:?}",
            f.controller,
            f.stop
        );
        assert!(f
            .signals
            .rotor_speeds
            .iter()
            .flatten()
            .all(|w| (0.0..=omega_max).contains(w)));
        for i in 3..6 {
            assert!(e[i] < 0.01, "{} {}: {}", f.controller, CHANNELS[i], e[i]);
        }
        for i in 0..3 {
            assert!(
                e[i] < 0.5f64.to_radians(),
                "{} {}: {}",
                f.controller,
                CHANNELS[i],
                e[i]
            );
        }
        if !matches!(f.controller.as_str(), "PID" | "SE3") {
            assert!(saturated > 0.05, "{}: {saturated}", f.controller);
        }
    }
}

/// The paper's hover step (from the ground, 1–2 m and 5 rad) under rotor-speed actuation.
/// PID, SE(3) and SMC with the rotor cascade ([`CascadeOptions::rotor`]) fly it and end within
/// 1 cm; the rotors saturate on the way. With the paper's cascade, and with S-SMC, SSF-SMC, MSMC
/// (λφ,θ = 125–213) in either cascade, the vehicle tips over: under torque saturation a sliding
/// line of slope λ/2 ≈ 100/s cannot be followed, the attitude overshoots by the size of the step
/// and the cascade turns that into divergence. That is printed, not asserted.
#[test]
fn hover_step_with_clamped_rotors() {
    let mut sim = SimConfig::default();
    sim.actuator.mode = ActuatorMode::RotorSpeeds;
    let hover = Scenario::preset("hover").unwrap();
    let mut specs = ControllerSpec::all().to_vec();
    for law in LawKind::ALL {
        specs.push(ControllerSpec::Smc {
            gains: SmcGains {
                name: format!("{} (rotor cascade)", law.controller_name()),
                ..SmcGains::paper(law)
            },
            cascade: CascadeOptions::rotor(),
        });
    }
    let jobs: Vec<FlightJob> = specs
        .into_iter()
        .map(|spec| {
            let mut job = FlightJob::new(sim, hover.clone(), spec);
            job.options.stop = StopConditions::divergence();
            job
        })
        .collect();
    for f in fly_batch(&jobs) {
        let f = f.unwrap();
        let peak = f
            .signals
            .rotor_speeds
            .iter()
            .flatten()
            .fold(0.0f64, |m, w| m.max(*w));
        let e = final_abs_errors(&f);
        eprintln!(
            "{:26} {:?} at {:.2} s, final |e| {e:.4?}, peak rotor {peak:.0} rad/s",
            f.controller,
            f.stop,
            f.time_flown()
        );
        if matches!(f.controller.as_str(), "PID" | "SE3" | "SMC (rotor cascade)") {
            assert!(f.completed(), "{}: {:?}", f.controller, f.stop);
            assert!(e[3..].iter().all(|x| *x < 0.01), "{}: {e:?}", f.controller);
            assert!(
                (peak - sim.actuator.omega_max).abs() < 1e-9,
                "{}: the climb saturates",
                f.controller
            );
        }
    }
}

/// The environment's attitude action mode with the MSMC attitude loop: holding the hover action
/// (thrust `mg`, level set-points, the reference yaw) keeps the vehicle where it is, with the
/// paper loop and with the rotor-limited one. A 5 rad yaw set-point step is printed, not asserted:
/// the unlimited loop's yaw demand saturates the rotors (two at 0, two at ω_max) and the thrust
/// with them; the limited loop keeps the altitude but its yaw, a sliding line of slope λψ/2 = 86/s
/// under saturation, overshoots.
#[test]
fn msmc_attitude_loop_flies_the_env_attitude_mode() {
    for (yaw, limited) in [(0.0, false), (0.0, true), (5.0, false), (5.0, true)] {
        let mut scenario = Scenario::preset("hover").unwrap();
        scenario.reference = Reference::hold(0.0, 0.0, 2.0, yaw);
        scenario.initial_position = [0.0, 0.0, 2.0];
        let mut config = EnvConfig::new(scenario);
        config.action_mode = ActionMode::Attitude;
        let nominal = config.sim.nominal;
        let inner = if limited {
            MsmcAttitudeLoop::for_rotors(&nominal, config.sim.actuator.omega_max).unwrap()
        } else {
            MsmcAttitudeLoop::paper(&nominal)
        };
        let mut env =
            QuadEnv::with_inner_loop(config, Some(InnerLoop::Attitude(Box::new(inner)))).unwrap();
        env.reset(Some(1));
        let hover = env.hover_action();
        let mut end = None;
        for _ in 0..200 {
            let step = env.step(&hover).unwrap();
            if step.terminated {
                end = step.info.end;
                break;
            }
        }
        let truth = env.simulator().truth();
        eprintln!(
            "yaw set-point {yaw}, limited {limited}: after {:.2} s z = {:.3} m, ψ = {:.3} rad, end {end:?}",
            truth.time, truth.position[2], truth.euler[2]
        );
        if yaw == 0.0 {
            assert!(end.is_none());
            assert!((truth.position[2] - 2.0).abs() < 0.01 && truth.euler[2].abs() < 1e-3);
        }
    }
}
