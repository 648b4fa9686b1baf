//! The paper's flights as presets, and custom flights from JSON or TOML files.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

use crate::error::{finite, positive, ConfigError};
use crate::noise::{Disturbance, NoiseSpec};
use crate::params::QuadParams;
use crate::reference::{Reference, Signal};
use crate::wind::WindSpec;

/// Changes to the *plant's* parameters; the controller keeps the nominal model (scenario 6).
/// `scale` multiplies every vehicle parameter, then named overrides replace single values.
///
/// In a file: `[params]` with `scale = 2.0` and/or any of [`QuadParams::NAMES`], e.g. `m = 0.7`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParamVariation {
    /// Factor on every vehicle parameter except `g`.
    #[serde(default = "one")]
    pub scale: f64,
    /// Parameters set to a value after scaling, by name.
    #[serde(flatten)]
    pub overrides: BTreeMap<String, f64>,
}

fn one() -> f64 {
    1.0
}

impl Default for ParamVariation {
    fn default() -> Self {
        Self {
            scale: 1.0,
            overrides: BTreeMap::new(),
        }
    }
}

impl ParamVariation {
    /// The plant parameters for a vehicle whose nominal parameters are `nominal`.
    pub fn apply(&self, nominal: &QuadParams) -> Result<QuadParams, ConfigError> {
        positive("params.scale", self.scale)?;
        let mut p = nominal.scaled(self.scale);
        for (name, value) in &self.overrides {
            p.set(name, *value)?;
        }
        p.validate()?;
        Ok(p)
    }
}

/// A flight: reference, disturbance, measurement noise, plant parameter changes, duration, and
/// the ε the paper's smooth controllers use in it.
///
/// ```
/// use quadsmc_env::Scenario;
/// let hover = Scenario::preset("hover").unwrap();
/// assert_eq!(hover.reference.sample(3.0).position, [1.0, 2.0, 2.0]);
/// assert!(Scenario::preset("hovr").unwrap_err().to_string().contains("hover"));
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The scenario's name (a preset's name, or the file's).
    pub name: String,
    /// Flight length, s.
    #[serde(default = "default_duration")]
    pub duration: f64,
    /// What the vehicle tracks.
    pub reference: Reference,
    /// An acceleration disturbance on the six channels, if any.
    #[serde(default)]
    pub disturbance: Option<Disturbance>,
    /// Measurement noise, if any.
    #[serde(default)]
    pub noise: Option<NoiseSpec>,
    /// The wind, if any ([`WindSpec`]: `{model = "constant", velocity = [5, 0, 0]}`, ...).
    #[serde(default)]
    pub wind: Option<WindSpec>,
    /// Changes of the plant's parameters (the controllers keep the nominal model).
    #[serde(default)]
    pub params: ParamVariation,
    /// ε of the smooth signum (SSF-SMC, MSMC): 0.1 when hovering, 0.2 on trajectories.
    #[serde(default = "default_epsilon")]
    pub epsilon: f64,
    /// Start position (at rest, level); the paper starts on the ground at the origin.
    #[serde(default)]
    pub initial_position: [f64; 3],
    /// Start yaw, rad.
    #[serde(default)]
    pub initial_yaw: f64,
    /// The vehicle this flight is for (a preset's name or a vehicle file's path), used when the
    /// simulator's options name none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<String>,
}

fn default_duration() -> f64 {
    20.0
}

fn default_epsilon() -> f64 {
    0.2
}

/// `zd`: climb at `h/4` per second to `h`, hold, descend over the last 4 s of 20.
fn climb_hold_descend(h: f64) -> Signal {
    Signal::PiecewiseLinear {
        points: vec![[0.0, 0.0], [4.0, h], [16.0, h], [20.0, 0.0]],
    }
}

/// The trajectory scenarios' ellipse: `x = 1 + ax sin(2πt/T)`, `y = 2 + ay sin(2πt/T − π/2)`.
fn ellipse(ax: f64, ay: f64, period: f64, height: f64, yaw: f64) -> Reference {
    Reference {
        x: Signal::Sine {
            offset: 1.0,
            amplitude: ax,
            period,
            phase: 0.0,
        },
        y: Signal::Sine {
            offset: 2.0,
            amplitude: ay,
            period,
            phase: -std::f64::consts::FRAC_PI_2,
        },
        z: climb_hold_descend(height),
        yaw: Signal::Constant { value: yaw },
    }
}

impl Scenario {
    /// Names of the built-in scenarios (docs/PAPER.md §5).
    pub const PRESETS: [&'static str; 8] = [
        "hover",
        "circle",
        "circle_disturbed",
        "input_variation",
        "half_input",
        "noise",
        "param_plus",
        "param_minus",
    ];

    fn base(name: &str, reference: Reference, epsilon: f64) -> Self {
        Self {
            name: name.to_string(),
            duration: 20.0,
            reference,
            disturbance: None,
            noise: None,
            wind: None,
            params: ParamVariation::default(),
            epsilon,
            initial_position: [0.0; 3],
            initial_yaw: 0.0,
            vehicle: None,
        }
    }

    /// A built-in scenario by name. ψd is in radians (docs/PAPER.md, Units).
    // The paper writes the period as 6.28 s, not 2π: kept as written.
    #[allow(clippy::approx_constant)]
    pub fn preset(name: &str) -> Result<Self, ConfigError> {
        let disturbed = |mut s: Scenario| {
            s.disturbance = Some(Disturbance::paper());
            s
        };
        // Scenario 3's reference, shared by 3, 5 and 6.
        let variation = || ellipse(2.0, 4.0, 6.28, 5.0, 10.0);
        Ok(match name {
            "hover" => Self::base(name, Reference::hold(1.0, 2.0, 2.0, 5.0), 0.1),
            "circle" => Self::base(name, ellipse(1.0, 2.0, 10.0, 2.5, 5.0), 0.2),
            "circle_disturbed" => {
                disturbed(Self::base(name, ellipse(1.0, 2.0, 10.0, 2.5, 5.0), 0.2))
            }
            "input_variation" => disturbed(Self::base(name, variation(), 0.2)),
            "half_input" => disturbed(Self::base(name, ellipse(0.5, 1.0, 6.28, 1.5, 2.5), 0.2)),
            "noise" => {
                let mut s = disturbed(Self::base(name, variation(), 0.2));
                s.noise = Some(NoiseSpec::paper());
                s
            }
            "param_plus" | "param_minus" => {
                let mut s = disturbed(Self::base(name, variation(), 0.2));
                s.params.scale = if name == "param_plus" { 2.0 } else { 0.5 };
                s
            }
            _ => return Err(ConfigError::unknown("scenario", name, &Self::PRESETS)),
        })
    }

    /// A preset name, or the path of a `.json` / `.toml` scenario file.
    pub fn load(name_or_path: &str) -> Result<Self, ConfigError> {
        if Self::PRESETS.contains(&name_or_path) {
            return Self::preset(name_or_path);
        }
        let path = Path::new(name_or_path);
        let ext = path.extension().and_then(|e| e.to_str());
        if matches!(ext, Some("json" | "toml")) {
            return Self::from_file(path);
        }
        Err(ConfigError::unknown(
            "scenario (a preset name or a .json/.toml file)",
            name_or_path,
            &Self::PRESETS,
        ))
    }

    /// Reads and validates a scenario file (JSON or TOML by extension).
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = crate::file::read_text(path).map_err(|reason| ConfigError::File {
            path: path.display().to_string(),
            reason,
        })?;
        let is_toml = path.extension().and_then(|e| e.to_str()) == Some("toml");
        Self::from_str_format(&text, is_toml).map_err(|e| match e {
            ConfigError::File { reason, .. } => ConfigError::File {
                path: path.display().to_string(),
                reason,
            },
            other => other,
        })
    }

    /// Parses and validates a scenario from JSON (or TOML when `toml` is set).
    pub fn from_str_format(text: &str, toml: bool) -> Result<Self, ConfigError> {
        let parsed: Result<Self, String> = if toml {
            toml::from_str(text).map_err(|e| e.to_string())
        } else {
            serde_json::from_str(text).map_err(|e| e.to_string())
        };
        let s = parsed.map_err(|reason| ConfigError::File {
            path: "<text>".into(),
            reason,
        })?;
        s.validate()?;
        Ok(s)
    }

    /// Checks every field; the error names the first invalid one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.name.trim().is_empty() {
            return Err(ConfigError::invalid("name", "must not be empty"));
        }
        positive("duration", self.duration)?;
        self.reference.validate()?;
        if let Some(d) = &self.disturbance {
            d.validate()?;
        }
        if let Some(n) = &self.noise {
            n.validate()?;
        }
        if let Some(w) = &self.wind {
            w.validate()?;
        }
        self.params.apply(&QuadParams::default())?;
        positive("epsilon", self.epsilon)?;
        if let Some(v) = &self.vehicle {
            crate::vehicle::Vehicle::load(v)?;
        }
        for (i, v) in self.initial_position.iter().enumerate() {
            finite(&format!("initial_position[{i}]"), *v)?;
        }
        Ok(finite("initial_yaw", self.initial_yaw)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_validates() {
        for name in Scenario::PRESETS {
            Scenario::preset(name).unwrap().validate().unwrap();
        }
    }

    #[test]
    fn toml_round_trip() {
        let s = Scenario::preset("noise").unwrap();
        let text = toml::to_string(&s).unwrap();
        let back = Scenario::from_str_format(&text, true).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn bad_fields_are_named() {
        let bad = r#"{"name": "x", "duration": -1, "reference": {"x": {"type": "constant", "value": 0},
            "y": {"type": "constant", "value": 0}, "z": {"type": "constant", "value": 1},
            "yaw": {"type": "constant", "value": 0}}}"#;
        let e = Scenario::from_str_format(bad, false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("duration"), "{e}");
        let bad = bad.replace("-1", "5").replace(
            "\"value\": 1",
            "\"value\": 1}, \"w\": {\"type\": \"constant\", \"value\": 1",
        );
        let e = Scenario::from_str_format(&bad, false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field") && e.contains('w'), "{e}");
    }
}
