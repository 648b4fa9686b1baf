//! Tuning for a vehicle and a set of tasks: a problem flying several scenarios per evaluation
//! (mean cost, a failure anywhere fails it), the actuator model and vehicle parameters as
//! inputs of `TuneOptions`, and the actuator demand over a set.

use quadsmc_controllers::tuning::{
    ActuatorDemand, Outcome, TuneMethod, TuneOptions, TuningProblem,
};
use quadsmc_controllers::{LawKind, SmcGains};
use quadsmc_env::{ActuatorMode, BackendKind, Scenario, SimOptions};

fn short(name: &str) -> TuningProblem {
    let mut p = TuningProblem::paper(
        LawKind::Saturation,
        Scenario::preset(name).unwrap(),
        BackendKind::Analytic,
    );
    p.flight.duration = Some(2.0);
    p
}

fn raw(p: &TuningProblem, g: &SmcGains) -> f64 {
    match p.evaluate_gains(g).outcome {
        Outcome::Finished { raw_cost } => raw_cost,
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_set_costs_the_mean_of_its_scenarios() {
    let g = SmcGains::paper(LawKind::Saturation);
    let hover = short("hover");
    let circle = short("circle");
    let mut set = short("hover");
    set.extra_scenarios = vec![circle.scenario.clone()];
    set.validate().unwrap();
    assert_eq!(set.scenarios().count(), 2);
    let (a, b) = (raw(&hover, &g), raw(&circle, &g));
    assert!(
        a != b,
        "the two scenarios must differ for the test to mean anything"
    );
    assert_eq!(raw(&set, &g), (a + b) / 2.0);
    // An empty set is the one-scenario problem, bit for bit.
    let mut one = short("hover");
    one.extra_scenarios.clear();
    assert_eq!(
        one.evaluate_gains(&g).cost.to_bits(),
        hover.evaluate_gains(&g).cost.to_bits()
    );
}

#[test]
fn a_failure_in_any_scenario_fails_the_set_and_later_failures_rank_better() {
    let g = SmcGains::paper(LawKind::Saturation);
    // Starts 30 m from its reference: past the 10 m divergence bound at once.
    let mut far = Scenario::preset("hover").unwrap();
    far.name = "far".into();
    far.initial_position = [30.0, 0.0, 0.0];
    let set = |first: &Scenario, then: &Scenario| {
        let mut p = short("hover");
        p.scenario = first.clone();
        p.extra_scenarios = vec![then.clone()];
        p
    };
    let hover = Scenario::preset("hover").unwrap();
    let mut alone = short("hover");
    alone.scenario = far.clone();
    let alone = alone.evaluate_gains(&g);
    let Outcome::Diverged {
        time: t_alone,
        scenario: None,
        ..
    } = alone.outcome
    else {
        panic!("{alone:?}")
    };

    // Fails in its first scenario: the same time flown as alone, out of a twice longer set.
    let first = set(&far, &hover);
    let e1 = first.evaluate_gains(&g);
    let Outcome::Diverged { time, scenario, .. } = &e1.outcome else {
        panic!("{e1:?}")
    };
    assert_eq!(scenario.as_deref(), Some("far"));
    assert_eq!(*time, t_alone);
    assert!(e1.cost > first.penalty.base);
    assert!(e1.cost >= alone.cost, "{} vs {}", e1.cost, alone.cost);

    // Finishes hover (2 s) and fails in the second: ranks better than failing first, worse
    // than every finished set; half the set's time flown, about 1.5 B.
    let later = set(&hover, &far);
    let e2 = later.evaluate_gains(&g);
    let Outcome::Diverged { scenario, .. } = &e2.outcome else {
        panic!("{e2:?}")
    };
    assert_eq!(scenario.as_deref(), Some("far"));
    assert!(e2.cost > later.penalty.base);
    assert!(e2.cost < e1.cost, "{} vs {}", e2.cost, e1.cost);
    assert!(
        (e2.cost / later.penalty.base - 1.5).abs() < 0.01,
        "{}",
        e2.cost
    );
}

#[test]
fn options_take_the_actuator_vehicle_and_scenario_set() {
    let opts = TuneOptions {
        controller: LawKind::SmoothSign,
        sim: SimOptions {
            actuator: ActuatorMode::RotorSpeeds,
            omega_max: Some(650.0),
            motor_time_constant: Some(0.02),
            params: [("m".to_string(), 0.8)].into_iter().collect(),
            ..TuneOptions::default().sim
        },
        extra_scenarios: vec!["paper".into(), "circle".into()],
        particles: 4,
        iterations: 2,
        ..TuneOptions::default()
    };
    let (problem, _) = opts.build(Scenario::preset("hover").unwrap()).unwrap();
    assert_eq!(problem.sim.actuator.mode, ActuatorMode::RotorSpeeds);
    assert_eq!(problem.sim.actuator.omega_max, 650.0);
    assert_eq!(problem.sim.actuator.motor_time_constant, Some(0.02));
    assert_eq!(problem.sim.nominal.get("m").unwrap(), 0.8);
    // `paper` expands to the eight, the main scenario and duplicates left out.
    let names: Vec<&str> = problem.scenarios().map(|s| s.name.as_str()).collect();
    assert_eq!(names.len(), 8, "{names:?}");
    assert_eq!(names[0], "hover");
    let mut sorted = names.clone();
    sorted.sort_unstable();
    let mut presets = Scenario::PRESETS.to_vec();
    presets.sort_unstable();
    assert_eq!(sorted, presets);

    // The defaults are the paper's problem exactly.
    let (paper, _) = TuneOptions::default()
        .build(Scenario::preset("hover").unwrap())
        .unwrap();
    assert_eq!(
        paper,
        TuningProblem::paper(
            LawKind::ModifiedExponential,
            Scenario::preset("hover").unwrap(),
            BackendKind::Analytic
        )
    );

    // Errors name the option.
    let bad = |o: TuneOptions| {
        o.build(Scenario::preset("hover").unwrap())
            .unwrap_err()
            .to_string()
    };
    let e = bad(TuneOptions {
        extra_scenarios: vec!["no_such".into()],
        ..TuneOptions::default()
    });
    assert!(
        e.contains("extra_scenarios") && e.contains("no_such"),
        "{e}"
    );
    let e = bad(TuneOptions {
        sim: SimOptions {
            omega_max: Some(-1.0),
            ..TuneOptions::default().sim
        },
        ..TuneOptions::default()
    });
    assert!(e.contains("omega_max"), "{e}");
    let e = bad(TuneOptions {
        sim: SimOptions {
            params: [("nope".to_string(), 1.0)].into_iter().collect(),
            ..TuneOptions::default().sim
        },
        ..TuneOptions::default()
    });
    assert!(e.contains("nope"), "{e}");
}

#[test]
fn a_set_tunes_deterministically_on_any_thread_count() {
    let opts = |threads| TuneOptions {
        controller: LawKind::SmoothSign,
        extra_scenarios: vec!["circle".into()],
        duration: Some(1.0),
        particles: 6,
        iterations: 3,
        method: TuneMethod::Auto,
        threads: Some(threads),
        seed: 5,
        ..TuneOptions::default()
    };
    let run = |threads| {
        let o = opts(threads);
        let (problem, pso) = o.build(Scenario::preset("hover").unwrap()).unwrap();
        let r = o.run(&problem, &pso, &mut ()).unwrap();
        assert!(r.pso.evaluations <= 18);
        (r.best_cost.to_bits(), r.gains.to_vector())
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn demand_over_a_set_combines_its_flights() {
    let g = SmcGains::paper(LawKind::Saturation);
    let mut set = short("hover");
    set.extra_scenarios = vec![Scenario::preset("circle").unwrap()];
    let each = ActuatorDemand::per_scenario(&set, &g).unwrap();
    assert_eq!(each.len(), 2);
    assert_eq!(each[0].0, "hover");
    let all = ActuatorDemand::of_gains(&set, &g).unwrap();
    let (a, b) = (each[0].1, each[1].1);
    assert_eq!(all.rotor_peak, a.rotor_peak.max(b.rotor_peak));
    assert_eq!(all.duration, a.duration + b.duration);
    for i in 0..4 {
        let lo = a.rotor_rms[i].min(b.rotor_rms[i]);
        let hi = a.rotor_rms[i].max(b.rotor_rms[i]);
        assert!(all.rotor_rms[i] >= lo - 1e-9 && all.rotor_rms[i] <= hi + 1e-9);
    }
    assert!(all.saturation_share >= a.saturation_share.min(b.saturation_share));
    // One flight: itself.
    assert_eq!(ActuatorDemand::combine([&a]), a);
}
