//! [`EnvOptions`]: an environment's settings by name, as every front end takes them
//! (`gymnasium.make("QuadSMC-v0", **kwargs)`, `quadsmc.gym.env.make_config`, the vector env),
//! validated once and built into an [`EnvConfig`] by [`EnvOptions::build`].
//!
//! The simulator's settings are not repeated here: they are the [`SimOptions`] in
//! [`EnvOptions::sim`], whose fields a front end takes at the top level beside the env's own
//! ([`EnvOptions::KEYWORDS`], [`EnvOptions::SIM_KEYWORDS`]; `actuator` is not one: the action
//! mode sets it).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{
    ActionMode, EnvConfig, RandomTask, RandomWind, ResidualOptions, RewardWeights, Termination,
};
use crate::error::ConfigError;
use crate::noise::NoiseSpec;
use crate::params::QuadParams;
use crate::scenario::Scenario;
use crate::sim::{control_substeps, SimOptions};
use crate::wind::{DrydenSpec, Intensity, WindSpec};

/// The measurement-noise override of [`EnvOptions::noise`] (and of a flight's): `false` or
/// `"off"`/`"none"` removes the scenario's noise, `true` or `"paper"` is the paper's scenario-5
/// noise ([`NoiseSpec::paper`]), a map is a [`NoiseSpec`] (`power`, `sample_time`, `seed`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NoiseOverride {
    /// No measurement noise.
    Off,
    /// This noise.
    Spec(NoiseSpec),
}

impl NoiseOverride {
    /// The noise it gives the scenario (validated: fields named `noise.*`).
    pub fn spec(&self) -> Result<Option<NoiseSpec>, ConfigError> {
        match self {
            Self::Off => Ok(None),
            Self::Spec(s) => {
                s.validate()?;
                Ok(Some(*s))
            }
        }
    }
}

impl Serialize for NoiseOverride {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Off => s.serialize_bool(false),
            Self::Spec(spec) => spec.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for NoiseOverride {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = NoiseOverride;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("\"paper\", \"off\", a bool or a dict with power, sample_time, seed")
            }
            fn visit_bool<E: serde::de::Error>(self, v: bool) -> Result<NoiseOverride, E> {
                Ok(if v {
                    NoiseOverride::Spec(NoiseSpec::paper())
                } else {
                    NoiseOverride::Off
                })
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<NoiseOverride, E> {
                match v {
                    "paper" => Ok(NoiseOverride::Spec(NoiseSpec::paper())),
                    "off" | "none" => Ok(NoiseOverride::Off),
                    _ => Err(E::custom(format!(
                        "unknown noise `{v}` (expected \"paper\", \"off\", a bool or a dict with power, sample_time, seed)"
                    ))),
                }
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<NoiseOverride, A::Error> {
                NoiseSpec::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(NoiseOverride::Spec)
            }
        }
        d.deserialize_any(V)
    }
}

/// The wind override of [`EnvOptions::wind`] (and of a flight's): `false` or `"off"`/`"none"`
/// removes the scenario's wind, an intensity's name (`"light"`, `"moderate"`, `"severe"`) is
/// Dryden turbulence of that intensity in calm mean air, and a map is a [`WindSpec`]
/// (`{"model": "constant", "velocity": [5, 0, 0]}`, ...).
#[derive(Clone, Debug, PartialEq)]
pub enum WindOverride {
    /// No wind.
    Off,
    /// This wind.
    Spec(WindSpec),
}

impl WindOverride {
    /// The wind it gives the scenario (validated: fields named `wind.*`).
    pub fn spec(&self) -> Result<Option<WindSpec>, ConfigError> {
        match self {
            Self::Off => Ok(None),
            Self::Spec(s) => {
                s.validate()?;
                Ok(Some(s.clone()))
            }
        }
    }
}

impl Serialize for WindOverride {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Off => s.serialize_bool(false),
            Self::Spec(spec) => spec.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for WindOverride {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        const EXPECTED: &str = "\"off\", false, an intensity (\"light\", \"moderate\", \"severe\") or a dict with `model` (constant, sine, gust, dryden) and its fields";
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = WindOverride;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(EXPECTED)
            }
            fn visit_bool<E: serde::de::Error>(self, v: bool) -> Result<WindOverride, E> {
                if v {
                    Err(E::custom(format!(
                        "`true` does not say which wind (expected {EXPECTED})"
                    )))
                } else {
                    Ok(WindOverride::Off)
                }
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<WindOverride, E> {
                match v {
                    "off" | "none" => Ok(WindOverride::Off),
                    _ => match Intensity::from_name(v) {
                        Some(intensity) => Ok(WindOverride::Spec(WindSpec::Dryden(DrydenSpec {
                            intensity: Some(intensity),
                            ..DrydenSpec::default()
                        }))),
                        None => Err(E::custom(format!(
                            "unknown wind `{v}` (expected {EXPECTED})"
                        ))),
                    },
                }
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<WindOverride, A::Error> {
                WindSpec::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(WindOverride::Spec)
            }
        }
        d.deserialize_any(V)
    }
}

/// Everything a user sets to define an environment, by the names the front ends take. Every
/// field has its default ([`Default`]: the paper's hover at 1 kHz physics, 100 Hz control,
/// rapier over a ground, rotor-speed actions), and [`EnvOptions::build`] is the one validation;
/// its errors name the field as the user spelt it (`control_hz`, `termination.max_tilt`, ...).
///
/// ```
/// use quadsmc_env::{EnvOptions, Scenario};
/// let opts: EnvOptions = serde_json::from_str(r#"{"control_hz": 50, "sim": {"omega_max": 500}}"#)?;
/// let config = opts.build(Scenario::preset("hover")?)?;
/// assert_eq!(config.substeps, 20);
/// assert_eq!(config.sim.actuator.omega_max, 500.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvOptions {
    /// What the action components mean (`rotor_speeds`, `wrench`, `thrust_moments`,
    /// `attitude`, `residual`).
    pub action_mode: ActionMode,
    /// Control (environment-step) rate, Hz: finite, > 0, and `physics_hz` a whole multiple of
    /// it ([`control_substeps`]).
    pub control_hz: f64,
    /// Episode length, s, > 0 (`None`: the scenario's duration).
    pub episode_seconds: Option<f64>,
    /// Overrides of the plant's Table 1 parameters by name, on top of the scenario's variation
    /// (the controllers' nominal model keeps `sim.params`).
    pub plant_params: BTreeMap<String, f64>,
    /// The measurement-noise override (`None`: the scenario's noise).
    pub noise: Option<NoiseOverride>,
    /// The wind override (`None`: the scenario's wind).
    pub wind: Option<WindOverride>,
    /// Random wind on every reset (no models: off).
    pub random_wind: RandomWind,
    /// Whether the observation also carries the true wind (3 more components, m/s).
    pub observe_wind: bool,
    /// Domain randomisation in `[0, 1)`: on reset each plant parameter is scaled by an
    /// independent `U[1 − r, 1 + r]` (0 = off).
    pub randomize: f64,
    /// Roll/pitch set-point range of the attitude mode, rad, > 0.
    pub max_tilt_command: f64,
    /// Whether the action `a = 0` is the hover (rotor speeds and thrust mapped piecewise
    /// linearly around it); off: linearly onto the boxes.
    pub hover_centred: bool,
    /// The residual mode's base controller and bound (`None`: [`ResidualOptions::default`]);
    /// refused with any other action mode.
    pub residual: Option<ResidualOptions>,
    /// Reward weights (each field defaults on its own).
    pub reward: RewardWeights,
    /// Early-termination limits (each field defaults on its own).
    pub termination: Termination,
    /// Random start and set-point on every reset (all zero: the scenario as written).
    pub task: RandomTask,
    /// The simulator: `physics_hz`, `backend`, `params`, `omega_max`, `motor_time_constant`,
    /// `ground` (set at the top level by the front ends: [`EnvOptions::SIM_KEYWORDS`]).
    pub sim: SimOptions,
}

impl Default for EnvOptions {
    fn default() -> Self {
        Self {
            action_mode: ActionMode::default(),
            control_hz: 100.0,
            episode_seconds: None,
            plant_params: BTreeMap::new(),
            noise: None,
            wind: None,
            random_wind: RandomWind::default(),
            observe_wind: false,
            randomize: 0.0,
            max_tilt_command: super::config::DEFAULT_MAX_TILT_COMMAND,
            hover_centred: false,
            residual: None,
            reward: RewardWeights::default(),
            termination: Termination::default(),
            task: RandomTask::default(),
            sim: SimOptions::default(),
        }
    }
}

impl EnvOptions {
    /// The keywords a front end takes, in its signature order: the env's own fields and the
    /// simulator's ([`Self::SIM_KEYWORDS`]) at the top level. A test checks this list against
    /// the struct's fields.
    pub const KEYWORDS: [&'static str; 23] = [
        "action_mode",
        "control_hz",
        "physics_hz",
        "episode_seconds",
        "backend",
        "params",
        "plant_params",
        "noise",
        "wind",
        "random_wind",
        "observe_wind",
        "randomize",
        "vehicle",
        "omega_max",
        "motor_time_constant",
        "max_tilt_command",
        "hover_centred",
        "residual",
        "ground",
        "aero",
        "reward",
        "termination",
        "task",
    ];

    /// The fields of [`SimOptions`] an env takes at the top level (all but `actuator`, which
    /// the action mode sets).
    pub const SIM_KEYWORDS: [&'static str; 8] = [
        "backend",
        "physics_hz",
        "vehicle",
        "omega_max",
        "motor_time_constant",
        "params",
        "ground",
        "aero",
    ];

    /// The validated environment configuration on `scenario`; the error names the offending
    /// field as the user spelt it.
    pub fn build(&self, mut scenario: Scenario) -> Result<EnvConfig, ConfigError> {
        apply_overrides(
            &mut scenario,
            self.noise.as_ref(),
            self.wind.as_ref(),
            &self.plant_params,
        )?;
        let sim = self.sim.build_for(&scenario)?;
        let mut config = EnvConfig::new(scenario);
        config.substeps = control_substeps(self.sim.physics_hz, self.control_hz)?;
        config.sim = sim;
        config.action_mode = self.action_mode;
        config.episode_seconds = self.episode_seconds;
        config.randomize = self.randomize;
        config.max_tilt_command = self.max_tilt_command;
        config.hover_centred = self.hover_centred;
        match (&self.residual, self.action_mode) {
            (Some(r), ActionMode::Residual) => config.residual = r.clone(),
            (Some(_), mode) => {
                return Err(ConfigError::invalid(
                    "residual",
                    format!(
                        "applies to action_mode=\"residual\" only, not {:?}",
                        mode.name()
                    ),
                ))
            }
            (None, _) => {}
        }
        config.reward = self.reward;
        config.termination = self.termination;
        config.task = self.task;
        config.random_wind = self.random_wind.clone();
        config.observe_wind = self.observe_wind;
        config.validate()?;
        Ok(config)
    }
}

/// Applies the `noise`, `wind` and `plant_params` overrides to `scenario` and validates it:
/// the one place the env and the flights apply them (errors name `noise.*`, `wind.*` and
/// `plant_params`).
pub fn apply_overrides(
    scenario: &mut Scenario,
    noise: Option<&NoiseOverride>,
    wind: Option<&WindOverride>,
    plant_params: &BTreeMap<String, f64>,
) -> Result<(), ConfigError> {
    if let Some(n) = noise {
        scenario.noise = n.spec()?;
    }
    if let Some(w) = wind {
        scenario.wind = w.spec()?;
    }
    for (name, value) in plant_params {
        QuadParams::default()
            .get(name)
            .map_err(|e| ConfigError::invalid("plant_params", e.to_string()))?;
        scenario.params.overrides.insert(name.clone(), *value);
    }
    scenario.validate()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::named::field_names;

    #[test]
    fn the_keywords_are_the_fields_and_the_sim_section() {
        let own: Vec<&str> = field_names::<EnvOptions>()
            .iter()
            .copied()
            .filter(|f| *f != "sim")
            .collect();
        let sim = field_names::<SimOptions>();
        for k in EnvOptions::SIM_KEYWORDS {
            assert!(sim.contains(&k), "{k} is not a SimOptions field");
            assert!(!own.contains(&k), "{k} is defined twice");
        }
        let mut expected: Vec<&str> = own
            .iter()
            .copied()
            .chain(EnvOptions::SIM_KEYWORDS)
            .collect();
        let mut keywords = EnvOptions::KEYWORDS.to_vec();
        expected.sort_unstable();
        keywords.sort_unstable();
        assert_eq!(keywords, expected);
    }

    #[test]
    fn the_defaults_build_the_default_config() {
        let hover = Scenario::preset("hover").unwrap();
        let built = EnvOptions::default().build(hover.clone()).unwrap();
        assert_eq!(built, EnvConfig::new(hover));
    }

    #[test]
    fn errors_name_the_field() {
        let hover = || Scenario::preset("hover").unwrap();
        let bad = |o: EnvOptions| o.build(hover()).unwrap_err().to_string();
        let e = bad(EnvOptions {
            control_hz: 300.0,
            ..EnvOptions::default()
        });
        assert!(e.contains("control_hz"), "{e}");
        let e = bad(EnvOptions {
            sim: SimOptions {
                omega_max: Some(f64::NAN),
                ..SimOptions::default()
            },
            ..EnvOptions::default()
        });
        assert!(e.contains("`omega_max`"), "{e}");
        let e = bad(EnvOptions {
            plant_params: [("mass".to_string(), 1.0)].into_iter().collect(),
            ..EnvOptions::default()
        });
        assert!(e.contains("`plant_params`") && e.contains("mass"), "{e}");
        let o: Result<EnvOptions, _> = serde_json::from_str(r#"{"omega_max": 500}"#);
        assert!(
            o.is_err(),
            "the simulator's fields are in `sim` in the serde form"
        );
    }
}
