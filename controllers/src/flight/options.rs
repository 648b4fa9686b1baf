//! [`FlyOptions`]: one flight's settings by name, as the front ends take them (Python's
//! `quadsmc.fly` and `fly_batch`, `_core.flight_job`), built into a [`FlightJob`] in one place.
//!
//! The simulator's settings are the [`SimOptions`] in [`FlyOptions::sim`] (a front end takes
//! its fields at the top level: [`FlyOptions::SIM_KEYWORDS`]); the noise and plant overrides
//! are the env's ([`NoiseOverride`], [`apply_overrides`]).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use quadsmc_env::{
    apply_overrides, control_substeps, NoiseOverride, QuadParams, Scenario, SimOptions,
    VehicleKind, WindOverride,
};

use super::metrics::MetricOptions;
use super::record::Record;
use super::runner::{check_flight_size, FlightJob, FlightOptions};
use super::stop::StopConditions;
use crate::error::ControlError;
use crate::sliding_mode::presets::SmcGains;
use crate::spec::ControllerSpec;

/// A controller's gains by choice: a gain set's name (`"paper"`/`"default"`, `"rotors"`), an
/// SMC gains `.json` file, or some fields of the gains' JSON form (the rest keep the
/// controller's own, [`ControllerSpec::with_gains_patch`]).
#[derive(Clone, Debug, PartialEq)]
pub enum GainsChoice {
    /// A gain set's name or a `.json` path.
    Named(String),
    /// Fields of the gains' JSON form (every number finite).
    Patch(serde_json::Map<String, serde_json::Value>),
}

impl GainsChoice {
    /// `base` with these gains (`nominal`: the vehicle a patch's SE(3) defaults scale to;
    /// `vehicle`: whose `rotors` gains are taken).
    pub fn apply(
        &self,
        base: ControllerSpec,
        nominal: &QuadParams,
        vehicle: VehicleKind,
    ) -> Result<ControllerSpec, ControlError> {
        match self {
            Self::Named(s) => match s.as_str() {
                "paper" | "default" | "rotors" => base.with_gain_set_for(s, vehicle),
                path if path.ends_with(".json") => match base {
                    ControllerSpec::Smc { cascade, .. } => Ok(ControllerSpec::Smc {
                        gains: SmcGains::load(path)?,
                        cascade,
                    }),
                    other => Err(ControlError::invalid(
                        "gains",
                        format!(
                            "a gains file is for the sliding-mode controllers, not `{}`",
                            other.name()
                        ),
                    )),
                },
                other => Err(ControlError::invalid(
                    "gains",
                    format!("unknown gains `{other}` (expected \"paper\", \"default\", \"rotors\", a .json file or a dict)"),
                )),
            },
            Self::Patch(p) => base.with_gains_patch(p.clone(), nominal),
        }
    }
}

impl Serialize for GainsChoice {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Named(n) => s.serialize_str(n),
            Self::Patch(p) => p.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for GainsChoice {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match FiniteJson::deserialize(d)?.0 {
            serde_json::Value::String(s) => Ok(Self::Named(s)),
            serde_json::Value::Object(m) => Ok(Self::Patch(m)),
            _ => Err(serde::de::Error::invalid_type(
                serde::de::Unexpected::Other("a value that is neither a name nor a dict"),
                &"a gain set's name, a .json file or a dict of gains",
            )),
        }
    }
}

/// A JSON value whose numbers are all finite (a NaN is an error, not the `null` that
/// `serde_json::Value` would make of it).
struct FiniteJson(serde_json::Value);

impl<'de> Deserialize<'de> for FiniteJson {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::{Error, MapAccess, SeqAccess, Visitor};
        use serde_json::Value;
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = FiniteJson;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a JSON value")
            }
            fn visit_bool<E: Error>(self, v: bool) -> Result<FiniteJson, E> {
                Ok(FiniteJson(Value::Bool(v)))
            }
            fn visit_i64<E: Error>(self, v: i64) -> Result<FiniteJson, E> {
                Ok(FiniteJson(Value::from(v)))
            }
            fn visit_u64<E: Error>(self, v: u64) -> Result<FiniteJson, E> {
                Ok(FiniteJson(Value::from(v)))
            }
            fn visit_f64<E: Error>(self, v: f64) -> Result<FiniteJson, E> {
                serde_json::Number::from_f64(v)
                    .map(|n| FiniteJson(Value::Number(n)))
                    .ok_or_else(|| E::custom(format!("must be finite, got {v}")))
            }
            fn visit_str<E: Error>(self, v: &str) -> Result<FiniteJson, E> {
                Ok(FiniteJson(Value::String(v.to_string())))
            }
            fn visit_none<E: Error>(self) -> Result<FiniteJson, E> {
                Ok(FiniteJson(Value::Null))
            }
            fn visit_unit<E: Error>(self) -> Result<FiniteJson, E> {
                Ok(FiniteJson(Value::Null))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<FiniteJson, A::Error> {
                let mut out = Vec::new();
                while let Some(FiniteJson(v)) = seq.next_element()? {
                    out.push(v);
                }
                Ok(FiniteJson(Value::Array(out)))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<FiniteJson, A::Error> {
                let mut out = serde_json::Map::new();
                while let Some((k, FiniteJson(v))) = map.next_entry::<String, FiniteJson>()? {
                    out.insert(k, v);
                }
                Ok(FiniteJson(Value::Object(out)))
            }
        }
        d.deserialize_any(V)
    }
}

/// When a flight stops early: `"none"` (only a non-finite state), `"divergence"` (the tuner's
/// bounds, [`StopConditions::divergence`]), `"runaway"` ([`StopConditions::runaway`]) or the
/// bounds themselves (`max_abs_error`, `max_tilt`, `max_impact_speed`, `max_body_rate`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(transparent)]
pub struct StopChoice(pub StopConditions);

impl<'de> Deserialize<'de> for StopChoice {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = StopChoice;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("\"none\", \"divergence\", \"runaway\" or a dict with max_abs_error, max_tilt, max_impact_speed, max_body_rate")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<StopChoice, E> {
                match v {
                    "none" => Ok(StopChoice(StopConditions::none())),
                    "divergence" => Ok(StopChoice(StopConditions::divergence())),
                    "runaway" => Ok(StopChoice(StopConditions::runaway())),
                    _ => Err(E::custom(format!(
                        "unknown stop `{v}` (expected \"none\", \"divergence\", \"runaway\" or a dict with max_abs_error, max_tilt, max_impact_speed, max_body_rate)"
                    ))),
                }
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<StopChoice, A::Error> {
                StopConditions::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(StopChoice)
            }
        }
        d.deserialize_any(V)
    }
}

/// Which flight metrics to compute.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MetricsChoice {
    /// Every metric ([`MetricOptions::default`]).
    #[default]
    Full,
    /// All but the chattering figures ([`MetricOptions::cheap`]).
    Cheap,
    /// None.
    None,
}

impl MetricsChoice {
    /// The metric options (`None` for [`MetricsChoice::None`]).
    pub fn options(self) -> Option<MetricOptions> {
        match self {
            Self::Full => Some(MetricOptions::default()),
            Self::Cheap => Some(MetricOptions::cheap()),
            Self::None => None,
        }
    }
}

/// Everything a user sets to fly one flight (`quadsmc.fly`), by the names the front ends take;
/// [`FlyOptions::build`] is the one validation, its errors name the field as the user spelt it.
///
/// ```
/// use quadsmc_controllers::FlyOptions;
/// use quadsmc_env::Scenario;
/// let opts: FlyOptions = serde_json::from_str(r#"{"controller": "pid", "duration": 0.5, "sim": {"physics_hz": 500}}"#)?;
/// let job = opts.build(Scenario::preset("hover")?)?;
/// assert_eq!(job.sim.physics_dt, 2e-3);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FlyOptions {
    /// The controller by name ([`ControllerSpec::NAMES`]: `smc`, `s-smc`, `ssf-smc`, `msmc`,
    /// `pid`, `se3`), or an SMC gains `.json` file.
    pub controller: String,
    /// Its gains (`None`: the controller's own).
    pub gains: Option<GainsChoice>,
    /// Controller rate, Hz (`None`: every physics step); `physics_hz` must be a whole multiple.
    pub control_hz: Option<f64>,
    /// Flight length, s, > 0 (`None`: the scenario's).
    pub duration: Option<f64>,
    /// Seed of the noise stream when the scenario does not fix one, in `[0, 2^64)`.
    pub seed: u64,
    /// Keep full samples every this many physics steps, >= 1 (`None`: no samples).
    pub record_every: Option<usize>,
    /// When to stop early (`None`: only a non-finite state stops the flight).
    pub stop: Option<StopChoice>,
    /// Overrides of the plant's Table 1 parameters by name (the controller keeps `params`).
    pub plant_params: BTreeMap<String, f64>,
    /// The measurement-noise override (`None`: the scenario's).
    pub noise: Option<NoiseOverride>,
    /// The wind override (`None`: the scenario's); Dryden turbulence is seeded by `seed`.
    pub wind: Option<WindOverride>,
    /// Which metrics `fly` computes.
    pub metrics: MetricsChoice,
    /// The simulator (`backend`, `physics_hz`, `actuator`, `omega_max`, `motor_time_constant`,
    /// `params`, `ground`; set at the top level by the front ends).
    pub sim: SimOptions,
}

impl Default for FlyOptions {
    fn default() -> Self {
        Self {
            controller: "msmc".to_string(),
            gains: None,
            control_hz: None,
            duration: None,
            seed: 0,
            record_every: None,
            stop: None,
            plant_params: BTreeMap::new(),
            noise: None,
            wind: None,
            metrics: MetricsChoice::Full,
            sim: SimOptions::default(),
        }
    }
}

impl FlyOptions {
    /// The keywords of `quadsmc.fly` after `scenario`, in its signature order.
    pub const KEYWORDS: [&'static str; 20] = [
        "controller",
        "gains",
        "backend",
        "physics_hz",
        "control_hz",
        "actuator",
        "vehicle",
        "omega_max",
        "motor_time_constant",
        "duration",
        "seed",
        "record_every",
        "stop",
        "params",
        "plant_params",
        "noise",
        "wind",
        "ground",
        "aero",
        "metrics",
    ];

    /// The simulator's fields a flight takes at the top level: all of [`SimOptions`]'.
    pub const SIM_KEYWORDS: [&'static str; 9] = [
        "backend",
        "physics_hz",
        "actuator",
        "vehicle",
        "omega_max",
        "motor_time_constant",
        "params",
        "ground",
        "aero",
    ];

    /// The validated job on `scenario`; the error names the offending field.
    pub fn build(&self, mut scenario: Scenario) -> Result<FlightJob, ControlError> {
        apply_overrides(
            &mut scenario,
            self.noise.as_ref(),
            self.wind.as_ref(),
            &self.plant_params,
        )?;
        let sim = self.sim.build_for(&scenario)?;
        let control_every = match self.control_hz {
            None => 1,
            Some(hz) => control_substeps(self.sim.physics_hz, hz)?,
        };
        let seconds = self.duration.unwrap_or(scenario.duration);
        check_flight_size(seconds, sim.physics_dt, self.record_every)?;
        let base = ControllerSpec::by_name(&self.controller)?;
        let controller = match &self.gains {
            None => base,
            Some(g) => g.apply(base, &sim.nominal, sim.vehicle)?,
        };
        let job = FlightJob {
            sim,
            scenario,
            controller,
            options: FlightOptions {
                control_every,
                record: self.record_every.map_or(Record::Off, Record::Every),
                stop: self.stop.map_or(StopConditions::none(), |s| s.0),
                seed: self.seed,
                duration: self.duration,
                output: None,
                cancel: Default::default(),
            },
        };
        job.options.validate()?;
        Ok(job)
    }
}
