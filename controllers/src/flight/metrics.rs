//! Performance metrics of a flight. Every definition is next to its code; units are SI with
//! angles in radians (docs/PAPER.md §4).
//!
//! Errors are sampled at the physics instants `t_k = k·dt`, `k = 0..N−1` (the instant before
//! each step), from the true state: attitude against the commanded `φd, θd`, yaw and position
//! against the reference.

use serde::{Deserialize, Serialize};

use super::spectrum::band_power;
use crate::error::{positive, ControlError};

/// `ISE = ∫ e² dt ≈ Σ_k e_k² dt`: the rectangle rule, i.e. the exact integral of the
/// sample-and-hold error that the discrete controller acts on (what a fixed-step simulation
/// summing `e²·dt` reports). On a 5 rad yaw step with λ ≈ 186 the trapezoidal rule would give
/// ~7 % less (it drops half of the first sample, `e0² dt/2`).
pub fn ise(e: &[f64], dt: f64) -> f64 {
    e.iter().map(|x| x * x).sum::<f64>() * dt
}

/// `MSE = mean(e_k²)` over the samples.
pub fn mse(e: &[f64]) -> f64 {
    if e.is_empty() {
        return 0.0;
    }
    e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64
}

/// `IAE = ∫ |e| dt ≈ Σ_k |e_k| dt`.
pub fn iae(e: &[f64], dt: f64) -> f64 {
    e.iter().map(|x| x.abs()).sum::<f64>() * dt
}

/// Largest `|e_k|`.
pub fn max_abs(e: &[f64]) -> f64 {
    e.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Step-response figures of an error signal.
///
/// The step is the initial error `e0 = e(0)` (for a set-point step from rest, minus the step
/// size), the normalised response `ρ(t) = 1 − e(t)/e0` runs from 0 to 1. This reads the same on
/// trajectories (the response to the initial offset); with `e0 = 0` there is no step and all three
/// figures are 0.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StepMetrics {
    /// `e0`.
    pub initial_error: f64,
    /// `Mp = max(0, max_t ρ − 1)`: the largest error of the opposite sign to `e0`, as a
    /// fraction of the step (docs/PAPER.md §4's reading).
    pub overshoot: f64,
    /// 2 % settling time, s: the (interpolated) time after which `|e| ≤ band·|e0|` for the rest
    /// of the flight; the flight's length if it ends outside the band.
    pub settling_time: f64,
    /// 10–90 % rise time, s (first crossings of ρ = 0.1 and 0.9, interpolated); `None` if ρ
    /// never reaches 0.9.
    pub rise_time: Option<f64>,
}

/// Step metrics of `e` sampled every `dt`, settling band `band` (0.02 for 2 %).
pub fn step_metrics(e: &[f64], dt: f64, band: f64) -> StepMetrics {
    let Some(&e0) = e.first() else {
        return StepMetrics::default();
    };
    if e0.abs() < 1e-12 || !e0.is_finite() {
        return StepMetrics {
            initial_error: e0,
            ..Default::default()
        };
    }
    let rho = |x: f64| 1.0 - x / e0;
    let overshoot = e.iter().fold(0.0f64, |m, &x| m.max(rho(x) - 1.0));

    let limit = band * e0.abs();
    let settling_time = match e.iter().rposition(|x| x.abs() > limit || x.is_nan()) {
        None => 0.0,
        Some(k) if k + 1 == e.len() => e.len() as f64 * dt,
        Some(k) => {
            let (a, b) = (e[k].abs(), e[k + 1].abs());
            let frac = if a > b {
                ((a - limit) / (a - b)).clamp(0.0, 1.0)
            } else {
                1.0
            };
            (k as f64 + frac) * dt
        }
    };

    let crossing = |level: f64| -> Option<f64> {
        let k = e.iter().position(|&x| rho(x) >= level)?;
        if k == 0 {
            return Some(0.0);
        }
        let (a, b) = (rho(e[k - 1]), rho(e[k]));
        Some((k as f64 - 1.0 + (level - a) / (b - a)) * dt)
    };
    let rise_time = match (crossing(0.1), crossing(0.9)) {
        (Some(t10), Some(t90)) => Some(t90 - t10),
        _ => None,
    };
    StepMetrics {
        initial_error: e0,
        overshoot,
        settling_time,
        rise_time,
    }
}

/// Metrics of one error channel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ChannelMetrics {
    /// [`ise`], unit² · s.
    pub ise: f64,
    /// [`mse`], unit².
    pub mse: f64,
    /// [`iae`], unit · s.
    pub iae: f64,
    /// [`max_abs`], in the channel's unit.
    pub max_abs: f64,
    /// `|e|` at the last sample.
    pub final_abs: f64,
    /// Step-response figures.
    pub step: StepMetrics,
}

impl ChannelMetrics {
    /// The metrics of `e` sampled every `dt`, s, settling band `band` (0.02 for 2 %).
    pub fn of(e: &[f64], dt: f64, band: f64) -> Self {
        Self {
            ise: ise(e, dt),
            mse: mse(e),
            iae: iae(e, dt),
            max_abs: max_abs(e),
            final_abs: e.last().map_or(0.0, |x| x.abs()),
            step: step_metrics(e, dt, band),
        }
    }
}

/// `CF1 = 10 ISE_φ + 10 ISE_θ + ISE_ψ + Σ_{x,y,z} (ISE + 0.5 Mp + 0.3 ts)` (eq 52), with `Mp` a
/// fraction and `ts` the 2 % settling time in s (docs/PAPER.md §4).
pub fn cf1(ch: &[ChannelMetrics; 6]) -> f64 {
    let att = 10.0 * ch[0].ise + 10.0 * ch[1].ise + ch[2].ise;
    let pos: f64 = ch[3..]
        .iter()
        .map(|c| c.ise + 0.5 * c.step.overshoot + 0.3 * c.step.settling_time)
        .sum();
    att + pos
}

/// `CF2 = Σ_i MSE_i` over the six channels (eq 53).
pub fn cf2(ch: &[ChannelMetrics; 6]) -> f64 {
    ch.iter().map(|c| c.mse).sum()
}

/// Performance improvement of `a` over `b`: `PI = (1 − a/b)·100 %` (positive when `a` is
/// lower, i.e. better, than `b`).
pub fn performance_improvement(a: f64, b: f64) -> f64 {
    (1.0 - a / b) * 100.0
}

/// Total variation per second `Σ_k |u_{k+1} − u_k| / ((N−1) dt)`: how much the signal moves,
/// whatever its frequency. A sine of amplitude A and frequency f gives `4Af`.
pub fn total_variation_rate(u: &[f64], dt: f64) -> f64 {
    if u.len() < 2 {
        return 0.0;
    }
    let tv: f64 = u.windows(2).map(|w| (w[1] - w[0]).abs()).sum();
    tv / ((u.len() - 1) as f64 * dt)
}

/// Content of `u` above `cutoff_hz`: `(share, rms)` where `share` is the fraction of the
/// mean-removed signal's power above the cut-off and `rms` the RMS of that part (units of `u`).
/// From a Hann-windowed periodogram of the signal zero-padded to a power of two (the window's
/// 3/8 power loss compensated); a constant signal gives (0, 0).
pub fn high_frequency_content(u: &[f64], dt: f64, cutoff_hz: f64) -> (f64, f64) {
    let (above, total) = band_power(u, dt, cutoff_hz);
    let share = if total > 0.0 { above / total } else { 0.0 };
    (share, above.sqrt())
}

/// `∫ u² dt ≈ Σ u_k² dt` (control energy, units of u²·s).
pub fn energy(u: &[f64], dt: f64) -> f64 {
    ise(u, dt)
}

/// Settings of the metrics.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MetricOptions {
    /// Settling band as a fraction of the step (0.02).
    pub settle_band: f64,
    /// Chattering figures; `None` skips them (and their FFTs), e.g. inside a tuner.
    pub chattering: Option<ChatteringOptions>,
}

impl Default for MetricOptions {
    fn default() -> Self {
        Self {
            settle_band: 0.02,
            chattering: Some(ChatteringOptions::default()),
        }
    }
}

impl MetricOptions {
    /// CF1/CF2 and the per-channel figures only.
    pub fn cheap() -> Self {
        Self {
            chattering: None,
            ..Default::default()
        }
    }

    /// Checks the settling band and chattering settings (fields named `metrics.*`).
    pub fn validate(&self) -> Result<(), ControlError> {
        positive("metrics.settle_band", self.settle_band)?;
        if let Some(c) = &self.chattering {
            positive("metrics.chattering.cutoff_hz", c.cutoff_hz)?;
            crate::error::non_negative("metrics.chattering.skip", c.skip)?;
        }
        Ok(())
    }
}

/// Where and how chattering is measured.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ChatteringOptions {
    /// Cut-off frequency, Hz. 50 Hz: above the closed-loop bandwidths of every loop here
    /// (λ ≤ 213 rad/s ≈ 34 Hz) and well below the 500 Hz Nyquist frequency where a
    /// sign law switches.
    pub cutoff_hz: f64,
    /// Seconds skipped at the start: the set-point step's transient has a broad spectrum that is
    /// the same for every law and is not chattering.
    pub skip: f64,
}

impl Default for ChatteringOptions {
    fn default() -> Self {
        Self {
            cutoff_hz: 50.0,
            skip: 2.0,
        }
    }
}

/// Figures of the four applied controls `[U1, U2, U3, U4]` (N, N, N, N·m) and of the rotor speeds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ControlMetrics {
    /// `max |U|` over the flight.
    pub peak: [f64; 4],
    /// `∫ U² dt`.
    pub energy: [f64; 4],
    /// Total variation per second of each `U` over the chattering window.
    pub total_variation_rate: [f64; 4],
    /// Share of each `U`'s power above the cut-off over the chattering window.
    pub hf_share: [f64; 4],
    /// RMS of each `U` above the cut-off over the chattering window.
    pub hf_rms: [f64; 4],
    /// RMS of each rotor speed above the cut-off over the chattering window, rad/s.
    pub rotor_hf_rms: [f64; 4],
}

/// Every metric of a flight.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FlightMetrics {
    /// Per channel `[φ, θ, ψ, x, y, z]`.
    pub channels: [ChannelMetrics; 6],
    /// Control effort and chattering of the inputs.
    pub control: ControlMetrics,
    /// Largest rotor speed applied, rad/s.
    pub rotor_peak: f64,
    /// The paper's cost CF1 ([`cf1`]).
    pub cf1: f64,
    /// The paper's cost CF2 ([`cf2`]).
    pub cf2: f64,
    /// See [`chattering_index`]; 0 when the chattering figures are off.
    pub chattering_index: f64,
    /// Seconds of flight the metrics cover.
    pub duration: f64,
}

impl FlightMetrics {
    /// Metrics from error channels, applied wrench and rotor speeds sampled every `dt`.
    pub fn compute(
        errors: &[Vec<f64>; 6],
        wrench: &[Vec<f64>; 4],
        rotor_speeds: &[Vec<f64>; 4],
        dt: f64,
        opts: &MetricOptions,
    ) -> Self {
        let channels =
            std::array::from_fn(|i| ChannelMetrics::of(&errors[i], dt, opts.settle_band));
        let mut control = ControlMetrics::default();
        for (c, u) in wrench.iter().enumerate() {
            control.peak[c] = max_abs(u);
            control.energy[c] = energy(u, dt);
        }
        let mut index = 0.0;
        if let Some(ch) = &opts.chattering {
            let start = ((ch.skip / dt).round() as usize).min(wrench[0].len());
            for c in 0..4 {
                let u = &wrench[c][start..];
                control.total_variation_rate[c] = total_variation_rate(u, dt);
                let (share, rms) = high_frequency_content(u, dt, ch.cutoff_hz);
                control.hf_share[c] = share;
                control.hf_rms[c] = rms;
                control.rotor_hf_rms[c] =
                    high_frequency_content(&rotor_speeds[c][start..], dt, ch.cutoff_hz).1;
            }
            index = chattering_index(&control);
        }
        Self {
            cf1: cf1(&channels),
            cf2: cf2(&channels),
            channels,
            control,
            rotor_peak: rotor_speeds.iter().map(|w| max_abs(w)).fold(0.0, f64::max),
            chattering_index: index,
            duration: errors[0].len() as f64 * dt,
        }
    }

    /// ISE per channel.
    pub fn ise(&self) -> [f64; 6] {
        self.channels.map(|c| c.ise)
    }

    /// MSE per channel.
    pub fn mse(&self) -> [f64; 6] {
        self.channels.map(|c| c.mse)
    }
}

/// The chattering index, rad/s: the mean over the four rotors of the RMS of the rotor speed's
/// content above the cut-off (50 Hz), after the first 2 s ([`ChatteringOptions`]).
///
/// Why rotor speeds: the four wrench components have different units and scales, while a rotor
/// speed is what the motors must follow; a ripple of a few rad/s at hundreds of Hz is what
/// chattering costs in a real vehicle (heat, wear, vibration). In ideal actuation the speeds are
/// those behind the wrench (inverse mixing). Why the window: the initial set-point step's
/// transient has high-frequency content that is the same for every law. With the paper's sign
/// law the index is O(10 rad/s) (the sign term switching at the 500 Hz Nyquist rate); smooth laws
/// give ~0 once on the surface.
pub fn chattering_index(c: &ControlMetrics) -> f64 {
    c.rotor_hf_rms.iter().sum::<f64>() / 4.0
}

/// One number per channel `φ, θ, ψ, x, y, z` (rad or m based, as the metric).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Channels {
    /// Roll `φ` (rad based).
    pub phi: f64,
    /// Pitch `θ` (rad based).
    pub theta: f64,
    /// Yaw `ψ` (rad based).
    pub psi: f64,
    /// Position `x` (m based).
    pub x: f64,
    /// Position `y` (m based).
    pub y: f64,
    /// Altitude `z` (m based).
    pub z: f64,
}

impl From<[f64; 6]> for Channels {
    fn from(v: [f64; 6]) -> Self {
        let [phi, theta, psi, x, y, z] = v;
        Self {
            phi,
            theta,
            psi,
            x,
            y,
            z,
        }
    }
}

impl Channels {
    /// `[φ, θ, ψ, x, y, z]`: the inverse of `From<[f64; 6]>`.
    pub fn to_array(&self) -> [f64; 6] {
        [self.phi, self.theta, self.psi, self.x, self.y, self.z]
    }
}
