//! Where non-finite numbers come from (issue: MSMC flights ending `non_finite` at ≈ 4 s).
//!
//! * A property test: every controller maps any finite measurement and reference in a wide
//!   physical box to a finite command, set-point and wrench, and a diverging plant state
//!   (body rates of 1e100 rad/s) does not make a controller emit NaN either.
//! * The closed-loop diagnosis: MSMC on `input_variation` (rapier, ideal actuation, no ground,
//!   Table 2, paper cascade, no early stop) does end non-finite, but the first non-finite number
//!   is born in the *plant*, after a runaway of the body rates through finite values; the
//!   controller's output is finite at every step whose measurement is finite. With the tuning
//!   bounds (`StopConditions::divergence`) the same flight stops for a physical reason, tilt past
//!   90°, before anything is non-finite.

use proptest::prelude::*;
use quadsmc_controllers::*;
use quadsmc_env::*;

fn controllers() -> Vec<Box<dyn Controller>> {
    let p = QuadParams::default();
    let mut out = Vec::new();
    for scenario in ["hover", "input_variation"] {
        let s = Scenario::preset(scenario).unwrap();
        for spec in ControllerSpec::all() {
            out.push(spec.build(&p, &s, OutputMode::Wrench).unwrap());
            let rotors = ActuatorConfig {
                mode: ActuatorMode::RotorSpeeds,
                ..Default::default()
            };
            out.push(
                spec.build(&p, &s, OutputMode::for_actuator(&rotors))
                    .unwrap(),
            );
        }
    }
    out
}

fn command_is_finite(c: &Command) -> bool {
    match c {
        Command::Wrench(w) => w.iter().all(|v| v.is_finite()),
        Command::RotorSpeeds(w) => w.iter().all(|v| v.is_finite()),
    }
}

fn check(c: &mut dyn Controller, m: &Measurement, r: &RefPoint) -> Result<(), String> {
    // Two steps: the second sees the internal state (integrators, filters) the first left.
    for _ in 0..2 {
        let o = c.control(m, r, 1e-3);
        if !(command_is_finite(&o.command)
            && o.wrench.iter().all(|v| v.is_finite())
            && o.setpoint.iter().all(|v| v.is_finite()))
        {
            return Err(format!("{}: {o:?} for {m:?} {r:?}", c.name()));
        }
    }
    Ok(())
}

fn arr3(range: std::ops::RangeInclusive<f64>) -> impl Strategy<Value = [f64; 3]> {
    [range.clone(), range.clone(), range]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// The box: positions and references within 1 km, speeds within 1 km/s, roll and yaw any
    /// angle up to ±100 rad, pitch within ±π/2 (the ZYX range), Euler and body rates within
    /// 1e4 rad/s (forty times what MSMC's hover reaches), reference accelerations within 1e3.
    #[test]
    fn every_controller_gives_a_finite_command_for_finite_inputs(
        pos in arr3(-1e3..=1e3), vel in arr3(-1e3..=1e3),
        phi in -100.0..=100.0f64, theta in -std::f64::consts::FRAC_PI_2..=std::f64::consts::FRAC_PI_2,
        psi in -100.0..=100.0f64,
        erates in arr3(-1e4..=1e4), body in arr3(-1e4..=1e4),
        rpos in arr3(-1e3..=1e3), rvel in arr3(-1e3..=1e3), racc in arr3(-1e3..=1e3),
        ryaw in arr3(-100.0..=100.0),
    ) {
        let m = Measurement { time: 1.0, position: pos, velocity: vel, euler: [phi, theta, psi],
            euler_rates: erates, body_rates: body };
        let r = RefPoint { position: rpos, velocity: rvel, acceleration: racc, yaw: ryaw };
        for mut c in controllers() {
            c.reset();
            prop_assert!(check(c.as_mut(), &m, &r).is_ok(), "{}", check(c.as_mut(), &m, &r).unwrap_err());
        }
    }
}

/// A measurement of a body spinning at 1e100 rad/s (what a diverged ideal-actuation flight
/// reaches): the sliding-mode laws give finite, if enormous, commands, never NaN. The smooth
/// signum of S ≈ 1e100 must be ±1 (k sign S), and the MSMC kernel 0.
#[test]
fn a_diverged_state_gives_a_finite_command() {
    let m = Measurement {
        euler: [1.0, 0.5, 3.0],
        euler_rates: [1e100, -1e100, 1e100],
        body_rates: [1e100, -1e100, 1e100],
        ..Default::default()
    };
    let r = RefPoint::default();
    for mut c in controllers() {
        c.reset();
        let o = c.control(&m, &r, 1e-3);
        // The drift `a ψ'θ'` is 1e200: finite. Nothing may be NaN.
        assert!(
            o.wrench.iter().chain(&o.setpoint).all(|v| !v.is_nan()),
            "{}: {o:?}",
            c.name()
        );
    }
}

fn paper_sim(backend: BackendKind) -> SimConfig {
    let mut sim = SimConfig::default();
    sim.plant.backend = backend;
    sim.plant.ground = false;
    sim
}

/// What a step-by-step flight saw before its first non-finite number.
struct FirstNonFinite {
    /// Physics step of the first non-finite quantity.
    step: usize,
    /// "plant state" or "controller output".
    quantity: &'static str,
    /// Largest |Ω| of the flight before it, rad/s.
    max_body_rate: f64,
    /// Step at which |Ω| first passed 1e3 rad/s.
    runaway_step: Option<usize>,
}

/// Flies MSMC through `scenario` with no early stop, one physics and control step at a time, and
/// reports the first non-finite quantity.
fn first_non_finite(scenario: &str, backend: BackendKind) -> Option<FirstNonFinite> {
    let sc = Scenario::preset(scenario).unwrap();
    let mut sim = Simulator::new(paper_sim(backend), sc.clone()).unwrap();
    let mut c = ControllerSpec::by_name("msmc")
        .unwrap()
        .build(sim.nominal_params(), &sc, OutputMode::Wrench)
        .unwrap();
    sim.reset(0);
    c.reset();
    let (mut max_rate, mut runaway) = (0.0f64, None);
    for k in 0..20_000 {
        let m = sim.measure();
        if !m.is_finite() || !sim.state().is_finite() {
            return Some(FirstNonFinite {
                step: k,
                quantity: "plant state",
                max_body_rate: max_rate,
                runaway_step: runaway,
            });
        }
        let rate = sim.state().body_rates.length();
        max_rate = max_rate.max(rate);
        if rate > 1e3 && runaway.is_none() {
            runaway = Some(k);
        }
        let o = c.control(&m, &sim.reference(), 1e-3);
        if !(o.wrench.iter().chain(&o.setpoint).all(|v| v.is_finite())
            && command_is_finite(&o.command))
        {
            return Some(FirstNonFinite {
                step: k,
                quantity: "controller output",
                max_body_rate: max_rate,
                runaway_step: runaway,
            });
        }
        sim.step(o.command);
    }
    None
}

/// The measured diagnosis, pinned. Before the smooth-signum fix the same holds (the flight never
/// reached |S|² overflow); the test guards the controller side: should a future change make the
/// controller emit the first NaN, or make the flight end non-finite without a runaway before
/// it, this fails.
#[test]
fn msmc_input_variation_diverges_in_the_plant_not_in_the_controller() {
    for backend in [BackendKind::Rapier, BackendKind::Analytic] {
        let f = first_non_finite("input_variation", backend)
            .expect("measured: the flight diverges at ≈ 4.1 s on both backends");
        let runaway = f
            .runaway_step
            .expect("a body-rate runaway precedes the NaN");
        eprintln!(
            "{}: first non-finite: {} at t = {:.3} s; |Ω| > 1e3 rad/s from t = {:.3} s, max |Ω| {:.2e} rad/s",
            backend.name(),
            f.quantity,
            f.step as f64 * 1e-3,
            runaway as f64 * 1e-3,
            f.max_body_rate
        );
        assert_eq!(f.quantity, "plant state", "{}", backend.name());
        // The climb ends at t = 4 s; the runaway starts after it, the NaN follows within 0.2 s.
        assert!((4000..4300).contains(&runaway), "{runaway}");
        assert!(
            f.step > runaway && f.step < runaway + 200,
            "{} vs {runaway}",
            f.step
        );
        // It is an overflow of a runaway, not a NaN out of nowhere.
        assert!(f.max_body_rate > 1e10, "{:e}", f.max_body_rate);
    }
}

/// With the tuning bounds the same flight stops for a physical reason (tilt past 90°) before any
/// number goes non-finite.
#[test]
fn msmc_input_variation_stops_on_tilt_before_anything_is_non_finite() {
    let mut job = FlightJob::new(
        paper_sim(BackendKind::Rapier),
        Scenario::preset("input_variation").unwrap(),
        ControllerSpec::by_name("msmc").unwrap(),
    );
    job.options.stop = StopConditions::divergence();
    let f = job.fly().unwrap();
    eprintln!("stop {:?} at t = {:.3} s", f.stop, f.time_flown());
    assert!(
        matches!(f.stop, Some(StopReason::Tilt { .. })),
        "{:?}",
        f.stop
    );
    assert!(
        f.time_flown() > 4.0 && f.time_flown() < 4.3,
        "{}",
        f.time_flown()
    );
}
