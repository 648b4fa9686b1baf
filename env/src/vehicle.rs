//! Vehicles: a quadrotor's mass, inertia, rotors, motors and aerodynamic coefficients, as
//! named presets (the paper's Table 1 frame, a Crazyflie 2.x, a 3DR Iris) or a user's file.
//!
//! A vehicle is data: the presets are TOML files (`env/vehicles/*.toml`) in the format a user
//! writes their own in, and docs/VEHICLES.md gives every number's source. [`Vehicle::load`]
//! takes a preset's name or a file's path; [`VehicleChoice`] is the `vehicle=` option (a name,
//! a path or an inline table).
//!
//! ```
//! use quadsmc_env::vehicle::Vehicle;
//! let cf = Vehicle::load("crazyflie").unwrap();
//! let hover = cf.mixer().hover_speeds(cf.params.m * cf.params.g);
//! // sqrt(m g / 4 b) on each of its four identical rotors.
//! assert!((hover[0] - (0.03 * 9.806 / (4.0 * 2.3e-8f64)).sqrt()).abs() < 1e-9);
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::aero::{AeroModel, Aerodynamics};
use crate::error::{finite, non_negative, positive, ConfigError};
use crate::mixer::RotorMixer;
use crate::params::QuadParams;
use crate::rotors::{Rotor, RotorLayout, Spin};

/// Which vehicle a simulation flies: a preset by name, or a user's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum VehicleKind {
    /// The paper's Table 1 quadrotor, + frame (the default).
    #[default]
    Paper,
    /// Bitcraze Crazyflie 2.x, X frame.
    Crazyflie,
    /// 3DR Iris, X frame.
    Iris,
    /// A vehicle from a file or an inline table.
    Custom,
}

crate::named_enum!(VehicleKind: "vehicle" {
    Paper => "paper",
    Crazyflie => "crazyflie",
    Iris => "iris",
    Custom => "custom",
});

impl VehicleKind {
    /// The presets, in the order of [`Vehicle::PRESETS`].
    pub const PRESETS: [VehicleKind; 3] = [
        VehicleKind::Paper,
        VehicleKind::Crazyflie,
        VehicleKind::Iris,
    ];
}

/// The motors: rotor speed range, lag and rate limit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorSpec {
    /// Idle rotor speed, rad/s.
    #[serde(default)]
    pub omega_min: f64,
    /// Largest rotor speed, rad/s.
    pub omega_max: f64,
    /// First-order lag time constant, s (`None`: instantaneous).
    #[serde(default)]
    pub time_constant: Option<f64>,
    /// Largest rotor acceleration, rad/s² (`None`: unlimited).
    #[serde(default)]
    pub max_acceleration: Option<f64>,
}

/// The vehicle's aerodynamics: the model it flies with by default and its coefficients
/// ([`Aerodynamics`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AeroSpec {
    /// The default aerodynamic model (`paper`: the linear drag alone; `full`: with the
    /// airframe's and rotors' drag).
    pub model: AeroModel,
    /// Rotor radius, m.
    pub rotor_radius: f64,
    /// Airframe drag areas `C_d A` along body `x, y, z`, m².
    #[serde(default)]
    pub drag_area: [f64; 3],
    /// Rotor drag (H-force) coefficient per rotor, N/((rad/s)(m/s)).
    #[serde(default)]
    pub rotor_drag: f64,
}

/// One rotor of a vehicle file: hub position in metres and spin, optionally its own
/// coefficients.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorSpec {
    /// Hub `(x, y)` in the body frame (x forward, y left), m.
    pub position: [f64; 2],
    /// Which way it turns, seen from above: `cw` or `ccw`.
    pub spin: Spin,
    /// This rotor's thrust coefficient, N/(rad/s)² (default: the vehicle's).
    #[serde(default)]
    pub thrust_coefficient: Option<f64>,
    /// This rotor's drag-moment coefficient, N·m/(rad/s)² (default: the vehicle's).
    #[serde(default)]
    pub torque_coefficient: Option<f64>,
}

/// A vehicle as written in a file (TOML or JSON) or an inline table: SI units throughout.
///
/// The rotors are either a named `frame` (`plus` or `x`) with its `arm` (centre to hub, m), or
/// four `rotors` with their hub positions; for the latter the arm length `l` of the model is
/// the hubs' mean distance from the centre.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleSpec {
    /// A short name (shown in reports).
    pub name: String,
    /// What it is and where its numbers come from.
    #[serde(default)]
    pub description: String,
    /// Mass, kg.
    pub mass: f64,
    /// Principal moments of inertia `[Ix, Iy, Iz]`, kg·m².
    pub inertia: [f64; 3],
    /// Thrust coefficient `b` per rotor, N/(rad/s)².
    pub thrust_coefficient: f64,
    /// Drag-moment coefficient `d` per rotor, N·m/(rad/s)².
    pub torque_coefficient: f64,
    /// Rotor inertia `Jr` about its axis, kg·m².
    #[serde(default)]
    pub rotor_inertia: f64,
    /// Linear translational drag `Kft`, N/(m/s).
    #[serde(default)]
    pub translational_drag: [f64; 3],
    /// Aerodynamic friction torque `Kfa`, N·m/(rad/s)².
    #[serde(default)]
    pub rotational_drag: [f64; 3],
    /// A named frame, `plus` or `x` (with `arm`).
    #[serde(default)]
    pub frame: Option<String>,
    /// The named frame's arm, m.
    #[serde(default)]
    pub arm: Option<f64>,
    /// Four rotors (instead of `frame` and `arm`).
    #[serde(default)]
    pub rotors: Option<Vec<RotorSpec>>,
    /// The motors.
    pub motor: MotorSpec,
    /// The aerodynamic model and coefficients.
    pub aero: AeroSpec,
}

/// A vehicle, resolved and checked: what the simulator and the controllers' model take.
#[derive(Clone, Debug, PartialEq)]
pub struct Vehicle {
    /// Which preset, or [`VehicleKind::Custom`].
    pub kind: VehicleKind,
    /// Its name.
    pub name: String,
    /// Mass, inertia, coefficients and rotor layout, in the model's terms.
    pub params: QuadParams,
    /// The motors.
    pub motor: MotorSpec,
    /// The aerodynamics it flies with by default.
    pub aero: Aerodynamics,
}

const PRESET_FILES: [&str; 3] = [
    include_str!("../vehicles/paper.toml"),
    include_str!("../vehicles/crazyflie.toml"),
    include_str!("../vehicles/iris.toml"),
];

impl Vehicle {
    /// The presets' names.
    pub const PRESETS: [&'static str; 3] = ["paper", "crazyflie", "iris"];

    /// The paper's Table 1 vehicle, + frame, rotors in `[0, 400]` rad/s without lag.
    pub fn paper() -> Self {
        Self::preset("paper").expect("the shipped presets are valid")
    }

    /// The preset called `name` ([`Vehicle::PRESETS`]).
    pub fn preset(name: &str) -> Result<Self, ConfigError> {
        let i = Self::PRESETS
            .iter()
            .position(|p| *p == name)
            .ok_or_else(|| ConfigError::unknown("vehicle", name, &Self::PRESETS))?;
        let spec =
            VehicleSpec::parse(PRESET_FILES[i], true).map_err(|reason| ConfigError::File {
                path: format!("<preset {name}>"),
                reason,
            })?;
        let mut v = spec.build()?;
        v.kind = VehicleKind::PRESETS[i];
        Ok(v)
    }

    /// A preset by name, or a vehicle file (`.toml` or `.json`) by path.
    pub fn load(name_or_path: &str) -> Result<Self, ConfigError> {
        if Self::PRESETS.contains(&name_or_path) {
            return Self::preset(name_or_path);
        }
        let path = Path::new(name_or_path);
        let ext = path.extension().and_then(|e| e.to_str());
        if !matches!(ext, Some("json" | "toml")) {
            return Err(ConfigError::unknown(
                "vehicle (a preset name or a .json/.toml file)",
                name_or_path,
                &Self::PRESETS,
            ));
        }
        let text = crate::file::read_text(path).map_err(|reason| ConfigError::File {
            path: path.display().to_string(),
            reason,
        })?;
        let spec =
            VehicleSpec::parse(&text, ext == Some("toml")).map_err(|reason| ConfigError::File {
                path: path.display().to_string(),
                reason,
            })?;
        spec.build()
    }

    /// The mixer of its rotors.
    pub fn mixer(&self) -> RotorMixer {
        RotorMixer::new(&self.params)
    }
}

fn field(name: &str) -> String {
    format!("vehicle.{name}")
}

impl VehicleSpec {
    /// A vehicle's table from TOML (`toml`) or JSON text, not yet checked ([`Self::build`]).
    pub fn parse(text: &str, toml: bool) -> Result<Self, String> {
        if toml {
            toml::from_str(text).map_err(|e| e.to_string())
        } else {
            serde_json::from_str(text).map_err(|e| e.to_string())
        }
    }

    /// The checked vehicle; the error names the field (`vehicle.mass`,
    /// `vehicle.rotors[2].position[0]`, ...).
    pub fn build(&self) -> Result<Vehicle, ConfigError> {
        if self.name.trim().is_empty() {
            return Err(ConfigError::invalid(field("name"), "must not be empty"));
        }
        positive(&field("mass"), self.mass)?;
        for (i, v) in self.inertia.iter().enumerate() {
            positive(&field(&format!("inertia[{i}]")), *v)?;
        }
        positive(&field("thrust_coefficient"), self.thrust_coefficient)?;
        positive(&field("torque_coefficient"), self.torque_coefficient)?;
        non_negative(&field("rotor_inertia"), self.rotor_inertia)?;
        for (i, v) in self.translational_drag.iter().enumerate() {
            non_negative(&field(&format!("translational_drag[{i}]")), *v)?;
        }
        for (i, v) in self.rotational_drag.iter().enumerate() {
            non_negative(&field(&format!("rotational_drag[{i}]")), *v)?;
        }
        let (rotors, arm) = self.layout()?;
        let defaults = QuadParams::default();
        let params = QuadParams {
            m: self.mass,
            g: defaults.g,
            ix: self.inertia[0],
            iy: self.inertia[1],
            iz: self.inertia[2],
            l: arm,
            b: self.thrust_coefficient,
            d: self.torque_coefficient,
            jr: self.rotor_inertia,
            kftx: self.translational_drag[0],
            kfty: self.translational_drag[1],
            kftz: self.translational_drag[2],
            kfax: self.rotational_drag[0],
            kfay: self.rotational_drag[1],
            kfaz: self.rotational_drag[2],
            rotors,
        };
        rotors.validate("vehicle")?;
        params.validate()?;
        let m = &self.motor;
        if let Some(t) = m.time_constant {
            positive(&field("motor.time_constant"), t)?;
        }
        if let Some(a) = m.max_acceleration {
            positive(&field("motor.max_acceleration"), a)?;
        }
        // The actuator's own rule for the range (`vehicle.motor.omega_min`, `.omega_max`).
        crate::ActuatorConfig {
            omega_max: m.omega_max,
            omega_min: m.omega_min,
            motor_time_constant: m.time_constant,
            max_rotor_acceleration: m.max_acceleration,
            ..Default::default()
        }
        .check("vehicle.motor.")?;
        // Full thrust must lift the vehicle, or nothing flies.
        let mixer = RotorMixer::new(&params);
        let hover = mixer.hover_speeds(params.m * params.g);
        if let Some(i) = (0..4).find(|&i| hover[i] >= m.omega_max) {
            return Err(ConfigError::invalid(
                field("motor.omega_max"),
                format!(
                    "{} rad/s cannot hover: rotor {} needs {:.1} rad/s to carry the weight",
                    m.omega_max,
                    i + 1,
                    hover[i]
                ),
            ));
        }
        let a = &self.aero;
        let aero = Aerodynamics {
            model: a.model,
            ground_effect: false,
            rotor_radius: a.rotor_radius,
            drag_area: a.drag_area,
            rotor_drag: a.rotor_drag,
            ..Aerodynamics::default()
        };
        aero.validate()
            .map_err(|e| rename(e, "aero.", "vehicle.aero."))?;
        Ok(Vehicle {
            kind: VehicleKind::Custom,
            name: self.name.clone(),
            params,
            motor: *m,
            aero,
        })
    }

    /// The rotor layout (units of the arm) and the arm length.
    fn layout(&self) -> Result<(RotorLayout, f64), ConfigError> {
        match (&self.frame, self.arm, &self.rotors) {
            (Some(frame), Some(arm), None) => {
                positive(&field("arm"), arm)?;
                let layout = RotorLayout::named(frame).map_err(|_| {
                    ConfigError::unknown("vehicle.frame", frame, &crate::rotors::LAYOUTS)
                })?;
                Ok((layout, arm))
            }
            (None, None, Some(rotors)) => {
                if rotors.len() != 4 {
                    return Err(ConfigError::invalid(
                        field("rotors"),
                        format!("a quadrotor has 4 rotors, got {}", rotors.len()),
                    ));
                }
                for (i, r) in rotors.iter().enumerate() {
                    for (k, v) in r.position.iter().enumerate() {
                        finite(&field(&format!("rotors[{i}].position[{k}]")), *v)?;
                    }
                    if let Some(b) = r.thrust_coefficient {
                        positive(&field(&format!("rotors[{i}].thrust_coefficient")), b)?;
                    }
                    if let Some(d) = r.torque_coefficient {
                        positive(&field(&format!("rotors[{i}].torque_coefficient")), d)?;
                    }
                }
                let arm = rotors
                    .iter()
                    .map(|r| r.position[0].hypot(r.position[1]))
                    .sum::<f64>()
                    / 4.0;
                positive(&field("rotors (mean hub distance)"), arm)?;
                let rotor = |r: &RotorSpec| Rotor {
                    position: [r.position[0] / arm, r.position[1] / arm],
                    spin: r.spin,
                    thrust_scale: r
                        .thrust_coefficient
                        .map_or(1.0, |b| b / self.thrust_coefficient),
                    torque_scale: r
                        .torque_coefficient
                        .map_or(1.0, |d| d / self.torque_coefficient),
                };
                let layout = RotorLayout {
                    rotors: [
                        rotor(&rotors[0]),
                        rotor(&rotors[1]),
                        rotor(&rotors[2]),
                        rotor(&rotors[3]),
                    ],
                };
                Ok((layout, arm))
            }
            _ => Err(ConfigError::invalid(
                field("rotors"),
                "give either `frame` (plus or x) with `arm`, or four `rotors`, not both",
            )),
        }
    }
}

/// `e` with its field's `from` prefix replaced by `to`.
fn rename(e: ConfigError, from: &str, to: &str) -> ConfigError {
    match e {
        ConfigError::Invalid(f) if f.field.starts_with(from) => {
            ConfigError::invalid(f.field.replacen(from, to, 1), f.reason)
        }
        other => other,
    }
}

/// The `vehicle=` option: a preset's name, a vehicle file's path, or an inline table of
/// [`VehicleSpec`]'s fields.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum VehicleChoice {
    /// A preset name or a `.toml`/`.json` path.
    Named(String),
    /// The vehicle itself.
    Spec(Box<VehicleSpec>),
}

impl VehicleChoice {
    /// The checked vehicle.
    pub fn resolve(&self) -> Result<Vehicle, ConfigError> {
        match self {
            VehicleChoice::Named(n) => Vehicle::load(n),
            VehicleChoice::Spec(s) => s.build(),
        }
    }
}

impl<'de> Deserialize<'de> for VehicleChoice {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = VehicleChoice;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a vehicle's name, a vehicle file's path, or a dict of its fields")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<VehicleChoice, E> {
                Ok(VehicleChoice::Named(v.to_string()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<VehicleChoice, A::Error> {
                VehicleSpec::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(|s| VehicleChoice::Spec(Box::new(s)))
            }
        }
        d.deserialize_any(V)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_preset_is_table_1() {
        let v = Vehicle::paper();
        assert_eq!(v.params, QuadParams::default());
        assert_eq!(v.kind, VehicleKind::Paper);
        assert_eq!(v.aero, Aerodynamics::default());
        let a = crate::ActuatorConfig::default();
        assert_eq!(
            (v.motor.omega_min, v.motor.omega_max, v.motor.time_constant),
            (a.omega_min, a.omega_max, a.motor_time_constant)
        );
        assert_eq!(v.motor.max_acceleration, None);
    }

    #[test]
    fn presets_load_and_unknown_names_list_them() {
        for name in Vehicle::PRESETS {
            let v = Vehicle::load(name).unwrap();
            assert_eq!(v.name, name);
            assert_eq!(v.kind.name(), name);
        }
        let e = Vehicle::load("crazyfly").unwrap_err().to_string();
        assert!(e.contains("crazyfly") && e.contains("crazyflie"), "{e}");
    }
}
