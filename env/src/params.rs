//! Physical parameters of the quadcopter (the paper's Table 1).

use serde::{Deserialize, Serialize};

use crate::error::{non_negative, positive, ConfigError};
use crate::math::DVec3;
use crate::rotors::RotorLayout;

/// The quadcopter's physical parameters, SI units (Table 1 of the paper by default).
///
/// ```
/// use quadsmc_env::QuadParams;
/// let p = QuadParams::default();
/// assert!((p.hover_rotor_speed() - 231.1).abs() < 0.5);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct QuadParams {
    /// Mass `m`, kg.
    pub m: f64,
    /// Gravity `g`, m/s². Not a property of the vehicle: parameter scaling leaves it alone.
    pub g: f64,
    /// Principal moments of inertia `Ix, Iy, Iz`, kg·m².
    pub ix: f64,
    /// `Iy`, kg·m².
    pub iy: f64,
    /// `Iz`, kg·m².
    pub iz: f64,
    /// Arm length `l`, m.
    pub l: f64,
    /// Thrust coefficient `b`, N/(rad/s)².
    pub b: f64,
    /// Drag-moment coefficient `d`, N·m/(rad/s)².
    pub d: f64,
    /// Rotor inertia `Jr`, kg·m².
    pub jr: f64,
    /// Translational drag coefficients `Kftx, Kfty, Kftz`, N/(m/s).
    pub kftx: f64,
    /// `Kfty`, N/(m/s).
    pub kfty: f64,
    /// `Kftz`, N/(m/s).
    pub kftz: f64,
    /// Aerodynamic friction torque coefficients `Kfax, Kfay, Kfaz`, N·m/(rad/s)².
    pub kfax: f64,
    /// `Kfay`, N·m/(rad/s)².
    pub kfay: f64,
    /// `Kfaz`, N·m/(rad/s)².
    pub kfaz: f64,
    /// Where the rotors are (in units of `l`), which way they turn and how strong each is; the
    /// paper's `+` frame by default. Not a named parameter: parameter scaling leaves it alone
    /// (it scales with `l`, `b` and `d`).
    pub rotors: RotorLayout,
}

impl Default for QuadParams {
    fn default() -> Self {
        Self {
            m: 0.65,
            g: 9.806,
            ix: 0.0075,
            iy: 0.0075,
            iz: 0.013,
            l: 0.23,
            b: 2.9842e-5,
            d: 3.232e-7,
            jr: 2.8385e-5,
            kftx: 5.567e-4,
            kfty: 5.567e-4,
            kftz: 6.354e-4,
            kfax: 5.567e-4,
            kfay: 5.567e-4,
            kfaz: 6.354e-4,
            rotors: RotorLayout::plus(),
        }
    }
}

impl QuadParams {
    /// Parameter names, as used in scenario files and `params` overrides.
    pub const NAMES: [&'static str; 15] = [
        "m", "g", "ix", "iy", "iz", "l", "b", "d", "jr", "kftx", "kfty", "kftz", "kfax", "kfay",
        "kfaz",
    ];

    fn slot(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "m" => &mut self.m,
            "g" => &mut self.g,
            "ix" => &mut self.ix,
            "iy" => &mut self.iy,
            "iz" => &mut self.iz,
            "l" => &mut self.l,
            "b" => &mut self.b,
            "d" => &mut self.d,
            "jr" => &mut self.jr,
            "kftx" => &mut self.kftx,
            "kfty" => &mut self.kfty,
            "kftz" => &mut self.kftz,
            "kfax" => &mut self.kfax,
            "kfay" => &mut self.kfay,
            "kfaz" => &mut self.kfaz,
            _ => return None,
        })
    }

    /// The value of the parameter called `name`.
    pub fn get(&self, name: &str) -> Result<f64, ConfigError> {
        let mut copy = *self;
        copy.slot(name)
            .map(|v| *v)
            .ok_or_else(|| ConfigError::unknown("parameter", name, &Self::NAMES))
    }

    /// Sets the parameter called `name`; the value is checked by [`QuadParams::validate`].
    /// On an error the parameters are left unchanged.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ConfigError> {
        let mut next = *self;
        let slot = next
            .slot(name)
            .ok_or_else(|| ConfigError::unknown("parameter", name, &Self::NAMES))?;
        *slot = value;
        next.validate()?;
        *self = next;
        Ok(())
    }

    /// Rejects non-finite values, non-positive mass, inertia, arm, coefficients and gravity, and
    /// negative drag coefficients. The error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (name, v) in [
            ("m", self.m),
            ("g", self.g),
            ("ix", self.ix),
            ("iy", self.iy),
            ("iz", self.iz),
            ("l", self.l),
            ("b", self.b),
            ("d", self.d),
        ] {
            positive(&format!("params.{name}"), v)?;
        }
        for (name, v) in [
            ("jr", self.jr),
            ("kftx", self.kftx),
            ("kfty", self.kfty),
            ("kftz", self.kftz),
            ("kfax", self.kfax),
            ("kfay", self.kfay),
            ("kfaz", self.kfaz),
        ] {
            non_negative(&format!("params.{name}"), v)?;
        }
        for (name, max) in crate::limits::MAX_PARAMS {
            let v = self.get(name)?;
            crate::limits::real_at_most(&format!("params.{name}"), v, max)?;
        }
        self.rotors.validate("params")
    }

    /// Every vehicle parameter multiplied by `factor` (gravity unchanged): the paper's "±200 %"
    /// parameter variation, read as ×2 and ×0.5 (docs/PAPER.md §5, a documented choice).
    pub fn scaled(&self, factor: f64) -> Self {
        let mut p = *self;
        for name in Self::NAMES.iter().filter(|n| **n != "g") {
            let slot = p.slot(name).expect("known name");
            *slot *= factor;
        }
        p
    }

    /// Principal inertia `(Ix, Iy, Iz)`.
    pub fn inertia(&self) -> DVec3 {
        DVec3::new(self.ix, self.iy, self.iz)
    }

    /// Translational drag coefficients `(Kftx, Kfty, Kftz)`.
    pub fn translational_drag(&self) -> DVec3 {
        DVec3::new(self.kftx, self.kfty, self.kftz)
    }

    /// Aerodynamic friction torque coefficients `(Kfax, Kfay, Kfaz)`.
    pub fn aero_friction(&self) -> DVec3 {
        DVec3::new(self.kfax, self.kfay, self.kfaz)
    }

    /// Rotor speed at which four identical rotors together carry the weight: `sqrt(m g / 4b)`
    /// ([`crate::RotorMixer::hover_speeds`] for rotors of different strengths).
    pub fn hover_rotor_speed(&self) -> f64 {
        (self.m * self.g / (4.0 * self.b)).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        let mut p = QuadParams::default();
        for name in QuadParams::NAMES {
            let v = p.get(name).unwrap();
            p.set(name, v * 1.5).unwrap();
            assert_eq!(p.get(name).unwrap(), v * 1.5);
        }
    }

    #[test]
    fn bad_values_name_the_field() {
        let mut p = QuadParams::default();
        let e = p.set("m", -1.0).unwrap_err();
        assert!(e.to_string().contains("params.m"), "{e}");
        let e = QuadParams {
            iz: f64::NAN,
            ..Default::default()
        }
        .validate()
        .unwrap_err();
        assert!(e.to_string().contains("params.iz"), "{e}");
        let e = p.set("mass", 1.0).unwrap_err();
        assert!(e.to_string().contains("mass"), "{e}");
        // A refused value is not kept.
        assert_eq!(p, QuadParams::default());
    }

    #[test]
    fn scaling_keeps_gravity() {
        let p = QuadParams::default().scaled(2.0);
        assert_eq!(p.m, 1.3);
        assert_eq!(p.g, 9.806);
    }
}
