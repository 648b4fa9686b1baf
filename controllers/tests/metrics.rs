//! Metrics against hand-computed values on synthetic signals.

use quadsmc_controllers::metrics::*;

fn sample(f: impl Fn(f64) -> f64, dt: f64, t_end: f64) -> Vec<f64> {
    let n = (t_end / dt).round() as usize;
    (0..n).map(|k| f(k as f64 * dt)).collect()
}

/// Solves `g(u) = 0` for increasing `g` on `[a, b]` by bisection.
fn bisect(g: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if g(m) < 0.0 {
            a = m
        } else {
            b = m
        }
    }
    0.5 * (a + b)
}

/// A critically damped step response, the sliding-surface motion of every channel:
/// `e(t) = −E (1 + λt) e^(−λt)`.
/// ISE = 5E²/(4λ), IAE = 2E/λ, no overshoot, 2 % settling at `(1 + u)e^(−u) = 0.02`,
/// rise time between `(1 + u)e^(−u) = 0.9` and `0.1`.
#[test]
fn critically_damped_step() {
    let (e_step, lambda, dt, t_end) = (2.0, 4.0, 1e-4, 10.0);
    let g = |u: f64| (1.0 + u) * (-u).exp();
    let e = sample(|t| -e_step * g(lambda * t), dt, t_end);
    let ch = ChannelMetrics::of(&e, dt, 0.02);
    let ise_exact = 5.0 * e_step * e_step / (4.0 * lambda);
    // The rectangle rule adds e0² dt / 2 = 2e-4 to the exact integral.
    assert!((ch.ise - ise_exact).abs() < 3e-4, "{}", ch.ise);
    assert!((ch.mse - ise_exact / t_end).abs() < 1e-4);
    assert!((ch.iae - 2.0 * e_step / lambda).abs() < 3e-4, "{}", ch.iae);
    assert_eq!(ch.step.initial_error, -2.0);
    assert_eq!(ch.step.overshoot, 0.0);
    let ts = bisect(|u| 0.02 - g(u), 1.0, 20.0) / lambda;
    assert!(
        (ch.step.settling_time - ts).abs() < 2.0 * dt,
        "{} vs {ts}",
        ch.step.settling_time
    );
    let tr = (bisect(|u| 0.1 - g(u), 0.0, 20.0) - bisect(|u| 0.9 - g(u), 0.0, 20.0)) / lambda;
    assert!(
        (ch.step.rise_time.unwrap() - tr).abs() < 2.0 * dt,
        "{:?} vs {tr}",
        ch.step.rise_time
    );
}

/// An underdamped step (ζ = 0.3, ωn = 5): overshoot `exp(−ζπ/√(1−ζ²))` = 37.2 % of the step.
#[test]
fn underdamped_step_overshoot() {
    let (zeta, wn, dt) = (0.3f64, 5.0, 1e-4);
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let e = sample(
        |t| {
            -1.5 * (-zeta * wn * t).exp()
                * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin())
        },
        dt,
        10.0,
    );
    let s = step_metrics(&e, dt, 0.02);
    let expected = (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp();
    assert!(
        (s.overshoot - expected).abs() < 1e-4,
        "{} vs {expected}",
        s.overshoot
    );
    // The 2 % envelope e^(−ζωn t) (≈, within one oscillation) bounds the settling time.
    let envelope = (0.02f64 * (1.0 - zeta * zeta).sqrt()).ln() / (-zeta * wn);
    assert!(
        s.settling_time <= envelope + 1e-3
            && s.settling_time > envelope - 2.0 * std::f64::consts::PI / wd
    );
}

/// Degenerate steps: no initial error gives zeros; ending outside the band gives the flight length.
#[test]
fn degenerate_steps() {
    let s = step_metrics(&[0.0, 0.1, -0.1], 0.1, 0.02);
    assert_eq!(
        (s.overshoot, s.settling_time, s.rise_time),
        (0.0, 0.0, None)
    );
    let s = step_metrics(&[1.0, 0.9, 0.8, 0.7], 0.5, 0.02);
    assert_eq!(s.settling_time, 2.0);
    assert_eq!(s.rise_time, None);
}

/// A sine `A sin(2πft)` over whole periods: MSE = A²/2, IAE = (2A/π)·T, total variation 4Af per
/// second, no power above a cut-off well above f.
#[test]
fn sine() {
    let (a, f, dt, t_end) = (2.0, 1.5, 1e-4, 4.0);
    let u = sample(|t| a * (std::f64::consts::TAU * f * t).sin(), dt, t_end);
    assert!((mse(&u) - a * a / 2.0).abs() < 1e-9);
    assert!((iae(&u, dt) - 2.0 * a / std::f64::consts::PI * t_end).abs() < 1e-3);
    assert!(
        (total_variation_rate(&u, dt) - 4.0 * a * f).abs() < 1e-2,
        "{}",
        total_variation_rate(&u, dt)
    );
    assert!((energy(&u, dt) - a * a / 2.0 * t_end).abs() < 1e-6);
    let (share, rms) = high_frequency_content(&u, dt, 50.0);
    assert!(share < 1e-6 && rms < 1e-3, "{share} {rms}");
}

/// Two tones, 3 sin(2π·2t) + sin(2π·200t): the share above 50 Hz is 0.5/(4.5 + 0.5) = 10 % and
/// its RMS 1/√2.
#[test]
fn high_frequency_share_of_two_tones() {
    let dt = 1e-3;
    let u = sample(
        |t| {
            3.0 * (std::f64::consts::TAU * 2.0 * t).sin()
                + (std::f64::consts::TAU * 200.0 * t).sin()
        },
        dt,
        20.0,
    );
    let (share, rms) = high_frequency_content(&u, dt, 50.0);
    assert!((share - 0.1).abs() < 2e-3, "{share}");
    assert!((rms - 0.5f64.sqrt()).abs() < 5e-3, "{rms}");
}

/// CF1, CF2 and PI from hand-made channel figures (eqs 52–53).
#[test]
fn cost_functions() {
    let mut ch = [ChannelMetrics::default(); 6];
    for (i, c) in ch.iter_mut().enumerate() {
        c.ise = 1.0 + i as f64;
        c.mse = 0.1 * (i + 1) as f64;
        c.step.overshoot = 0.1;
        c.step.settling_time = 2.0;
    }
    // 10·1 + 10·2 + 3 + (4 + 5 + 6) + 3·(0.5·0.1 + 0.3·2)
    assert!((cf1(&ch) - (10.0 + 20.0 + 3.0 + 15.0 + 3.0 * 0.65)).abs() < 1e-12);
    assert!((cf2(&ch) - 2.1).abs() < 1e-12);
    assert_eq!(performance_improvement(2.0, 4.0), 50.0);
    assert_eq!(performance_improvement(6.0, 4.0), -50.0);
}

/// The chattering index of a rotor ripple of ±5 rad/s switching every sample (500 Hz, the sign
/// law's signature) after the 2 s skip is its RMS, 5 rad/s; a step in the skipped window and a
/// slow drift do not count.
#[test]
fn chattering_index_of_a_nyquist_ripple() {
    let dt = 1e-3;
    let n = 20_000;
    let rotor: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            let step = if t < 1.0 { 0.0 } else { 30.0 };
            let ripple = if t >= 2.0 {
                5.0 * if k % 2 == 0 { 1.0 } else { -1.0 }
            } else {
                0.0
            };
            231.0 + step + 0.5 * t + ripple
        })
        .collect();
    let errors: [Vec<f64>; 6] = std::array::from_fn(|_| vec![0.0; n]);
    let wrench: [Vec<f64>; 4] = std::array::from_fn(|_| vec![1.0; n]);
    let rotors: [Vec<f64>; 4] = std::array::from_fn(|_| rotor.clone());
    let m = FlightMetrics::compute(&errors, &wrench, &rotors, dt, &MetricOptions::default());
    assert!(
        (m.chattering_index - 5.0).abs() < 0.1,
        "{}",
        m.chattering_index
    );
    assert_eq!(m.control.total_variation_rate, [0.0; 4]);
    let cheap = FlightMetrics::compute(&errors, &wrench, &rotors, dt, &MetricOptions::cheap());
    assert_eq!(cheap.chattering_index, 0.0);
    assert_eq!(cheap.cf1, m.cf1);
}
