//! The cascade between the position loops and the attitude loops (eqs 26–27, docs/PAPER.md §2).
//!
//! The x, y, z loops produce force components `Ux, Uy, Uz`; eq 27 turns them into roll and
//! pitch set-points for the attitude loops and `Uz` into the thrust `U1`.

use serde::{Deserialize, Serialize};

use crate::error::{positive, ControlError};

/// How the thrust `U1` follows from the z loop's `Uz`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ThrustMode {
    /// `U1 = Uz`, as the paper writes (eq 26); may go negative in ideal actuation.
    /// **Choice** (docs/PAPER.md §2): not the force magnitude `|U|`, which stays positive when the z
    /// loop asks to descend and made S-SMC and MSMC run away upwards in an independent check.
    #[default]
    Vertical,
    /// `U1 = Uz / (cos φ cos θ)` with the measured attitude (cosine product floored at 0.2):
    /// the vertical component of the thrust is `Uz` while tilted. Sensible with rotor actuation.
    TiltCompensated,
}

/// Where the attitude loops get the set-point rates `φd', θd'` and accelerations `φd'', θd''`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SetpointRates {
    /// Zero: `e' = φ'` and no feed-forward (the common simplification).
    ///
    /// **Choice**: the `paper` presets use this. The paper does not say how it differentiates
    /// eq 27, its block diagram feeds only `φd, θd` to the attitude loops, and with the
    /// attitude loops 30–60× faster than the position loops the neglected `φd''` is a small,
    /// slowly varying disturbance that the reaching law absorbs.
    #[default]
    Zero,
    /// A critically damped second-order filter of bandwidth `bandwidth` (rad/s) on each
    /// set-point, `p'' = ω²(φd − p) − 2ω p'`, whose `p'` and `p''` are used as the rate and the
    /// acceleration (the error itself stays `φ − φd`).
    Filtered {
        /// Filter bandwidth ω, rad/s.
        bandwidth: f64,
    },
}

/// Which yaw eq 27 rotates the horizontal force demand by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Eq27Yaw {
    /// The set-point ψd, as the paper writes eq 27. Right once the yaw has converged (a fraction
    /// of a second with the paper's gains and ideal actuation).
    #[default]
    Desired,
    /// The measured ψ: the tilt points the thrust where the x/y loops ask even while the yaw is
    /// still turning. Needed when the yaw is slow (rotor-speed limits give ≈ 8 rad/s² of yaw
    /// acceleration, seconds for the 5 rad step): with ψd the horizontal loops are rotated by
    /// ψ − ψd and turn into positive feedback.
    Measured,
}

/// Options of the cascade.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct CascadeOptions {
    /// How `U1` follows from `Uz`.
    pub thrust: ThrustMode,
    /// Largest |φd|, |θd|, rad. **Choice**: `None` (no clamp) for reproduction, as the paper.
    pub tilt_limit: Option<f64>,
    /// Where the attitude loops get the set-point rates.
    pub setpoint_rates: SetpointRates,
    /// Which yaw eq 27 uses.
    pub eq27_yaw: Eq27Yaw,
}

impl CascadeOptions {
    /// The options the paper's controllers are reproduced with: `U1 = Uz`, no tilt clamp,
    /// zero set-point rates, eq 27 with ψd.
    pub fn paper() -> Self {
        Self::default()
    }

    /// For rotor-speed actuation: tilt-compensated thrust and roll/pitch set-points clamped to
    /// 0.6 rad (34°, where a thrust-to-weight of 3 still holds altitude with margin,
    /// `3 cos 0.6 ≈ 2.5`) — docs/PAPER.md §2's options — and eq 27 with the measured yaw.
    pub fn rotor() -> Self {
        Self {
            thrust: ThrustMode::TiltCompensated,
            tilt_limit: Some(0.6),
            setpoint_rates: SetpointRates::Zero,
            eq27_yaw: Eq27Yaw::Measured,
        }
    }

    /// Names of the built-in option sets, for [`CascadeOptions::by_name`].
    pub const NAMES: [&'static str; 2] = ["paper", "rotor"];

    /// A built-in option set by name: `paper` ([`CascadeOptions::paper`]) or `rotor`
    /// ([`CascadeOptions::rotor`]).
    pub fn by_name(name: &str) -> Result<Self, ControlError> {
        match name.trim().to_ascii_lowercase().as_str() {
            "paper" => Ok(Self::paper()),
            "rotor" | "rotors" => Ok(Self::rotor()),
            _ => Err(ControlError::unknown("cascade", name, &Self::NAMES)),
        }
    }

    /// The yaw for eq 27.
    #[inline]
    pub fn eq27_yaw(&self, psi_d: f64, psi: f64) -> f64 {
        match self.eq27_yaw {
            Eq27Yaw::Desired => psi_d,
            Eq27Yaw::Measured => psi,
        }
    }

    /// Checks the tilt limit and the filter bandwidth (fields named `cascade.*`).
    pub fn validate(&self) -> Result<(), ControlError> {
        if let Some(t) = self.tilt_limit {
            positive("cascade.tilt_limit", t)?;
        }
        if let SetpointRates::Filtered { bandwidth } = self.setpoint_rates {
            positive("cascade.setpoint_rates.bandwidth", bandwidth)?;
        }
        Ok(())
    }

    /// `U1` from `Uz` and the measured roll and pitch.
    #[inline]
    pub fn thrust(&self, uz: f64, phi: f64, theta: f64) -> f64 {
        match self.thrust {
            ThrustMode::Vertical => uz,
            ThrustMode::TiltCompensated => uz / (phi.cos() * theta.cos()).max(0.2),
        }
    }

    /// Applies the tilt limit, if any.
    #[inline]
    pub fn limit_tilt(&self, angle: f64) -> f64 {
        match self.tilt_limit {
            Some(t) => angle.clamp(-t, t),
            None => angle,
        }
    }
}

/// Eq 27: roll and pitch set-points `[φd, θd]` that point the thrust along `U = [Ux, Uy, Uz]` for
/// yaw `ψd`:
///
/// `φd = asin((Ux sψd − Uy cψd)/|U|)`, `θd = atan((Ux cψd + Uy sψd)/Uz)`.
///
/// Edge cases, each a **choice** so that every finite `U` gives finite set-points:
/// * the asin argument is clamped to [−1, 1]: `|Ux sψ − Uy cψ| ≤ |U|` holds exactly, and a
///   rounding excess must not give NaN;
/// * `U = 0` gives a level set-point;
/// * `Uz = 0` gives `θd = ±π/2` by the sign of the numerator (`atan(±∞)`), not NaN. The paper's
///   `atan` is kept rather than `atan2`: with `U1 = Uz` ([`ThrustMode::Vertical`]) a negative
///   `Uz` is a negative thrust, and `atan` tilts the body so that this negative thrust still
///   points the horizontal force where the x/y loops ask (`atan2` would fly upside down with a
///   positive thrust, a different cascade);
/// * if `|U|²` overflows (`|U| > 1.3e154`, or an infinite component) `U` is first divided by its
///   largest component (both set-points depend only on the direction of `U`); below that the
///   literal formulas run, bit for bit.
///
/// ```
/// use quadsmc_controllers::attitude_setpoints;
/// // Push along +x with yaw 0: pitch forward (θd > 0), no roll.
/// let [phi, theta] = attitude_setpoints([1.0, 0.0, 6.0], 0.0);
/// assert!(phi.abs() < 1e-12 && (theta - (1.0f64 / 6.0).atan()).abs() < 1e-12);
/// ```
#[inline]
pub fn attitude_setpoints(u: [f64; 3], psi_d: f64) -> [f64; 2] {
    let [mut ux, mut uy, mut uz] = u;
    let (s, c) = psi_d.sin_cos();
    let mut norm = (ux * ux + uy * uy + uz * uz).sqrt();
    if !norm.is_finite() {
        let scale = ux.abs().max(uy.abs()).max(uz.abs());
        if scale.is_finite() {
            [ux, uy, uz] = [ux / scale, uy / scale, uz / scale];
        } else {
            // An infinite component: its direction, the others count as 0.
            [ux, uy, uz] = [ux, uy, uz].map(|v| if v.is_infinite() { v.signum() } else { 0.0 });
        }
        norm = (ux * ux + uy * uy + uz * uz).sqrt();
    }
    let phi = if norm > 0.0 {
        ((ux * s - uy * c) / norm).clamp(-1.0, 1.0).asin()
    } else {
        0.0
    };
    let theta = if uz != 0.0 || ux * c + uy * s != 0.0 {
        ((ux * c + uy * s) / uz).atan()
    } else {
        0.0
    };
    [phi, theta]
}

/// The set-point filter of [`SetpointRates::Filtered`] for one angle.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SetpointFilter {
    /// Filtered set-point and its rate; `None` until the first sample.
    state: Option<(f64, f64)>,
}

impl SetpointFilter {
    /// Forgets the filter state (the next sample starts at rest).
    pub fn reset(&mut self) {
        self.state = None;
    }

    /// Feeds the raw set-point, returns `(rate, acceleration)`. Starts at rest on the first
    /// sample (no start-up transient); integrated exactly enough by semi-implicit Euler for
    /// `ω dt ≪ 1`.
    #[inline]
    pub fn update(&mut self, setpoint: f64, bandwidth: f64, dt: f64) -> (f64, f64) {
        let (p, v) = self.state.unwrap_or((setpoint, 0.0));
        let w = bandwidth;
        let a = w * w * (setpoint - p) - 2.0 * w * v;
        let v_next = v + dt * a;
        let p_next = p + dt * v_next;
        self.state = Some((p_next, v_next));
        (v, a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eq 27 gives finite set-points for every finite (and infinite) force demand; before the
    /// overflow guard a demand of 1e200 N gave a level roll set-point (|U| = ∞) and an infinite
    /// component gave NaN.
    #[test]
    fn eq27_is_finite_at_the_edges() {
        let big = 1e200;
        let cases: [([f64; 3], f64); 10] = [
            ([0.0, 0.0, 0.0], 0.3),
            ([1.0, 0.0, 0.0], 0.0),  // Uz = 0: pitch ±π/2
            ([-1.0, 0.0, 0.0], 0.0), // and the other way
            ([0.0, 1.0, 0.0], 0.0),  // Uz = 0, roll only
            ([1.0, 2.0, -3.0], 10.0),
            ([big, 0.0, big], 0.0),
            ([0.0, -big, big], 0.0),
            ([f64::MAX, f64::MAX, f64::MAX], 5.0),
            ([f64::INFINITY, 0.0, 1.0], 0.0),
            ([0.0, f64::NEG_INFINITY, f64::INFINITY], 0.0),
        ];
        for (u, psi) in cases {
            let sp = attitude_setpoints(u, psi);
            assert!(sp.iter().all(|a| a.is_finite()), "{u:?} ψ {psi}: {sp:?}");
            assert!(sp[0].abs() <= std::f64::consts::FRAC_PI_2, "{u:?}: {sp:?}");
            assert!(sp[1].abs() <= std::f64::consts::FRAC_PI_2, "{u:?}: {sp:?}");
        }
        // Only the direction counts: a huge demand gives the set-points of its unit direction.
        let a = attitude_setpoints([big, 0.0, big], 0.0);
        assert!((a[1] - std::f64::consts::FRAC_PI_4).abs() < 1e-12, "{a:?}");
        let b = attitude_setpoints([0.0, -big, big], 0.0);
        let c = attitude_setpoints([0.0, -1.0, 1.0], 0.0);
        assert!((b[0] - c[0]).abs() < 1e-12 && b[0] > 0.7, "{b:?} vs {c:?}");
        // Pure +x along yaw 0 at Uz = 0: pitch +π/2, no roll.
        let d = attitude_setpoints([1.0, 0.0, 0.0], 0.0);
        assert!(d[0].abs() < 1e-12 && (d[1] - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }
}
