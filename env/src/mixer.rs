//! The rotor mixer: eq 24 of the paper for any quadrotor layout, and its inverse.

use serde::{Deserialize, Serialize};

use crate::rotors::invert;

use crate::params::QuadParams;

/// The four inputs `[U1, U2, U3, U4]`: total thrust (N), roll and pitch moments over the arm
/// length `l` (N, applied as torques `l U2`, `l U3`) and yaw moment (N·m).
pub type Wrench = [f64; 4];

/// Maps rotor speeds to the inputs `[U1..U4]` and back, for the vehicle's
/// [`RotorLayout`](crate::rotors::RotorLayout): `U = diag(b, b, b, d) G ω²` with `G` the
/// layout's [shape](crate::rotors::RotorLayout::shape). For the paper's `+` frame this is eq 24:
/// `U1 = b Σω²`, `U2 = b(ω4² − ω2²)`, `U3 = b(ω3² − ω1²)`, `U4 = d(ω1² − ω2² + ω3² − ω4²)`, with
/// the same arithmetic.
///
/// ```
/// use quadsmc_env::{QuadParams, RotorMixer};
/// let mixer = RotorMixer::new(&QuadParams::default());
/// let u = mixer.wrench([300.0, 250.0, 260.0, 240.0]);
/// let w = mixer.rotor_speeds(u, f64::INFINITY);
/// assert!((w[0] - 300.0).abs() < 1e-9);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RotorMixer {
    /// The factor of each input: `[b, b, b, d]`.
    scale: [f64; 4],
    /// `G`, row `j` the input `U_j / scale_j` per squared rotor speed.
    shape: [[f64; 4]; 4],
    /// `G⁻¹`: `ω_i² = Σ_j inverse[i][j] U_j / scale_j`.
    inverse: [[f64; 4]; 4],
    /// The columns of `G⁻¹` as `weight_j · pattern[j]`, the largest |entry| of a pattern 1: how
    /// the rotors move for pure thrust, roll, pitch and yaw.
    weight: [f64; 4],
    pattern: [[f64; 4]; 4],
    /// Spin signs, `+1` clockwise.
    spin: [f64; 4],
}

use crate::rotors::{dot, IN_ORDER};

/// Thrust, yaw, roll, pitch: eq 24's inverse sums in this order.
const INVERSE_ORDER: [usize; 4] = [0, 3, 1, 2];

impl RotorMixer {
    /// The mixer of vehicle `params` (its `b`, `d` and rotor layout, which
    /// [`QuadParams::validate`] has checked invertible).
    pub fn new(params: &QuadParams) -> Self {
        let shape = params.rotors.shape();
        // A layout that cannot be inverted is refused by validation before a mixer is made;
        // zeros keep an unvalidated one finite.
        let inverse = invert(&shape).unwrap_or([[0.0; 4]; 4]);
        let mut weight = [0.0; 4];
        let mut pattern = [[0.0; 4]; 4];
        for j in 0..4 {
            let w = (0..4).fold(0.0f64, |m, i| m.max(inverse[i][j].abs()));
            weight[j] = w;
            for i in 0..4 {
                pattern[j][i] = if w > 0.0 { inverse[i][j] / w } else { 0.0 };
            }
        }
        Self {
            scale: [params.b, params.b, params.b, params.d],
            shape,
            inverse,
            weight,
            pattern,
            spin: params.rotors.spin_signs(),
        }
    }

    /// `[U1, U2, U3, U4]` from rotor speeds.
    #[inline]
    pub fn wrench(&self, w: [f64; 4]) -> Wrench {
        let s = w.map(|x| x * x);
        std::array::from_fn(|j| self.scale[j] * dot(&self.shape[j], &s, IN_ORDER))
    }

    /// The squared rotor speeds that produce `u` exactly (may be negative: unreachable).
    #[inline]
    pub fn squared_speeds(&self, u: Wrench) -> [f64; 4] {
        let v: [f64; 4] = std::array::from_fn(|j| u[j] / self.scale[j]);
        std::array::from_fn(|i| dot(&self.inverse[i], &v, INVERSE_ORDER))
    }

    /// Rotor speeds for `u`, each clamped to `[0, omega_max]` (a negative square is taken as 0).
    #[inline]
    pub fn rotor_speeds(&self, u: Wrench, omega_max: f64) -> [f64; 4] {
        self.squared_speeds(u)
            .map(|s| s.max(0.0).sqrt().min(omega_max))
    }

    /// The rotor speeds of a hover of a vehicle of weight `weight` (N): `sqrt(m g / Σ b_i)` for
    /// identical rotors.
    pub fn hover_speeds(&self, weight: f64) -> [f64; 4] {
        self.squared_speeds([weight, 0.0, 0.0, 0.0])
            .map(|s| s.max(0.0).sqrt())
    }

    /// Rotor speeds in `[omega_min, omega_max]` for `u`, exact when `u` is reachable; otherwise
    /// the priorities of a flight controller: roll and pitch first, then thrust, then yaw (each
    /// in squared rotor speeds `s_i ∈ [ω_min², ω_max²]`). Independent clamping of each rotor
    /// ([`RotorMixer::rotor_speeds`]) instead trades thrust for torque when a moment saturates.
    ///
    /// ```
    /// use quadsmc_env::{QuadParams, RotorMixer};
    /// let m = RotorMixer::new(&QuadParams::default());
    /// // Full thrust and a roll demand: the roll moment is kept, the thrust gives way.
    /// let u = m.wrench(m.prioritised_speeds([100.0, 1.0, 0.0, 0.0], 0.0, 400.0));
    /// assert!((u[1] - 1.0).abs() < 1e-9);
    /// ```
    pub fn prioritised_speeds(&self, u: Wrench, omega_min: f64, omega_max: f64) -> [f64; 4] {
        let s_min = omega_min * omega_min;
        let s_max = omega_max * omega_max;
        let span = s_max - s_min;
        let finite = |x: f64| if x.is_finite() { x } else { 0.0 };
        // Roll and pitch: each mode alone may use the whole range; together they are scaled
        // down, keeping their ratio, when they would not fit.
        let mut att = [0.0; 4];
        for j in [1, 2] {
            let p = &self.pattern[j];
            let range = p.iter().fold(f64::MIN, |a, &x| a.max(x))
                - p.iter().fold(f64::MAX, |a, &x| a.min(x));
            let limit = span / range;
            let mode = finite(self.weight[j] * u[j] / self.scale[j]).clamp(-limit, limit);
            for (a, &pi) in att.iter_mut().zip(p) {
                if pi != 0.0 {
                    *a = if *a == 0.0 { mode * pi } else { *a + mode * pi };
                }
            }
        }
        let (lo, hi) = att
            .iter()
            .fold((f64::MAX, f64::MIN), |(l, h), &a| (l.min(a), h.max(a)));
        if hi - lo > span {
            let k = span / (hi - lo);
            att = att.map(|a| a * k);
        }
        // The thrust moves to the nearest value that leaves them room.
        let h = &self.pattern[0];
        let mut lower = f64::MIN;
        let mut upper = f64::MAX;
        for i in 0..4 {
            lower = lower.max((s_min - att[i]) / h[i]);
            upper = upper.min((s_max - att[i]) / h[i]);
        }
        let target = self.weight[0] * finite(u[0] / self.scale[0]);
        let base = if lower <= upper {
            target.clamp(lower, upper)
        } else {
            0.5 * (lower + upper)
        };
        let mut s: [f64; 4] = std::array::from_fn(|i| base * h[i] + att[i]);
        // Yaw takes what room is left.
        let y = &self.pattern[3];
        let (mut up, mut down) = (f64::MAX, f64::MAX);
        for i in 0..4 {
            if y[i] > 0.0 {
                up = up.min((s_max - s[i]) / y[i]);
                down = down.min((s[i] - s_min) / y[i]);
            } else if y[i] < 0.0 {
                up = up.min((s[i] - s_min) / -y[i]);
                down = down.min((s_max - s[i]) / -y[i]);
            }
        }
        let yaw = finite(self.weight[3] * u[3] / self.scale[3]).clamp(-down.max(0.0), up.max(0.0));
        for i in 0..4 {
            if y[i] != 0.0 {
                s[i] += yaw * y[i];
            }
        }
        s.map(|x| x.clamp(s_min, s_max).sqrt())
    }

    /// Net rotor speed `Ω_r = Σ ±ω_i` (clockwise `+`) behind the rotor gyroscopic torque; for
    /// the paper's frame `ω1 − ω2 + ω3 − ω4`.
    #[inline]
    pub fn net_rotor_speed(&self, w: [f64; 4]) -> f64 {
        dot(&self.spin, &w, IN_ORDER)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotors::RotorLayout;

    /// Eq 24 and its inverse as the paper writes them: the general mixer must match them bit
    /// for bit on the `+` frame.
    fn eq24(b: f64, d: f64, w: [f64; 4]) -> Wrench {
        let s = w.map(|x| x * x);
        [
            b * (s[0] + s[1] + s[2] + s[3]),
            b * (s[3] - s[1]),
            b * (s[2] - s[0]),
            d * (s[0] - s[1] + s[2] - s[3]),
        ]
    }

    fn eq24_inverse(b: f64, d: f64, u: Wrench) -> [f64; 4] {
        let (a, bb, c, dd) = (u[0] / b, u[1] / b, u[2] / b, u[3] / d);
        [
            0.25 * (a + dd) - 0.5 * c,
            0.25 * (a - dd) - 0.5 * bb,
            0.25 * (a + dd) + 0.5 * c,
            0.25 * (a - dd) + 0.5 * bb,
        ]
    }

    /// The `+` frame's prioritised allocation as it was written before layouts were general.
    fn eq24_prioritised(b: f64, d: f64, u: Wrench, omega_max: f64) -> [f64; 4] {
        let s_max = omega_max * omega_max;
        let finite = |x: f64| if x.is_finite() { x } else { 0.0 };
        let roll = finite(0.5 * u[1] / b).clamp(-0.5 * s_max, 0.5 * s_max);
        let pitch = finite(0.5 * u[2] / b).clamp(-0.5 * s_max, 0.5 * s_max);
        let att = roll.abs().max(pitch.abs());
        let base = (0.25 * finite(u[0] / b)).clamp(att, s_max - att);
        let mut s = [base - pitch, base - roll, base + pitch, base + roll];
        let up = (s_max - s[0])
            .min(s_max - s[2])
            .min(s[1])
            .min(s[3])
            .max(0.0);
        let down = s[0].min(s[2]).min(s_max - s[1]).min(s_max - s[3]).max(0.0);
        let yaw = finite(0.25 * u[3] / d).clamp(-down, up);
        s[0] += yaw;
        s[2] += yaw;
        s[1] -= yaw;
        s[3] -= yaw;
        s.map(|x| x.clamp(0.0, s_max).sqrt())
    }

    #[test]
    fn plus_frame_is_eq24_bit_for_bit() {
        let p = QuadParams::default();
        let m = RotorMixer::new(&p);
        let mut x = 0.123_f64;
        for _ in 0..2000 {
            let mut next = || {
                x = (x * 9301.0 + 49297.0) % 233280.0;
                x / 233280.0
            };
            let w = [0.0; 4].map(|_| 500.0 * next());
            assert_eq!(m.wrench(w), eq24(p.b, p.d, w));
            let u = [
                20.0 * next(),
                next() - 0.5,
                next() - 0.5,
                0.01 * (next() - 0.5),
            ];
            assert_eq!(m.squared_speeds(u), eq24_inverse(p.b, p.d, u));
            // Within reach and far beyond it (thrust, moments, yaw saturating).
            for k in [1.0f64, 30.0, 400.0] {
                let big = [u[0] * k.min(30.0), u[1] * k, u[2] * k, u[3] * k];
                assert_eq!(
                    m.prioritised_speeds(big, 0.0, 400.0),
                    eq24_prioritised(p.b, p.d, big, 400.0),
                    "{big:?}"
                );
            }
            assert_eq!(m.net_rotor_speed(w), w[0] - w[1] + w[2] - w[3], "{w:?}");
        }
    }

    #[test]
    fn inverse_is_exact() {
        for layout in [RotorLayout::plus(), RotorLayout::x()] {
            let p = QuadParams {
                rotors: layout,
                ..Default::default()
            };
            let m = RotorMixer::new(&p);
            let u = [7.0, 0.1, -0.2, 0.003];
            let back = m.wrench(m.rotor_speeds(u, f64::INFINITY));
            for i in 0..4 {
                assert!((back[i] - u[i]).abs() < 1e-9 * u[i].abs().max(1.0), "{i}");
            }
            let pr = m.wrench(m.prioritised_speeds(u, 0.0, 1e4));
            for i in 0..4 {
                assert!((pr[i] - u[i]).abs() < 1e-9 * u[i].abs().max(1.0), "{i}");
            }
        }
    }

    #[test]
    fn hover_speeds_are_equal() {
        let p = QuadParams::default();
        let m = RotorMixer::new(&p);
        let w = m.rotor_speeds([p.m * p.g, 0.0, 0.0, 0.0], f64::INFINITY);
        for wi in w {
            assert!((wi - p.hover_rotor_speed()).abs() < 1e-9);
        }
    }

    #[test]
    fn clamping() {
        let m = RotorMixer::new(&QuadParams::default());
        let w = m.rotor_speeds([100.0, 0.0, 0.0, 0.0], 400.0);
        assert_eq!(w, [400.0; 4]);
        let w = m.rotor_speeds([-1.0, 0.0, 0.0, 0.0], 400.0);
        assert_eq!(w, [0.0; 4]);
    }

    #[test]
    fn prioritised_keeps_roll_and_idle_on_an_x_frame() {
        let p = QuadParams {
            rotors: RotorLayout::x(),
            ..Default::default()
        };
        let m = RotorMixer::new(&p);
        // Roll and pitch beyond reach together: both scaled alike, every rotor in range.
        let w = m.prioritised_speeds([p.m * p.g, 50.0, 50.0, 1.0], 100.0, 400.0);
        assert!(w.iter().all(|x| (100.0..=400.0).contains(x)), "{w:?}");
        let u = m.wrench(w);
        assert!((u[1] - u[2]).abs() < 1e-9 * u[1].abs(), "{u:?}");
        // A small demand is met exactly above the idle speed.
        let hover = m.hover_speeds(p.m * p.g)[0];
        let u0 = [p.m * p.g, 0.05, -0.02, 0.001];
        let w = m.prioritised_speeds(u0, 0.5 * hover, 400.0);
        let u = m.wrench(w);
        for i in 0..4 {
            assert!((u[i] - u0[i]).abs() < 1e-9, "{u:?}");
        }
    }
}
