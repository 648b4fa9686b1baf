//! What a tuning run minimises: CF1, CF2 (eqs 52–53) or a weighted sum of named metrics.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

use super::TuningError;
use crate::flight::metrics::FlightMetrics;
use crate::sliding_mode::model::CHANNELS;

/// A per-channel figure of [`crate::flight::metrics::ChannelMetrics`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChannelStat {
    /// Integral of the squared error, ∫e² dt.
    Ise,
    /// Mean squared error.
    Mse,
    /// Integral of the absolute error, ∫|e| dt.
    Iae,
    /// Largest |e|.
    MaxAbs,
    /// |e| at the end of the flight.
    FinalAbs,
    /// `Mp`, fraction of the step.
    Overshoot,
    /// 2 % settling time, s.
    SettlingTime,
    /// 10–90 % rise time, s; the flight's length when the response never reaches 90 %.
    RiseTime,
}

/// A per-control figure of [`crate::flight::metrics::ControlMetrics`], controls `[U1, U2, U3, U4]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControlStat {
    /// Largest |U|.
    Peak,
    /// ∫U² dt.
    Energy,
    /// Total variation of U per second (chattering).
    TotalVariationRate,
    /// Share of U's power above the chattering band's cut-off.
    HfShare,
    /// RMS of U's high-frequency part.
    HfRms,
}

/// One number of [`FlightMetrics`], by name.
///
/// Names: `cf1`, `cf2`, `chattering_index`; `<stat>.<channel>` with stat one of
/// `ise mse iae max_abs final_abs overshoot settling_time rise_time` (aliases `mp`, `ts`, `tr`)
/// and channel one of `phi theta psi x y z`; `<stat>.<control>` with stat one of `peak energy
/// total_variation_rate hf_share hf_rms` (alias `tv_rate`) and control one of `u1 u2 u3 u4`.
///
/// Any other number of [`FlightMetrics`] by its path in the metrics' JSON form, prefixed with
/// `/` (a JSON pointer): `/channels/3/step/overshoot`, `/rotor_peak`. A `null` there
/// (a rise time never reached) counts as the flight's length.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Metric {
    /// Eq 52, the hovering cost.
    Cf1,
    /// Eq 53, the cost under disturbance.
    Cf2,
    /// The flight's chattering index.
    ChatteringIndex,
    /// A figure of one output channel (index into `phi theta psi x y z`).
    Channel(ChannelStat, usize),
    /// A figure of one control (index into `U1..U4`).
    Control(ControlStat, usize),
    /// A JSON pointer into the serialised [`FlightMetrics`].
    Path(String),
}

const CHANNEL_STATS: [(&str, ChannelStat); 11] = [
    ("ise", ChannelStat::Ise),
    ("mse", ChannelStat::Mse),
    ("iae", ChannelStat::Iae),
    ("max_abs", ChannelStat::MaxAbs),
    ("final_abs", ChannelStat::FinalAbs),
    ("overshoot", ChannelStat::Overshoot),
    ("settling_time", ChannelStat::SettlingTime),
    ("rise_time", ChannelStat::RiseTime),
    ("mp", ChannelStat::Overshoot),
    ("ts", ChannelStat::SettlingTime),
    ("tr", ChannelStat::RiseTime),
];

const CONTROL_STATS: [(&str, ControlStat); 6] = [
    ("peak", ControlStat::Peak),
    ("energy", ControlStat::Energy),
    ("total_variation_rate", ControlStat::TotalVariationRate),
    ("hf_share", ControlStat::HfShare),
    ("hf_rms", ControlStat::HfRms),
    ("tv_rate", ControlStat::TotalVariationRate),
];

const CONTROLS: [&str; 4] = ["u1", "u2", "u3", "u4"];

impl Metric {
    /// The metric's value in `m`.
    pub fn value(&self, m: &FlightMetrics) -> f64 {
        match *self {
            Metric::Path(ref p) => {
                let json = serde_json::to_value(m).expect("metrics serialise");
                match json.pointer(p) {
                    Some(serde_json::Value::Null) => m.duration,
                    Some(v) => v.as_f64().unwrap_or(f64::NAN),
                    None => f64::NAN,
                }
            }
            Metric::Cf1 => m.cf1,
            Metric::Cf2 => m.cf2,
            Metric::ChatteringIndex => m.chattering_index,
            Metric::Channel(stat, i) => {
                let c = &m.channels[i];
                match stat {
                    ChannelStat::Ise => c.ise,
                    ChannelStat::Mse => c.mse,
                    ChannelStat::Iae => c.iae,
                    ChannelStat::MaxAbs => c.max_abs,
                    ChannelStat::FinalAbs => c.final_abs,
                    ChannelStat::Overshoot => c.step.overshoot,
                    ChannelStat::SettlingTime => c.step.settling_time,
                    ChannelStat::RiseTime => c.step.rise_time.unwrap_or(m.duration),
                }
            }
            Metric::Control(stat, i) => {
                let c = &m.control;
                match stat {
                    ControlStat::Peak => c.peak[i],
                    ControlStat::Energy => c.energy[i],
                    ControlStat::TotalVariationRate => c.total_variation_rate[i],
                    ControlStat::HfShare => c.hf_share[i],
                    ControlStat::HfRms => c.hf_rms[i],
                }
            }
        }
    }

    /// Whether the metric needs the chattering figures (FFTs) computed.
    pub fn needs_chattering(&self) -> bool {
        matches!(
            self,
            Metric::Path(_)
                | Metric::ChatteringIndex
                | Metric::Control(
                    ControlStat::TotalVariationRate | ControlStat::HfShare | ControlStat::HfRms,
                    _
                )
        )
    }
}

impl FromStr for Metric {
    type Err = TuningError;
    fn from_str(s: &str) -> Result<Self, TuningError> {
        if let Some(path) = s.trim().strip_prefix('/') {
            let pointer = format!("/{path}");
            let json = serde_json::to_value(FlightMetrics::default()).expect("metrics serialise");
            return match json.pointer(&pointer) {
                Some(v) if v.is_number() || v.is_null() => Ok(Metric::Path(pointer)),
                Some(_) => Err(TuningError::invalid(
                    "metric",
                    format!("`{pointer}` is not a number of the flight metrics"),
                )),
                None => Err(TuningError::invalid(
                    "metric",
                    format!("`{pointer}` is not a path of the flight metrics"),
                )),
            };
        }
        let n = s.trim().to_ascii_lowercase();
        let unknown = || {
            TuningError::invalid(
                "metric",
                format!(
                    "unknown `{s}` (expected cf1, cf2, chattering_index, \
                     <ise|mse|iae|max_abs|final_abs|overshoot|settling_time|rise_time>.<phi|theta|psi|x|y|z> \
                     <peak|energy|total_variation_rate|hf_share|hf_rms>.<u1|u2|u3|u4>, \
                     or a JSON pointer into the flight metrics such as /channels/3/ise)"
                ),
            )
        };
        match n.as_str() {
            "cf1" => return Ok(Metric::Cf1),
            "cf2" => return Ok(Metric::Cf2),
            "chattering_index" => return Ok(Metric::ChatteringIndex),
            _ => {}
        }
        let (stat, target) = n.split_once('.').ok_or_else(unknown)?;
        if let Some((_, st)) = CHANNEL_STATS.iter().find(|(name, _)| *name == stat) {
            let i = CHANNELS
                .iter()
                .position(|c| *c == target)
                .ok_or_else(unknown)?;
            return Ok(Metric::Channel(*st, i));
        }
        if let Some((_, st)) = CONTROL_STATS.iter().find(|(name, _)| *name == stat) {
            let i = CONTROLS
                .iter()
                .position(|c| *c == target)
                .ok_or_else(unknown)?;
            return Ok(Metric::Control(*st, i));
        }
        Err(unknown())
    }
}

impl fmt::Display for Metric {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Metric::Path(ref p) => write!(f, "{p}"),
            Metric::Cf1 => write!(f, "cf1"),
            Metric::Cf2 => write!(f, "cf2"),
            Metric::ChatteringIndex => write!(f, "chattering_index"),
            Metric::Channel(stat, i) => {
                let name = CHANNEL_STATS
                    .iter()
                    .find(|(_, s)| *s == stat)
                    .expect("listed")
                    .0;
                write!(f, "{name}.{}", CHANNELS[i])
            }
            Metric::Control(stat, i) => {
                let name = CONTROL_STATS
                    .iter()
                    .find(|(_, s)| *s == stat)
                    .expect("listed")
                    .0;
                write!(f, "{name}.{}", CONTROLS[i])
            }
        }
    }
}

impl TryFrom<String> for Metric {
    type Error = TuningError;
    fn try_from(s: String) -> Result<Self, TuningError> {
        s.parse()
    }
}

impl From<Metric> for String {
    fn from(m: Metric) -> String {
        m.to_string()
    }
}

/// `weight × metric`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CostTerm {
    /// The flight metric.
    pub metric: Metric,
    /// Its weight in the sum.
    pub weight: f64,
}

/// The cost of a finished flight.
///
/// In JSON: `"cf1"`, `"cf2"`, or `{"weighted": [{"metric": "ise.x", "weight": 1.0}, ...]}`. From
/// a string ([`FromStr`], the CLI's `--cost`): `cf1`, `cf2`, or a sum such as
/// `cf1 + 0.01*energy.u1` or `2*mse.x + mse.y`.
///
/// ```
/// use quadsmc_controllers::tuning::Cost;
/// let c: Cost = "ise.x + 0.5*mp.x + 0.3*ts.x".parse().unwrap();
/// assert_eq!(c.to_string(), "ise.x + 0.5*overshoot.x + 0.3*settling_time.x");
/// assert!("ise.w".parse::<Cost>().is_err());
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Cost {
    /// Eq 52, the hovering cost.
    Cf1,
    /// Eq 53, the cost under disturbance.
    Cf2,
    /// A weighted sum of metrics.
    Weighted(Vec<CostTerm>),
}

impl Cost {
    /// The paper's cost for a scenario: CF2 when it has a disturbance, CF1 otherwise.
    pub fn for_scenario(scenario: &quadsmc_env::Scenario) -> Self {
        if scenario.disturbance.is_some() {
            Cost::Cf2
        } else {
            Cost::Cf1
        }
    }

    /// The cost of a flight with metrics `m`.
    pub fn value(&self, m: &FlightMetrics) -> f64 {
        match self {
            Cost::Cf1 => m.cf1,
            Cost::Cf2 => m.cf2,
            Cost::Weighted(terms) => terms.iter().map(|t| t.weight * t.metric.value(m)).sum(),
        }
    }

    /// Whether the cost needs the chattering figures (the full metrics, not the cheap ones).
    pub fn needs_chattering(&self) -> bool {
        matches!(self, Cost::Weighted(t) if t.iter().any(|t| t.metric.needs_chattering()))
    }

    /// Checks that a weighted sum has terms and finite weights.
    pub fn validate(&self) -> Result<(), TuningError> {
        if let Cost::Weighted(terms) = self {
            if terms.is_empty() {
                return Err(TuningError::invalid(
                    "cost",
                    "a weighted cost needs at least one term",
                ));
            }
            for (i, t) in terms.iter().enumerate() {
                if !t.weight.is_finite() {
                    return Err(TuningError::invalid(
                        format!("cost[{i}].weight"),
                        format!("must be finite, got {}", t.weight),
                    ));
                }
            }
        }
        Ok(())
    }
}

impl FromStr for Cost {
    type Err = TuningError;
    fn from_str(s: &str) -> Result<Self, TuningError> {
        let n = s.trim().to_ascii_lowercase();
        match n.as_str() {
            "cf1" => return Ok(Cost::Cf1),
            "cf2" => return Ok(Cost::Cf2),
            "" => return Err(TuningError::invalid("cost", "empty")),
            _ => {}
        }
        // Terms separated by '+'; a term is `metric`, `w*metric` or `metric*w`.
        let mut terms = Vec::new();
        for (i, raw) in n.split('+').enumerate() {
            let term = raw.trim();
            let bad = |why: &str| {
                TuningError::invalid(format!("cost term {} `{term}`", i + 1), why.to_string())
            };
            let (weight, metric) = match term.split_once('*') {
                None => (1.0, term),
                Some((a, b)) => match (a.trim().parse::<f64>(), b.trim().parse::<f64>()) {
                    (Ok(w), _) => (w, b.trim()),
                    (_, Ok(w)) => (w, a.trim()),
                    _ => return Err(bad("expected `weight*metric`")),
                },
            };
            let metric: Metric = metric
                .parse()
                .map_err(|e: TuningError| bad(&e.to_string()))?;
            terms.push(CostTerm { metric, weight });
        }
        let c = Cost::Weighted(terms);
        c.validate()?;
        Ok(c)
    }
}

impl fmt::Display for Cost {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Cost::Cf1 => write!(f, "cf1"),
            Cost::Cf2 => write!(f, "cf2"),
            Cost::Weighted(terms) => {
                for (i, t) in terms.iter().enumerate() {
                    if i > 0 {
                        write!(f, " + ")?;
                    }
                    if t.weight == 1.0 {
                        write!(f, "{}", t.metric)?;
                    } else {
                        write!(f, "{}*{}", t.weight, t.metric)?;
                    }
                }
                Ok(())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flight::metrics::{ChannelMetrics, StepMetrics};

    fn metrics() -> FlightMetrics {
        let mut m = FlightMetrics {
            duration: 20.0,
            ..Default::default()
        };
        for (i, c) in m.channels.iter_mut().enumerate() {
            *c = ChannelMetrics {
                ise: 1.0 + i as f64,
                mse: 0.1 * (1.0 + i as f64),
                step: StepMetrics {
                    overshoot: 0.01 * i as f64,
                    settling_time: i as f64,
                    ..Default::default()
                },
                ..Default::default()
            };
        }
        m.cf1 = crate::flight::metrics::cf1(&m.channels);
        m.cf2 = crate::flight::metrics::cf2(&m.channels);
        m.control.energy = [1.0, 2.0, 3.0, 4.0];
        m
    }

    #[test]
    fn cf1_as_a_weighted_sum_is_cf1() {
        let m = metrics();
        let w: Cost = "10*ise.phi + 10*ise.theta + ise.psi + ise.x + 0.5*mp.x + 0.3*ts.x \
                       + ise.y + 0.5*mp.y + 0.3*ts.y + ise.z + 0.5*mp.z + 0.3*ts.z"
            .parse()
            .unwrap();
        assert!((w.value(&m) - Cost::Cf1.value(&m)).abs() < 1e-12);
        let w: Cost = "mse.phi+mse.theta+mse.psi+mse.x+mse.y+mse.z"
            .parse()
            .unwrap();
        assert!((w.value(&m) - Cost::Cf2.value(&m)).abs() < 1e-12);
    }

    #[test]
    fn names_round_trip() {
        let c: Cost = "2*energy.u1 + hf_rms.u3*0.5 + tr.z + chattering_index"
            .parse()
            .unwrap();
        assert!(c.needs_chattering());
        assert_eq!(c.to_string().parse::<Cost>().unwrap(), c);
        let json = serde_json::to_string(&c).unwrap();
        assert!(json.contains("\"energy.u1\""), "{json}");
        assert_eq!(serde_json::from_str::<Cost>(&json).unwrap(), c);
        assert_eq!(serde_json::from_str::<Cost>("\"cf2\"").unwrap(), Cost::Cf2);
        // Rise time never reached: the flight's length.
        assert_eq!("tr.x".parse::<Metric>().unwrap().value(&metrics()), 20.0);
        assert_eq!(
            "energy.u4".parse::<Metric>().unwrap().value(&metrics()),
            4.0
        );
    }

    #[test]
    fn bad_costs_are_named() {
        for (text, needle) in [
            ("ise.w", "ise.w"),
            ("x*ise.x", "weight*metric"),
            ("cf1 + ", "cost term 2"),
            ("", "empty"),
            ("nan*ise.x", "cost[0].weight"),
        ] {
            let e = text.parse::<Cost>().unwrap_err().to_string();
            assert!(e.contains(needle), "{text}: {e}");
        }
        assert!(
            serde_json::from_str::<Cost>(r#"{"weighted": [{"metric": "foo", "weight": 1}]}"#)
                .is_err()
        );
    }
}
