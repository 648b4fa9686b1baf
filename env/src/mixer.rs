//! The rotor mixer: eq 24 of the paper and its inverse.

use serde::{Deserialize, Serialize};

use crate::params::QuadParams;

/// The four inputs `[U1, U2, U3, U4]`: total thrust (N), roll and pitch thrust differences (N,
/// applied as torques `l U2`, `l U3`) and yaw moment (N·m).
pub type Wrench = [f64; 4];

/// Maps rotor speeds to the paper's inputs (eq 24) and back. Rotor 1 on +x, 2 on −y, 3 on −x,
/// 4 on +y; 1 and 3 spin one way, 2 and 4 the other.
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
    /// Thrust coefficient `b`, N/(rad/s)².
    pub b: f64,
    /// Drag-moment coefficient `d`, N·m/(rad/s)².
    pub d: f64,
}

impl RotorMixer {
    /// The mixer of vehicle `params` (its `b` and `d`).
    pub fn new(params: &QuadParams) -> Self {
        Self {
            b: params.b,
            d: params.d,
        }
    }

    /// `[U1, U2, U3, U4]` from rotor speeds (eq 24).
    #[inline]
    pub fn wrench(&self, w: [f64; 4]) -> Wrench {
        let s = w.map(|x| x * x);
        [
            self.b * (s[0] + s[1] + s[2] + s[3]),
            self.b * (s[3] - s[1]),
            self.b * (s[2] - s[0]),
            self.d * (s[0] - s[1] + s[2] - s[3]),
        ]
    }

    /// The squared rotor speeds that produce `u` exactly (may be negative: unreachable).
    #[inline]
    pub fn squared_speeds(&self, u: Wrench) -> [f64; 4] {
        let a = u[0] / self.b;
        let bb = u[1] / self.b;
        let c = u[2] / self.b;
        let dd = u[3] / self.d;
        [
            0.25 * (a + dd) - 0.5 * c,
            0.25 * (a - dd) - 0.5 * bb,
            0.25 * (a + dd) + 0.5 * c,
            0.25 * (a - dd) + 0.5 * bb,
        ]
    }

    /// Rotor speeds for `u`, each clamped to `[0, omega_max]` (a negative square is taken as 0).
    #[inline]
    pub fn rotor_speeds(&self, u: Wrench, omega_max: f64) -> [f64; 4] {
        self.squared_speeds(u)
            .map(|s| s.max(0.0).sqrt().min(omega_max))
    }

    /// Rotor speeds in `[0, omega_max]` for `u`, exact when `u` is reachable; otherwise the
    /// priorities of a flight controller: roll and pitch first, then thrust, then yaw (each in
    /// squared rotor speeds `s_i ∈ [0, ω_max²]`). Independent clamping of each rotor
    /// ([`RotorMixer::rotor_speeds`]) instead trades thrust for torque when a moment saturates.
    ///
    /// ```
    /// use quadsmc_env::{QuadParams, RotorMixer};
    /// let m = RotorMixer::new(&QuadParams::default());
    /// // Full thrust and a roll demand: the roll moment is kept, the thrust gives way.
    /// let u = m.wrench(m.prioritised_speeds([100.0, 1.0, 0.0, 0.0], 400.0));
    /// assert!((u[1] - 1.0).abs() < 1e-9);
    /// ```
    pub fn prioritised_speeds(&self, u: Wrench, omega_max: f64) -> [f64; 4] {
        let s_max = omega_max * omega_max;
        let finite = |x: f64| if x.is_finite() { x } else { 0.0 };
        // Roll (s4 − s2 = U2/b) and pitch (s3 − s1 = U3/b) move pairs symmetrically about the mean
        // `base`; they can use at most half the range each.
        let roll = finite(0.5 * u[1] / self.b).clamp(-0.5 * s_max, 0.5 * s_max);
        let pitch = finite(0.5 * u[2] / self.b).clamp(-0.5 * s_max, 0.5 * s_max);
        let att = roll.abs().max(pitch.abs());
        // The thrust moves to the nearest value that leaves them room.
        let base = (0.25 * finite(u[0] / self.b)).clamp(att, s_max - att);
        let mut s = [base - pitch, base - roll, base + pitch, base + roll];
        // Yaw (U4 = d(s1 − s2 + s3 − s4)) adds y to rotors 1, 3 and removes it from 2, 4.
        let up = (s_max - s[0])
            .min(s_max - s[2])
            .min(s[1])
            .min(s[3])
            .max(0.0);
        let down = s[0].min(s[2]).min(s_max - s[1]).min(s_max - s[3]).max(0.0);
        let yaw = finite(0.25 * u[3] / self.d).clamp(-down, up);
        s[0] += yaw;
        s[2] += yaw;
        s[1] -= yaw;
        s[3] -= yaw;
        s.map(|x| x.clamp(0.0, s_max).sqrt())
    }

    /// Net rotor speed `Ω_r = ω1 − ω2 + ω3 − ω4` behind the rotor gyroscopic torque.
    #[inline]
    pub fn net_rotor_speed(w: [f64; 4]) -> f64 {
        w[0] - w[1] + w[2] - w[3]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_is_exact() {
        let m = RotorMixer::new(&QuadParams::default());
        let u = [7.0, 0.1, -0.2, 0.003];
        let back = m.wrench(m.rotor_speeds(u, f64::INFINITY));
        for i in 0..4 {
            assert!((back[i] - u[i]).abs() < 1e-9 * u[i].abs().max(1.0), "{i}");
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
}
