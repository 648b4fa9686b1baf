//! The sliding-mode family in closed loop with the paper's Table 2 gains (ideal actuation,
//! reproduction configuration: rapier backend, no ground).

mod common;

use common::*;
use quadsmc_controllers::reproduce::{yaw_ise_theory, PAPER_TABLE3};
use quadsmc_controllers::*;
use quadsmc_env::*;
use rayon::prelude::*;

const DEG: f64 = std::f64::consts::PI / 180.0;

fn all_paper(scenario: &str, backend: BackendKind) -> Vec<Flight> {
    LawKind::ALL
        .par_iter()
        .map(|&law| fly_paper(law, scenario, backend))
        .collect()
}

/// Hover (scenario 1): every SMC ends within 1 cm and 0.5° of the set-point, nothing non-finite.
#[test]
fn every_smc_hovers_at_the_setpoint() {
    for f in all_paper("hover", BackendKind::Rapier) {
        assert!(f.completed(), "{}: {:?}", f.controller, f.stop);
        assert!(all_finite(&f), "{}", f.controller);
        let e = final_abs_errors(&f);
        eprintln!("{:8} final |e| = {e:.3?}", f.controller);
        for i in 3..6 {
            assert!(e[i] < 0.01, "{} {}: {}", f.controller, CHANNELS[i], e[i]);
        }
        // The final attitude set-point is level, so the attitude errors are the attitude.
        for i in 0..3 {
            assert!(
                e[i] < 0.5 * DEG,
                "{} {}: {}",
                f.controller,
                CHANNELS[i],
                e[i]
            );
        }
    }
}

/// The two circle scenarios (2, with and without d = sin 0.5t) stay bounded.
///
/// Position: the reference starts 1 m from the vehicle in x (x(0) = 0, xd(0) = 1), so the error
/// may reach that offset plus a 10 % overshoot (SMC overshoots 8 %), no more. After 5 s (≥ 10
/// surface time constants 1/λx) the linear part `λ²e` must balance the disturbance of 1 m/s²: a
/// static error of `1/λx² ≤ 0.22 m` for the smallest λx (2.13, SMC), hence 0.3 m.
///
/// Attitude (against the commanded set-points): within 0.1 rad after 5 s, except just after
/// t = 16 s, where zd starts descending at 0.625 m/s: with `U1 = Uz` (the paper's cascade) the
/// z loop cuts the thrust to 0.2–2 N and eq 27's `θd = atan(·/Uz)` jumps by up to 1.4 rad for
/// 10–150 ms. In that window the error stays below π and is gone within 0.2 s.
#[test]
fn circle_scenarios_stay_bounded() {
    let mut failures = Vec::new();
    for scenario in ["circle", "circle_disturbed"] {
        for f in all_paper(scenario, BackendKind::Rapier) {
            assert!(
                f.completed() && all_finite(&f),
                "{} {scenario}: {:?}",
                f.controller,
                f.stop
            );
            let whole: Vec<f64> = (0..6).map(|i| max_abs_from(&f, i, 0.0)).collect();
            let late: Vec<f64> = (0..6).map(|i| max_abs_from(&f, i, 5.0)).collect();
            eprintln!(
                "{:8} {scenario:17} max|e| {whole:.3?} after 5 s {late:.3?}",
                f.controller
            );
            for i in 3..6 {
                if whole[i] > 1.1 || late[i] > 0.3 {
                    failures.push(format!(
                        "{} {scenario} {}: {} / {}",
                        f.controller, CHANNELS[i], whole[i], late[i]
                    ));
                }
            }
            for (i, e) in f.signals.errors.iter().enumerate().take(3) {
                let corner = |k: usize| (16_000..16_200).contains(&k);
                let outside = (5000..e.len())
                    .filter(|&k| !corner(k))
                    .fold(0.0f64, |m, k| m.max(e[k].abs()));
                let inside = (16_000..16_200).fold(0.0f64, |m, k| m.max(e[k].abs()));
                if outside > 0.1 || inside > std::f64::consts::PI {
                    failures.push(format!(
                        "{} {scenario} {}: {outside} / {inside}",
                        f.controller, CHANNELS[i]
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The yaw loop against theory: a 5 rad step from rest decays as `E(1 + λt)e^(−λt)`, so
/// `ISE ≈ 5E²/(4λ)`; SMC, S-SMC and SSF-SMC land within 5 % of it on both backends and within 5 %
/// of Table 3 on rapier. (On the analytic backend SSF-SMC is +3 % from theory and +6 % from the
/// paper: the exact ZOH discretisation at λψ dt = 0.19 adds ~1 % and the aerodynamic friction
/// of the 100 rad/s yaw spin ~2 %; rapier's semi-implicit Euler takes ~3 % off. MSMC's Table 3
/// value is five times below what its λ allows; docs/PAPER.md, Sanity checks.)
#[test]
fn yaw_ise_matches_linear_theory_and_table3() {
    for backend in [BackendKind::Rapier, BackendKind::Analytic] {
        for law in [LawKind::Sign, LawKind::Saturation, LawKind::SmoothSign] {
            let f = fly_paper(law, "hover", backend);
            let ise = f.metrics(&MetricOptions::cheap()).channels[2].ise;
            let theory = yaw_ise_theory(SmcGains::paper(law).lambda[2]);
            let paper = PAPER_TABLE3[law as usize].hover_ise[2];
            eprintln!(
                "{:8} {:8} yaw ISE {ise:.4} theory {theory:.4} ({:+.1} %) paper {paper:.4} ({:+.1} %)",
                backend.name(),
                law.controller_name(),
                100.0 * rel(ise, theory),
                100.0 * rel(ise, paper)
            );
            assert!(rel(ise, theory).abs() < 0.05, "{law:?} {backend:?}");
            if backend == BackendKind::Rapier {
                assert!(rel(ise, paper).abs() < 0.05, "{law:?} {backend:?}");
            }
        }
    }
}

/// The project's own independent check: the same controllers on the paper's simplified
/// Euler-angle model (`paper_model`, semi-implicit Euler, no rigid-body coupling) and on the
/// rapier body agree in hover: position ISEs and CF1 within 15 % (the two plants differ in the
/// Euler-rate kinematics and the gyroscopic terms, which matter only while the attitude moves),
/// and the simplified model's yaw ISE is within 5 % of the linear theory for the three laws whose
/// yaw loop is linear once on the surface.
#[test]
fn simplified_model_agrees_with_the_rigid_body_in_hover() {
    let p = QuadParams::default();
    let hover = Scenario::preset("hover").unwrap();
    let failures: Vec<String> = LawKind::ALL
        .par_iter()
        .flat_map(|&law| {
            let mut c = SlidingModeController::paper(law, &p, hover.epsilon).unwrap();
            let s = paper_model::fly_paper_model(&mut c, &hover, &p, 1e-3).unwrap();
            let simple = FlightMetrics::compute(
                &s.errors,
                &s.wrench,
                &s.rotor_speeds,
                s.dt,
                &MetricOptions::cheap(),
            );
            let body =
                fly_paper(law, "hover", BackendKind::Rapier).metrics(&MetricOptions::cheap());
            let (a, b) = (simple.ise(), body.ise());
            eprintln!(
                "{:8} simplified ISE {a:.4?} CF1 {:.3} | rapier ISE {b:.4?} CF1 {:.3}",
                law.controller_name(),
                simple.cf1,
                body.cf1
            );
            let mut f = Vec::new();
            for i in 3..6 {
                if rel(a[i], b[i]).abs() > 0.15 {
                    f.push(format!("{law:?} {}: {} vs {}", CHANNELS[i], a[i], b[i]));
                }
            }
            if rel(simple.cf1, body.cf1).abs() > 0.15 {
                f.push(format!("{law:?} CF1: {} vs {}", simple.cf1, body.cf1));
            }
            let theory = yaw_ise_theory(SmcGains::paper(law).lambda[2]);
            if law != LawKind::ModifiedExponential && rel(a[2], theory).abs() > 0.05 {
                f.push(format!("{law:?} yaw {} vs theory {theory}", a[2]));
            }
            f
        })
        .collect();
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Lyapunov (eqs 38–46): with `V = S²/2`, `V' = S(−λS − σ(S) + d)` is negative whenever the
/// disturbance the channel sees is below what the law rejects, `|d| < λ|S| + |σ(S)|`.
///
/// Checked on the two channels whose lumped disturbance has a bound known from the model alone,
/// each excited on its own so that nothing couples into it:
/// * z in a pure climb (0 → 2 m, level, disturbance `sin 0.5t` on z only):
///   `d = sin 0.5t − Kftz z'/m`, so `|d| ≤ 1 + Kftz|z'|/m`;
/// * ψ in a pure yaw step (0 → 2 rad at constant height, disturbance on ψ only; p = q = 0 so no
///   coupling): `d = sin 0.5t − Kfaz r|r|/Iz`, so `|d| ≤ 1 + Kfaz r²/Iz`.
///
/// Along the reaching phase (until |S| has fallen to 1 % of its peak), at every step where
/// `λ|S| + |σ(S)|` exceeds that bound by 10 %, V must fall. A wrong sign in σ, a wrong λ term
/// or a law that is not odd fails it; and the bound must hold on most of the phase, so the
/// check is not vacuous.
#[test]
fn lyapunov_function_decreases_while_reaching() {
    let p = QuadParams::default();
    // (channel index, reference, disturbance amplitudes, bound on |d| from the measurement)
    type Bound = fn(&QuadParams, &Measurement) -> f64;
    let z_bound: Bound = |p, m| 1.0 + p.kftz * m.velocity[2].abs() / p.m;
    let yaw_bound: Bound = |p, m| 1.0 + p.kfaz * m.body_rates[2].powi(2) / p.iz;
    type Case = (usize, Reference, [f64; 6], [f64; 3], Bound);
    let cases: [Case; 2] = [
        (
            5,
            Reference::hold(0.0, 0.0, 2.0, 0.0),
            [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
            [0.0; 3],
            z_bound,
        ),
        (
            2,
            Reference::hold(0.0, 0.0, 1.0, 2.0),
            [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            yaw_bound,
        ),
    ];
    for (i, reference, amplitude, start, bound) in cases {
        let mut scenario = Scenario::preset("hover").unwrap();
        scenario.reference = reference;
        scenario.initial_position = start;
        scenario.disturbance = Some(Disturbance {
            amplitude,
            ..Disturbance::paper()
        });
        for law in LawKind::ALL {
            let mut sim =
                Simulator::new(paper_sim(BackendKind::Analytic), scenario.clone()).unwrap();
            let mut c = SlidingModeController::paper(law, &p, scenario.epsilon).unwrap();
            let dt = sim.dt();
            sim.reset(0);
            c.reset();
            let (mut s, mut sigma, mut d_max) = (Vec::new(), Vec::new(), Vec::new());
            for _ in 0..3000 {
                let m = sim.measure();
                let out = c.control(&m, &sim.reference(), dt);
                s.push(c.diagnostics().surface[i]);
                sigma.push(c.diagnostics().switching[i]);
                d_max.push(bound(&p, &m));
                sim.step(out.command);
            }
            let lambda = c.channels()[i].surface.lambda;
            let s_peak = s.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let end = s
                .iter()
                .position(|v| v.abs() <= 0.01 * s_peak)
                .unwrap_or(s.len() - 1);
            let (mut held, mut violations) = (0, 0);
            for k in 0..end {
                if lambda * s[k].abs() + sigma[k].abs() > 1.1 * d_max[k] {
                    held += 1;
                    if s[k + 1] * s[k + 1] >= s[k] * s[k] {
                        violations += 1;
                    }
                }
            }
            let share = held as f64 / end.max(1) as f64;
            eprintln!(
                "{:8} {:5}: reaching phase {:5} steps, bound held on {:5.1} %, V rose on {violations}",
                law.controller_name(),
                CHANNELS[i],
                end,
                100.0 * share
            );
            assert_eq!(
                violations, 0,
                "{law:?} {}: V rose where the bound held",
                CHANNELS[i]
            );
            assert!(
                share > 0.8,
                "{law:?} {}: bound held on only {share}",
                CHANNELS[i]
            );
        }
    }
}

/// Chattering: with the same surfaces and gains (SMC's λ, k), the sign law's chattering index is
/// at least 10 times that of the smooth signum and of the modified exponential law (measured first:
/// see the printed values).
#[test]
fn sign_law_chatters_ten_times_more_than_smooth_laws() {
    let base = SmcGains::paper(LawKind::Sign);
    let r = SmcGains::paper(LawKind::ModifiedExponential).r;
    for scenario in ["hover", "circle_disturbed"] {
        let index: Vec<f64> = [
            LawKind::Sign,
            LawKind::SmoothSign,
            LawKind::ModifiedExponential,
        ]
        .par_iter()
        .map(|&law| {
            let g = SmcGains {
                law,
                r,
                ..base.clone()
            };
            fly_gains(g, scenario, BackendKind::Rapier)
                .metrics(&MetricOptions::default())
                .chattering_index
        })
        .collect();
        eprintln!("{scenario}: chattering index sign {:.3}, smooth sign {:.3}, modified exponential {:.3} rad/s", index[0], index[1], index[2]);
        assert!(index[0] > 1.0, "the sign law chatters: {}", index[0]);
        assert!(index[0] >= 10.0 * index[1], "{scenario}: {index:?}");
        assert!(index[0] >= 10.0 * index[2], "{scenario}: {index:?}");
    }
}

/// Same inputs, same bits: a flight flown twice, alone or in a batch, gives identical signals.
#[test]
fn flights_are_deterministic() {
    let job = FlightJob::new(
        paper_sim(BackendKind::Rapier),
        Scenario::preset("noise").unwrap(),
        ControllerSpec::paper(LawKind::ModifiedExponential),
    );
    let a = job.fly().unwrap();
    let batch = fly_batch(&[job.clone(), job.clone(), job]);
    for b in batch {
        assert_eq!(a, b.unwrap());
    }
}

/// Early stop: a diverging flight (the printed boundary δ² = e^(−1/ε) drives MSMC's hover away)
/// stops with the reason, and its signals end where it stopped.
#[test]
fn divergence_stops_the_flight_with_a_reason() {
    let mut g = SmcGains::paper(LawKind::ModifiedExponential);
    g.boundary = SmoothSignBoundary::ExpInvEps;
    let mut job = FlightJob::new(
        paper_sim(BackendKind::Rapier),
        Scenario::preset("hover").unwrap(),
        ControllerSpec::smc(g),
    );
    job.options.stop = StopConditions::divergence();
    let f = job.fly().unwrap();
    eprintln!("stopped at {:.3} s: {:?}", f.time_flown(), f.stop);
    assert!(f.stop.is_some() && f.time_flown() < 20.0);
    assert_eq!(f.signals.len(), f.steps);
}
