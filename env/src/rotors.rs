//! Rotor geometry: where a quadrotor's four rotors are, which way each spins, and how strong
//! each one is, relative to the vehicle's arm length and coefficients.
//!
//! The mixer ([`crate::RotorMixer`]) and its prioritised inverse are derived from a
//! [`RotorLayout`]; the aerodynamics take the hub positions from it and the gyroscopic torque
//! the spin directions. The paper's `+` frame ([`RotorLayout::plus`]) is the default.

use serde::{Deserialize, Serialize};

use crate::error::{positive, ConfigError};

/// The way a rotor turns, seen from above (body `z` up).
///
/// A rotor turning clockwise pushes the body counter-clockwise: its drag moment on the body
/// is `+d ω²` about `z`, and it enters the net rotor speed `Ω_r` of the gyroscopic torque
/// with `+ω` (rotors 1 and 3 of the paper).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Spin {
    /// Clockwise seen from above: yaw moment `+d ω²`.
    Cw,
    /// Counter-clockwise seen from above: yaw moment `−d ω²`.
    Ccw,
}

impl Spin {
    /// `+1` for clockwise, `−1` for counter-clockwise: the sign of the rotor's yaw moment.
    pub fn sign(self) -> f64 {
        match self {
            Spin::Cw => 1.0,
            Spin::Ccw => -1.0,
        }
    }
}

/// One rotor: its hub in the body's `x`-`y` plane and its strength.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rotor {
    /// Hub position `(x, y)` in units of the arm length `l` (`(1, 0)` is one arm ahead).
    pub position: [f64; 2],
    /// Which way it turns.
    pub spin: Spin,
    /// Its thrust coefficient over the vehicle's `b` (1 for identical rotors).
    #[serde(default = "one")]
    pub thrust_scale: f64,
    /// Its drag-moment coefficient over the vehicle's `d` (1 for identical rotors).
    #[serde(default = "one")]
    pub torque_scale: f64,
}

fn one() -> f64 {
    1.0
}

impl Rotor {
    /// An identical rotor at `position` (units of `l`) spinning `spin`.
    pub const fn new(position: [f64; 2], spin: Spin) -> Self {
        Self {
            position,
            spin,
            thrust_scale: 1.0,
            torque_scale: 1.0,
        }
    }
}

/// The four rotors of a quadrotor.
///
/// ```
/// use quadsmc_env::rotors::RotorLayout;
/// let x = RotorLayout::x();
/// // Each arm of the X frame is at 45°: its roll and pitch lever is l/√2.
/// assert!((x.rotors[0].position[0] - 0.5f64.sqrt()).abs() < 1e-15);
/// assert_eq!(RotorLayout::default(), RotorLayout::plus());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorLayout {
    /// The rotors, in the order of the rotor-speed vector `[ω1, ω2, ω3, ω4]`.
    pub rotors: [Rotor; 4],
}

impl Default for RotorLayout {
    fn default() -> Self {
        Self::plus()
    }
}

/// The named layouts.
pub const LAYOUTS: [&str; 2] = ["plus", "x"];

impl RotorLayout {
    /// The paper's `+` frame: rotor 1 on `+x`, 2 on `−y`, 3 on `−x`, 4 on `+y` (clockwise seen
    /// from above); 1 and 3 turn clockwise, 2 and 4 counter-clockwise (eq 24).
    pub const fn plus() -> Self {
        // Exact zeros and ones: the mixer's arithmetic then is eq 24's, bit for bit.
        Self {
            rotors: [
                Rotor::new([1.0, 0.0], Spin::Cw),
                Rotor::new([0.0, -1.0], Spin::Ccw),
                Rotor::new([-1.0, 0.0], Spin::Cw),
                Rotor::new([0.0, 1.0], Spin::Ccw),
            ],
        }
    }

    /// The `X` frame: the `+` frame turned by 45°, rotor 1 front-right, 2 back-right, 3
    /// back-left, 4 front-left; 1 and 3 turn clockwise. Every rotor acts on roll and pitch with
    /// the lever `l/√2`.
    pub const fn x() -> Self {
        const H: f64 = std::f64::consts::FRAC_1_SQRT_2;
        Self {
            rotors: [
                Rotor::new([H, -H], Spin::Cw),
                Rotor::new([-H, -H], Spin::Ccw),
                Rotor::new([-H, H], Spin::Cw),
                Rotor::new([H, H], Spin::Ccw),
            ],
        }
    }

    /// The layout called `name` ([`LAYOUTS`]).
    pub fn named(name: &str) -> Result<Self, ConfigError> {
        match name {
            "plus" | "+" => Ok(Self::plus()),
            "x" | "X" => Ok(Self::x()),
            _ => Err(ConfigError::unknown("rotor layout", name, &LAYOUTS)),
        }
    }

    /// Spin signs `[±1; 4]` (`+1` clockwise).
    pub fn spin_signs(&self) -> [f64; 4] {
        self.rotors.map(|r| r.spin.sign())
    }

    /// Net rotor speed `Ω_r = Σ ±ω_i` (clockwise `+`) behind the rotor gyroscopic torque; for
    /// the paper's frame `ω1 − ω2 + ω3 − ω4`, with its arithmetic.
    #[inline]
    pub fn net_rotor_speed(&self, w: [f64; 4]) -> f64 {
        dot(&self.spin_signs(), &w, IN_ORDER)
    }

    /// Hub positions in metres for arm length `l`.
    pub fn hubs(&self, l: f64) -> [[f64; 2]; 4] {
        self.rotors.map(|r| [l * r.position[0], l * r.position[1]])
    }

    /// The dimensionless allocation matrix `G`: `[U1/b, U2/b, U3/b, U4/d] = G [ω1², .., ω4²]`,
    /// rows thrust, roll moment over `l`, pitch moment over `l`, yaw moment.
    pub fn shape(&self) -> [[f64; 4]; 4] {
        let r = &self.rotors;
        [
            r.map(|r| r.thrust_scale),
            r.map(|r| r.thrust_scale * r.position[1]),
            r.map(|r| -(r.thrust_scale * r.position[0])),
            r.map(|r| r.torque_scale * r.spin.sign()),
        ]
    }

    /// Checks the layout (fields named under `field`, e.g. `params.rotors`): finite positions
    /// within 10 arm lengths, positive rotor scales, an allocation that can be inverted (thrust,
    /// roll, pitch and yaw each reachable: not all rotors on one line, spins not all alike) and
    /// a hover with every rotor turning.
    pub fn validate(&self, field: &str) -> Result<(), ConfigError> {
        for (i, r) in self.rotors.iter().enumerate() {
            for (k, v) in r.position.iter().enumerate() {
                let name = format!("{field}.rotors[{i}].position[{k}]");
                crate::error::finite(&name, *v)?;
                crate::limits::real_at_most(&name, v.abs(), 10.0)?;
            }
            positive(&format!("{field}.rotors[{i}].thrust_scale"), r.thrust_scale)?;
            positive(&format!("{field}.rotors[{i}].torque_scale"), r.torque_scale)?;
            crate::limits::real_at_most(
                &format!("{field}.rotors[{i}].thrust_scale"),
                r.thrust_scale,
                1e3,
            )?;
            crate::limits::real_at_most(
                &format!("{field}.rotors[{i}].torque_scale"),
                r.torque_scale,
                1e3,
            )?;
        }
        let shape = self.shape();
        let inverse = invert(&shape).ok_or_else(|| {
            ConfigError::invalid(
                format!("{field}.rotors"),
                "give a singular allocation: thrust, roll, pitch and yaw cannot all be set \
                 independently (rotors on one line or on one side, or all turning the same way)",
            )
        })?;
        if let Some(i) = (0..4).find(|&i| inverse[i][0] <= 0.0) {
            return Err(ConfigError::invalid(
                format!("{field}.rotors"),
                format!(
                    "cannot hover: pure thrust needs rotor {} to push down (the rotors must \
                     surround the centre of mass)",
                    i + 1
                ),
            ));
        }
        Ok(())
    }
}

/// `Σ_k c[k] x[k]` over the non-zero `c[k]` in `order`, starting from the first term (so a
/// `+` frame's sums of ±1 terms are eq 24's sums, bit for bit).
#[inline]
pub(crate) fn dot(c: &[f64; 4], x: &[f64; 4], order: [usize; 4]) -> f64 {
    let mut acc: Option<f64> = None;
    for k in order {
        if c[k] != 0.0 {
            let term = c[k] * x[k];
            acc = Some(acc.map_or(term, |a| a + term));
        }
    }
    acc.unwrap_or(0.0)
}

/// The natural order of the four rotors.
pub(crate) const IN_ORDER: [usize; 4] = [0, 1, 2, 3];

/// The inverse of a 4×4 matrix by Gauss–Jordan elimination with partial pivoting; `None` when
/// it is singular or too badly conditioned to allocate with (a pivot below `1e-9` of the
/// largest entry).
///
/// For the `+` frame's matrix of zeros and ±1 every step is exact, so the inverse is the
/// closed form of eq 24's (entries ±1/4, ±1/2).
pub(crate) fn invert(m: &[[f64; 4]; 4]) -> Option<[[f64; 4]; 4]> {
    let scale = m.iter().flatten().fold(0.0f64, |acc, v| acc.max(v.abs()));
    if !(scale.is_finite() && scale > 0.0) {
        return None;
    }
    let mut a = *m;
    let mut inv = [[0.0; 4]; 4];
    for (i, row) in inv.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for col in 0..4 {
        let pivot = (col..4).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() < 1e-9 * scale {
            return None;
        }
        a.swap(col, pivot);
        inv.swap(col, pivot);
        let p = a[col][col];
        for k in 0..4 {
            a[col][k] /= p;
            inv[col][k] /= p;
        }
        for r in 0..4 {
            if r != col && a[r][col] != 0.0 {
                let f = a[r][col];
                for k in 0..4 {
                    a[r][k] -= f * a[col][k];
                    inv[r][k] -= f * inv[col][k];
                }
            }
        }
    }
    Some(inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plus_inverse_is_the_closed_form_exactly() {
        let inv = invert(&RotorLayout::plus().shape()).unwrap();
        let expect = [
            [0.25, 0.0, -0.5, 0.25],
            [0.25, -0.5, 0.0, -0.25],
            [0.25, 0.0, 0.5, 0.25],
            [0.25, 0.5, 0.0, -0.25],
        ];
        assert_eq!(inv, expect);
    }

    #[test]
    fn bad_layouts_are_refused_naming_the_field() {
        let mut one_side = RotorLayout::plus();
        for r in &mut one_side.rotors {
            r.position[0] = r.position[0].abs() + 0.5;
        }
        let e = one_side.validate("vehicle").unwrap_err().to_string();
        assert!(e.contains("vehicle.rotors"), "{e}");
        let mut same_spin = RotorLayout::x();
        for r in &mut same_spin.rotors {
            r.spin = Spin::Cw;
        }
        let e = same_spin.validate("vehicle").unwrap_err().to_string();
        assert!(e.contains("singular"), "{e}");
        let mut nan = RotorLayout::x();
        nan.rotors[2].position[1] = f64::NAN;
        let e = nan.validate("vehicle").unwrap_err().to_string();
        assert!(e.contains("vehicle.rotors[2].position[1]"), "{e}");
        let mut weak = RotorLayout::x();
        weak.rotors[1].thrust_scale = 0.0;
        let e = weak.validate("vehicle").unwrap_err().to_string();
        assert!(e.contains("vehicle.rotors[1].thrust_scale"), "{e}");
        assert!(RotorLayout::plus().validate("v").is_ok());
        assert!(RotorLayout::x().validate("v").is_ok());
    }
}
