//! What the reproduction writes: `results.json` (schema in [`Results`]) and the per-flight
//! time series behind the figures ([`Series`]).

use serde::de::{MapAccess, Visitor};
use serde::ser::SerializeMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

use super::table3::PaperRow;
use crate::flight::metrics::{Channels, FlightMetrics};
use crate::flight::stop::StopReason;

/// `∫ U_i² dt` of the four applied controls (N²·s, N²·s, N²·s, N²·m²·s).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Controls {
    /// `∫ U1² dt` of the total thrust, N²·s.
    pub u1: f64,
    /// `∫ U2² dt` of the roll thrust difference, N²·s.
    pub u2: f64,
    /// `∫ U3² dt` of the pitch thrust difference, N²·s.
    pub u3: f64,
    /// `∫ U4² dt` of the yaw moment, N²·m²·s.
    pub u4: f64,
}

/// A JSON object whose keys keep the order they were inserted in (scenarios in the paper's
/// order, controllers as `smc, s-smc, ssf-smc, msmc, pid, se3`), unlike a `BTreeMap`.
#[derive(Clone, Debug, PartialEq)]
pub struct OrderedMap<T>(pub Vec<(String, T)>);

impl<T> Default for OrderedMap<T> {
    fn default() -> Self {
        Self(Vec::new())
    }
}

impl<T> OrderedMap<T> {
    /// The value of `key`, if present.
    pub fn get(&self, key: &str) -> Option<&T> {
        self.0.iter().find(|(k, _)| k == key).map(|(_, v)| v)
    }

    /// The entry of `key`, inserted (with `T::default()`) at the end if missing.
    pub fn entry(&mut self, key: &str) -> &mut T
    where
        T: Default,
    {
        let i = match self.0.iter().position(|(k, _)| k == key) {
            Some(i) => i,
            None => {
                self.0.push((key.to_string(), T::default()));
                self.0.len() - 1
            }
        };
        &mut self.0[i].1
    }

    /// The keys, in insertion order.
    pub fn keys(&self) -> impl Iterator<Item = &str> {
        self.0.iter().map(|(k, _)| k.as_str())
    }

    /// The values, in insertion order.
    pub fn values(&self) -> impl Iterator<Item = &T> {
        self.0.iter().map(|(_, v)| v)
    }

    /// The number of entries.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// No entry at all.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

impl<T: Serialize> Serialize for OrderedMap<T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for OrderedMap<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
            type Value = OrderedMap<T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a JSON object")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<Self::Value, A::Error> {
                let mut v = Vec::new();
                while let Some(entry) = a.next_entry()? {
                    v.push(entry);
                }
                Ok(OrderedMap(v))
            }
        }
        d.deserialize_map(V(std::marker::PhantomData))
    }
}

/// The results of one flight (`results.json` → `scenarios.SCENARIO.CONTROLLER`). Metrics cover
/// the flown part (all of it when `completed`); errors as in [`crate::flight::metrics`] (attitude
/// against the commanded set-points, yaw and position against the reference), SI units, rad.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FlightResult {
    /// `∫ e² dt` per channel, rad²·s or m²·s.
    pub ise: Channels,
    /// `mean(e²)`, rad² or m².
    pub mse: Channels,
    /// `∫ |e| dt`, rad·s or m·s.
    pub iae: Channels,
    /// Overshoot `Mp` as a fraction of the initial error (the step).
    pub overshoot: Channels,
    /// 2 % settling time, s (the flight's length if never settled).
    pub settling_time: Channels,
    /// Eq 52.
    pub cf1: f64,
    /// Eq 53.
    pub cf2: f64,
    /// Chattering index: mean RMS of the rotor speeds above 50 Hz after 2 s, rad/s.
    pub chattering: f64,
    /// `∫ U² dt` of `U1..U4`.
    pub control_energy: Controls,
    /// Flown to the scenario's end (20 s).
    pub completed: bool,
    /// Why it stopped early (`null` when completed): `{"reason": "tilt", "tilt": ...}`,
    /// `{"reason": "non_finite"}`, `{"reason": "error_bound", "channel", "value"}`, ...
    pub stop: Option<StopReason>,
    /// Seconds flown.
    pub time_flown: f64,
    /// Largest tilt of the body z axis from vertical reached, rad (sampled at 100 Hz; on the
    /// simplified model `acos(cos φ cos θ)` at every step).
    pub max_tilt: f64,
    /// Largest rotor speed behind the applied wrench, rad/s.
    pub peak_rotor_speed: f64,
    /// Smallest applied thrust `U1` after the first second, N (negative: the paper's
    /// `U1 = Uz` asking to pull down); `None` for a flight shorter than that.
    pub min_thrust: Option<f64>,
    /// Largest commanded `max(|φd|, |θd|)` (eq 27, after any clamp), rad.
    pub max_setpoint: f64,
}

impl FlightResult {
    /// The result of a flight scored as `m`, stopped for `stop` (`None`: not stopped) after
    /// `time_flown` s, with the largest tilt `max_tilt` rad; `min_thrust` and `max_setpoint`
    /// are left for the caller (`None` and 0).
    pub fn new(
        m: &FlightMetrics,
        stop: Option<StopReason>,
        time_flown: f64,
        completed: bool,
        max_tilt: f64,
    ) -> Self {
        let ch = |f: &dyn Fn(usize) -> f64| -> Channels { std::array::from_fn(f).into() };
        let e = m.control.energy;
        Self {
            ise: m.ise().into(),
            mse: m.mse().into(),
            iae: ch(&|i| m.channels[i].iae),
            overshoot: ch(&|i| m.channels[i].step.overshoot),
            settling_time: ch(&|i| m.channels[i].step.settling_time),
            cf1: m.cf1,
            cf2: m.cf2,
            chattering: m.chattering_index,
            control_energy: Controls {
                u1: e[0],
                u2: e[1],
                u3: e[2],
                u4: e[3],
            },
            completed,
            stop,
            time_flown,
            max_tilt,
            peak_rotor_speed: m.rotor_peak,
            min_thrust: None,
            max_setpoint: 0.0,
        }
    }
}

/// Flights of one plant/cascade set-up: `scenarios.SCENARIO.CONTROLLER`.
pub type ScenarioTable = OrderedMap<OrderedMap<FlightResult>>;

/// A named variant (`results.json` → `variants.NAME`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct VariantSection {
    /// What differs from the paper's literal set-up, in a sentence.
    pub description: String,
    /// Its flights, per scenario and controller key.
    pub scenarios: ScenarioTable,
}

/// How the flights were run (`results.json` → `meta`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Meta {
    /// The name of the set-up of the main section (`scenarios`).
    pub main: String,
    /// What that set-up is, in a sentence.
    pub main_description: String,
    /// Why that variant is the main one.
    pub main_reason: String,
    /// Rigid-body backend of the simulator flights (`rapier`, ...).
    pub backend: String,
    /// Ground collider on.
    pub ground: bool,
    /// The aerodynamics flown (`paper`: Table 1's drag alone).
    #[serde(default)]
    pub aero: quadsmc_env::Aerodynamics,
    /// The vehicle flown.
    #[serde(default)]
    pub vehicle: quadsmc_env::VehicleKind,
    /// The wind over every scenario, if any.
    #[serde(default)]
    pub wind: Option<quadsmc_env::WindSpec>,
    /// `ideal` (the wrench as commanded) or `rotors` (rotor speeds clamped to `[0, ω_max]`).
    pub actuation: String,
    /// Physics rate of the simulator, Hz.
    pub physics_hz: f64,
    /// Rate of the controllers, Hz (here every physics step).
    pub control_hz: f64,
    /// `table2` or `tuned`, per controller key.
    pub gains_source: OrderedMap<String>,
    /// Seed of the noise stream of scenarios that do not fix one.
    pub seed: u64,
    /// The quadsmc-controllers version that flew them.
    pub version: String,
    /// Wall time of the flights, s.
    pub wall_time_s: f64,
    /// Flights flown in all sections.
    pub flights: usize,
}

/// Everything `results.json` holds.
///
/// ```json
/// {"meta": {...},
///  "scenarios": {"hover": {"smc": {"ise": {"phi":..,"theta":..,"psi":..,"x":..,"y":..,"z":..},
///                                  "mse": {...}, "iae": {...}, "overshoot": {...},
///                                  "settling_time": {...}, "cf1":.., "cf2":.., "chattering":..,
///                                  "control_energy": {"u1":..,..}, "completed": true,
///                                  "stop": null, "time_flown": 20.0, "max_tilt":..,
///                                  "peak_rotor_speed":.., "min_thrust":..,
///                                  "max_setpoint":..}, "s-smc": {...}, ...}, ...},
///  "variants": {"literal": {"description": "...", "scenarios": {...}}, ...},
///  "paper": {"smc": {"hover_ise": {...}, "cf1":.., "circle_mse": {...}, "cf2":..}, ...},
///  "gains": {"smc": {...SmcGains...}, ...},
///  "convergence": {...}}   // optional, filled by the convergence study
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Results {
    /// How the flights were run.
    pub meta: Meta,
    /// The main section: every flight of the variant named by `meta.main`.
    pub scenarios: ScenarioTable,
    /// The other sections (candidates flown before the main one, `literal_no_stop`,
    /// `simplified`, `exp_inv_eps`, `ideal`), by name.
    pub variants: OrderedMap<VariantSection>,
    /// Table 3 as published.
    pub paper: OrderedMap<PaperRow>,
    /// The sliding-mode gains flown, per controller key.
    pub gains: OrderedMap<crate::sliding_mode::presets::SmcGains>,
    /// Table 2's gains of the controllers flown with other (tuned) gains; absent otherwise.
    #[serde(default, skip_serializing_if = "OrderedMap::is_empty")]
    pub table2: OrderedMap<crate::sliding_mode::presets::SmcGains>,
    /// The backend × physics-rate study of the hover flights ([`crate::paper::convergence`]), when
    /// asked for (`ReproduceOptions::convergence`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub convergence: Option<crate::paper::convergence::ConvergenceStudy>,
}

/// The time series of one flight of the main section, for the figures.
///
/// `t`, `outputs`, `targets` are sampled every `dt` (10 ms, 100 Hz), `wrench` and
/// `rotor_speeds` averaged over each `dt`;
/// `zoom_*` are the applied wrench at the physics rate over a short window (`zoom_t`) where
/// chattering, if any, shows.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// Scenario preset name.
    pub scenario: String,
    /// Controller key (`smc`, ..., `se3`).
    pub controller: String,
    /// Sampling interval, s.
    pub dt: f64,
    /// Sample times, s.
    pub t: Vec<f64>,
    /// True `[φ, θ, ψ, x, y, z]` (continuous yaw).
    pub outputs: [Vec<f64>; 6],
    /// `[φd, θd, ψd, xd, yd, zd]`: commanded attitude set-points and the reference.
    pub targets: [Vec<f64>; 6],
    /// Applied `[U1, U2, U3, U4]`, N and N·m: the mean over the `dt` that starts at `t`.
    pub wrench: [Vec<f64>; 4],
    /// Rotor speeds behind it, rad/s (means likewise).
    pub rotor_speeds: [Vec<f64>; 4],
    /// Times of the zoom window, s, one per physics step.
    pub zoom_t: Vec<f64>,
    /// Applied `[U1, U2, U3, U4]` at each `zoom_t`, N and N·m.
    pub zoom_wrench: [Vec<f64>; 4],
}

impl Results {
    /// `results.json`'s text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("results serialise")
    }
}
