//! Aerodynamics beyond Table 1: airframe drag, rotor drag and ground effect.
//!
//! The paper's model has a linear translational drag `−Kft ⊙ ξ'` whose Table 1 coefficients
//! (≈ 6·10⁻⁴ N/(m/s)) are far below what a real 0.65 kg quadrotor feels: a 5 m/s wind would
//! push it with 3 mN. [`AeroModel::Full`] adds the two terms that dominate real multirotors at
//! these speeds, both on the airspeed `v_a = ξ' − w` (the wind `w` of [`crate::wind`]):
//!
//! * **parasitic drag** of the airframe, body frame, `F = −½ ρ |v_a| (C_dA ⊙ v_a)`;
//! * **rotor drag** (the H-force of blade flapping and induced drag): each rotor `i` at hub
//!   `r_i` (body frame, in the rotor plane through the centre of mass) with speed `ω_i` feels
//!   `H_i = −k_h ω_i P v_i`, where `v_i = v_a + Ω × r_i` is the hub's airspeed in the body frame
//!   and `P` projects on the rotor plane (drops body z). The force on the body is `Σ H_i`, the
//!   moment `Σ r_i × H_i`: with the hubs in the plane of the centre of mass it is a yaw moment
//!   only (a damping of yaw rate, `−k_h Σω_i l² r`), and no roll or pitch moment.
//!
//! [`Aerodynamics::ground_effect`] multiplies the rotors' thrust near the ground by the
//! Cheeseman–Bennett factor `1 / (1 − (R / 4z)²)`, at the body's height `z`, bounded below
//! at `z = R/2` (a factor of 4/3), where the formula leaves the range it was checked over.
//!
//! ```
//! use quadsmc_env::aero::{AeroModel, Aerodynamics};
//! let aero = Aerodynamics { model: AeroModel::Full, ..Aerodynamics::default() };
//! // 5 m/s of headwind on a level vehicle at rest, rotors at hover speed.
//! let (force, _) = aero.body_loads([-5.0, 0.0, 0.0], [0.0; 3], [231.1; 4], quadsmc_env::rotors::RotorLayout::plus().hubs(0.23));
//! assert!(force[0] > 1.0 && force[0] < 3.0); // newtons, downwind
//! ```

use serde::{Deserialize, Serialize};

use crate::error::{non_negative, positive, ConfigError};

/// Which aerodynamic terms act besides Table 1's linear drag and friction torque.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AeroModel {
    /// The paper's model alone (reproducing the paper).
    #[default]
    Paper,
    /// The paper's terms plus parasitic airframe drag and rotor drag.
    Full,
}

crate::named_enum!(AeroModel: "aero model" {
    Paper => "paper",
    Full => "full",
});

/// The aerodynamic model and the vehicle's aerodynamic coefficients.
///
/// The defaults describe the paper's vehicle, which Table 1 gives none of; they are
/// documented estimates (docs/AERODYNAMICS.md derives each):
/// * `rotor_radius` 0.15 m: the Table 1 thrust coefficient `b = C_T ρ π R⁴` with a typical
///   fixed-pitch propeller's `C_T ≈ 0.015` (a 12-inch propeller, as a 0.65 kg, 0.23 m-arm
///   frame carries);
/// * `drag_area` `[0.015, 0.015, 0.03]` m²: RotorPy's AscTec Hummingbird drag (0.17 m arm)
///   scaled with the arm's square to the 0.23 m arm;
/// * `rotor_drag` 3·10⁻⁴ N/((rad/s)(m/s)): the rotor drag coefficients of RotorS', PX4's
///   and RotorPy's vehicles scaled with `R³` to this rotor span 2.7–4.0·10⁻⁴. At hover the
///   four rotors give 0.28 N/(m/s), 0.43 s⁻¹ per unit mass, the size of the rotor drag
///   identified on quadrotors of this class.
///
/// In options a string is the model with these coefficients (`"paper"`, `"full"`); a map sets
/// fields.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Aerodynamics {
    /// Which terms act.
    pub model: AeroModel,
    /// Whether the thrust grows near the ground (Cheeseman–Bennett); needs a ground.
    pub ground_effect: bool,
    /// Air density `ρ`, kg/m³ (sea level, 15 °C).
    pub air_density: f64,
    /// Drag areas `C_d A` along body `x, y, z`, m².
    pub drag_area: [f64; 3],
    /// Rotor drag coefficient `k_h` of each rotor, N/((rad/s)(m/s)).
    pub rotor_drag: f64,
    /// Rotor radius `R`, m.
    pub rotor_radius: f64,
}

impl Default for Aerodynamics {
    fn default() -> Self {
        Self {
            model: AeroModel::Paper,
            ground_effect: false,
            air_density: 1.225,
            drag_area: [0.015, 0.015, 0.03],
            rotor_drag: 3e-4,
            rotor_radius: 0.15,
        }
    }
}

impl Aerodynamics {
    /// The aerodynamics of `model` with the default coefficients.
    pub fn of(model: AeroModel) -> Self {
        Self {
            model,
            ..Self::default()
        }
    }

    /// Checks every coefficient (fields named `aero.*`): finite, a positive density and
    /// radius, drag that is not negative, and sizes far above any vehicle's but with finite
    /// forces.
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("aero.air_density", self.air_density)?;
        at_most("aero.air_density", self.air_density, 100.0)?;
        for (i, a) in self.drag_area.iter().enumerate() {
            non_negative(&format!("aero.drag_area[{i}]"), *a)?;
            at_most(&format!("aero.drag_area[{i}]"), *a, 1e3)?;
        }
        non_negative("aero.rotor_drag", self.rotor_drag)?;
        at_most("aero.rotor_drag", self.rotor_drag, 1.0)?;
        positive("aero.rotor_radius", self.rotor_radius)?;
        at_most("aero.rotor_radius", self.rotor_radius, 100.0)?;
        Ok(())
    }

    /// The thrust factor at height `z`, m: `1 / (1 − (R / 4 z_e)²)` with `z_e = max(z, R/2)`
    /// (1 without ground effect).
    #[inline]
    pub fn ground_effect_factor(&self, z: f64) -> f64 {
        if !self.ground_effect {
            return 1.0;
        }
        let ze = z.max(0.5 * self.rotor_radius);
        let r = self.rotor_radius / (4.0 * ze);
        1.0 / (1.0 - r * r)
    }

    /// Force and moment (body frame, N and N·m) of the [`AeroModel::Full`] terms on a vehicle
    /// with airspeed `v_air` and body rates `rates` (body frame), rotor speeds
    /// `rotor_speeds` (rad/s) at the hubs `hubs` (body `x, y`, m:
    /// [`RotorLayout::hubs`](crate::rotors::RotorLayout::hubs)). Zero for the paper's model.
    #[inline]
    pub fn body_loads(
        &self,
        v_air: [f64; 3],
        rates: [f64; 3],
        rotor_speeds: [f64; 4],
        hubs: [[f64; 2]; 4],
    ) -> ([f64; 3], [f64; 3]) {
        if self.model == AeroModel::Paper {
            return ([0.0; 3], [0.0; 3]);
        }
        let [vx, vy, vz] = v_air;
        let speed = (vx * vx + vy * vy + vz * vz).sqrt();
        let half_rho = 0.5 * self.air_density;
        let mut force = [
            -half_rho * speed * self.drag_area[0] * vx,
            -half_rho * speed * self.drag_area[1] * vy,
            -half_rho * speed * self.drag_area[2] * vz,
        ];
        // Roll and pitch rates move the hubs along body z, out of the rotor plane: no H-force.
        let r = rates[2];
        let mut yaw = 0.0;
        for (hub, w) in hubs.iter().zip(rotor_speeds) {
            let [rx, ry] = *hub;
            // The hub's in-plane airspeed: v_a + Ω × r_i with r_i = (rx, ry, 0).
            let hx = vx - r * ry;
            let hy = vy + r * rx;
            let k = -self.rotor_drag * w.abs();
            let (fx, fy) = (k * hx, k * hy);
            force[0] += fx;
            force[1] += fy;
            yaw += rx * fy - ry * fx;
        }
        (force, [0.0, 0.0, yaw])
    }
}

fn at_most(field: &str, v: f64, max: f64) -> Result<(), ConfigError> {
    if v > max {
        return Err(ConfigError::invalid(
            field,
            format!("must be at most {max}, got {v}"),
        ));
    }
    Ok(())
}

/// The `aero=` option: a model's name (`"paper"`, `"full"`) or a map of [`Aerodynamics`]'
/// fields, every one optional. What it leaves out is the vehicle's
/// ([`crate::vehicle::Vehicle::aero`]: its default model and its coefficients).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct AeroOptions {
    /// The model (`None`: the vehicle's).
    pub model: Option<AeroModel>,
    /// Whether the thrust grows near the ground (Cheeseman–Bennett); needs a ground.
    pub ground_effect: bool,
    /// Air density, kg/m³ (`None`: 1.225).
    pub air_density: Option<f64>,
    /// Airframe drag areas, m² (`None`: the vehicle's).
    pub drag_area: Option<[f64; 3]>,
    /// Rotor drag coefficient, N/((rad/s)(m/s)) (`None`: the vehicle's).
    pub rotor_drag: Option<f64>,
    /// Rotor radius, m (`None`: the vehicle's).
    pub rotor_radius: Option<f64>,
}

impl AeroOptions {
    /// Only the model set.
    pub fn of(model: AeroModel) -> Self {
        Self {
            model: Some(model),
            ..Self::default()
        }
    }

    /// The aerodynamics of a vehicle whose own are `vehicle`, with these options over them.
    pub fn resolve(&self, vehicle: &Aerodynamics) -> Aerodynamics {
        Aerodynamics {
            model: self.model.unwrap_or(vehicle.model),
            ground_effect: self.ground_effect,
            air_density: self.air_density.unwrap_or(vehicle.air_density),
            drag_area: self.drag_area.unwrap_or(vehicle.drag_area),
            rotor_drag: self.rotor_drag.unwrap_or(vehicle.rotor_drag),
            rotor_radius: self.rotor_radius.unwrap_or(vehicle.rotor_radius),
        }
    }
}

impl From<Aerodynamics> for AeroOptions {
    fn from(a: Aerodynamics) -> Self {
        Self {
            model: Some(a.model),
            ground_effect: a.ground_effect,
            air_density: Some(a.air_density),
            drag_area: Some(a.drag_area),
            rotor_drag: Some(a.rotor_drag),
            rotor_radius: Some(a.rotor_radius),
        }
    }
}

impl<'de> Deserialize<'de> for AeroOptions {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(default, deny_unknown_fields)]
        struct Fields {
            model: Option<AeroModel>,
            ground_effect: bool,
            air_density: Option<f64>,
            drag_area: Option<[f64; 3]>,
            rotor_drag: Option<f64>,
            rotor_radius: Option<f64>,
        }
        impl Default for Fields {
            fn default() -> Self {
                let o = AeroOptions::default();
                Self {
                    model: o.model,
                    ground_effect: o.ground_effect,
                    air_density: o.air_density,
                    drag_area: o.drag_area,
                    rotor_drag: o.rotor_drag,
                    rotor_radius: o.rotor_radius,
                }
            }
        }
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = AeroOptions;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("an aero model's name (\"paper\", \"full\") or a dict of fields")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<AeroOptions, E> {
                AeroModel::from_name(v).map(AeroOptions::of).ok_or_else(|| {
                    E::custom(format!(
                        "unknown aero model `{v}` (expected one of {}, or a dict of fields)",
                        AeroModel::NAMES.join(", ")
                    ))
                })
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<AeroOptions, A::Error> {
                let f = Fields::deserialize(serde::de::value::MapAccessDeserializer::new(map))?;
                Ok(AeroOptions {
                    model: f.model,
                    ground_effect: f.ground_effect,
                    air_density: f.air_density,
                    drag_area: f.drag_area,
                    rotor_drag: f.rotor_drag,
                    rotor_radius: f.rotor_radius,
                })
            }
        }
        d.deserialize_any(V)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ground_effect_factor_at_a_few_heights() {
        let aero = Aerodynamics {
            ground_effect: true,
            ..Aerodynamics::default()
        };
        let r = aero.rotor_radius;
        // z = R: 1 / (1 − 1/16); z = 2R: 1 / (1 − 1/64); bounded at R/2: 4/3.
        assert!((aero.ground_effect_factor(r) - 16.0 / 15.0).abs() < 1e-12);
        assert!((aero.ground_effect_factor(2.0 * r) - 64.0 / 63.0).abs() < 1e-12);
        assert!((aero.ground_effect_factor(0.5 * r) - 4.0 / 3.0).abs() < 1e-12);
        assert_eq!(
            aero.ground_effect_factor(0.0),
            aero.ground_effect_factor(0.5 * r)
        );
        assert!(aero.ground_effect_factor(10.0) - 1.0 < 1e-4);
        assert_eq!(Aerodynamics::default().ground_effect_factor(0.0), 1.0);
    }

    #[test]
    fn rotor_drag_damps_yaw_and_opposes_airspeed() {
        let aero = Aerodynamics::of(AeroModel::Full);
        let (f, m) = aero.body_loads(
            [0.0; 3],
            [0.0, 0.0, 2.0],
            [200.0; 4],
            crate::rotors::RotorLayout::plus().hubs(0.2),
        );
        assert!(f.iter().all(|x| x.abs() < 1e-12), "{f:?}");
        let expect = -aero.rotor_drag * 4.0 * 200.0 * 0.2 * 0.2 * 2.0;
        assert!((m[2] - expect).abs() < 1e-12, "{} vs {expect}", m[2]);
        let (f, m) = aero.body_loads(
            [0.0, 3.0, 1.0],
            [0.0; 3],
            [200.0; 4],
            crate::rotors::RotorLayout::plus().hubs(0.2),
        );
        let speed = 10f64.sqrt();
        let fy = -0.5 * 1.225 * speed * 0.015 * 3.0 - aero.rotor_drag * 800.0 * 3.0;
        let fz = -0.5 * 1.225 * speed * 0.03 * 1.0;
        assert!((f[1] - fy).abs() < 1e-12 && (f[2] - fz).abs() < 1e-12 && f[0] == 0.0);
        assert_eq!(m, [0.0; 3]);
        let paper = Aerodynamics::default().body_loads(
            [5.0, 0.0, 0.0],
            [1.0; 3],
            [200.0; 4],
            crate::rotors::RotorLayout::plus().hubs(0.2),
        );
        assert_eq!(paper, ([0.0; 3], [0.0; 3]));
    }

    #[test]
    fn bad_coefficients_name_the_field() {
        let bad = Aerodynamics {
            drag_area: [0.1, f64::NAN, 0.1],
            ..Aerodynamics::default()
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("aero.drag_area[1]"));
        let bad = Aerodynamics {
            rotor_radius: -1.0,
            ..Aerodynamics::default()
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("aero.rotor_radius"));
    }
}
