//! What a reproduction flies ([`ReproduceOptions`]: backend, ground, scenarios, controllers,
//! [`Actuation`], seed, gains, sections) and its validation before anything flies.

use quadsmc_env::{
    ActuatorMode, AeroOptions, BackendKind, Scenario, SimConfig, SimOptions, VehicleChoice,
    WindOverride,
};
use serde::{Deserialize, Serialize};
use std::str::FromStr;

use super::results::OrderedMap;
use crate::error::{positive, ControlError};
use crate::flight::metrics::MetricOptions;
use crate::sliding_mode::presets::SmcGains;
use crate::sliding_mode::reaching::LawKind;
use crate::spec::ControllerSpec;

/// What drives the rotors.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Actuation {
    /// The wrench `U1..U4` applied as commanded, unlimited: the paper's model.
    #[default]
    Ideal,
    /// Rotor speeds clamped to `[0, ω_max]` (prioritised allocation of the wrench).
    Rotors,
}

quadsmc_env::named_enum!(Actuation {
    Ideal => "ideal",
    Rotors => "rotors",
});

impl Actuation {
    /// The actuator mode that realises it.
    pub(super) fn mode(&self) -> ActuatorMode {
        match self {
            Actuation::Ideal => ActuatorMode::Wrench,
            Actuation::Rotors => ActuatorMode::RotorSpeeds,
        }
    }

    /// The actuation an actuator mode realises (the inverse of [`Self::mode`]).
    fn of_mode(mode: ActuatorMode) -> Self {
        match mode {
            ActuatorMode::Wrench => Actuation::Ideal,
            ActuatorMode::RotorSpeeds => Actuation::Rotors,
        }
    }
}

/// Any case, surrounding blanks ignored; the actuator modes' names (`wrench`, `rotor_speeds`)
/// are accepted too.
impl FromStr for Actuation {
    type Err = ControlError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let n = s.trim().to_ascii_lowercase();
        Self::from_name(&n)
            .or_else(|| ActuatorMode::from_name(&n).map(Self::of_mode))
            .ok_or_else(|| ControlError::unknown("actuation", s, &Self::NAMES))
    }
}

/// What to fly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReproduceOptions {
    /// Rigid-body backend of the simulator flights.
    pub backend: BackendKind,
    /// Ground collider on (see the module documentation; off by default).
    pub ground: bool,
    /// The vehicle (`None`: the paper's; a preset's name, a file's path or a table).
    pub vehicle: Option<VehicleChoice>,
    /// The aerodynamics (`None` fields: the vehicle's; the paper's vehicle flies Table 1's
    /// drag alone, `"full"` adds airframe and rotor drag, [`quadsmc_env::Aerodynamics`]).
    pub aero: AeroOptions,
    /// Wind over every scenario (`None`: the scenarios' own, which have none); Dryden
    /// turbulence is seeded by `seed`.
    pub wind: Option<WindOverride>,
    /// Scenario preset names or `.json`/`.toml` scenario files (all eight presets by default).
    pub scenarios: Vec<String>,
    /// Controller keys out of [`ControllerSpec::NAMES`] (all six by default).
    pub controllers: Vec<String>,
    /// What drives the rotors: the paper's ideal wrench or speed-limited rotors.
    pub actuation: Actuation,
    /// Seed of the noise stream of scenarios that do not fix one (`noise` fixes 23341).
    pub seed: u64,
    /// Sliding-mode gains replacing Table 2's, per controller key (e.g. PSO-tuned).
    pub gains: OrderedMap<SmcGains>,
    /// `|φd|, |θd|` clamp of the `tilt_limit` and `tilt_compensated` candidates, rad.
    pub tilt_limit: f64,
    /// Fly the `literal_no_stop`, `simplified` and `exp_inv_eps` sections.
    pub variants: bool,
    /// Record the main section's [`Series`](super::Series).
    pub series: bool,
    /// Add the convergence study ([`crate::paper::convergence`]): the controllers' hover flown at
    /// 1, 2, 4 and 10 kHz physics on both backends, controller at 1 kHz.
    pub convergence: bool,
    /// How the errors are scored (ISE, MSE, step figures, chattering).
    pub metrics: MetricOptions,
    /// Polled between flights and inside the simulator flights: a cancelled run returns
    /// [`ControlError::Interrupted`]. Never serialised.
    #[serde(skip)]
    pub cancel: quadsmc_env::Cancel,
}

impl ReproduceOptions {
    /// The keywords of Python's `_core.reproduce` (every field), in declaration order; a test
    /// checks them against the struct's fields.
    pub const KEYWORDS: [&'static str; 15] = [
        "backend",
        "ground",
        "vehicle",
        "aero",
        "wind",
        "scenarios",
        "controllers",
        "actuation",
        "seed",
        "gains",
        "tilt_limit",
        "variants",
        "series",
        "convergence",
        "metrics",
    ];
}

impl Default for ReproduceOptions {
    fn default() -> Self {
        Self {
            backend: BackendKind::Rapier,
            ground: false,
            vehicle: None,
            aero: AeroOptions::default(),
            wind: None,
            scenarios: Scenario::PRESETS.iter().map(|s| s.to_string()).collect(),
            controllers: ControllerSpec::NAMES
                .iter()
                .map(|s| s.to_string())
                .collect(),
            actuation: Actuation::Ideal,
            seed: 0,
            gains: OrderedMap::default(),
            // 34°: above the ≈ 25° the fastest trajectory (input_variation, 4.5 m/s² of
            // horizontal acceleration) needs, below the 90° where the thrust stops lifting.
            tilt_limit: 0.6,
            variants: true,
            series: true,
            convergence: true,
            metrics: MetricOptions::default(),
            cancel: quadsmc_env::Cancel::never(),
        }
    }
}

impl ReproduceOptions {
    /// Checks the options before anything flies: the metric options, a positive `tilt_limit`,
    /// at least one scenario, known controller keys, and gains only for SMC keys, of their law
    /// and valid. Scenario names are checked when [`run`](super::run) builds the presets.
    pub fn validate(&self) -> Result<(), ControlError> {
        self.metrics.validate()?;
        self.sim()?;
        if let Some(w) = &self.wind {
            w.spec()?;
        }
        positive("tilt_limit", self.tilt_limit)?;
        if self.scenarios.is_empty() {
            return Err(ControlError::invalid("scenarios", "is empty"));
        }
        if self.controllers.is_empty() {
            return Err(ControlError::invalid("controllers", "is empty"));
        }
        for c in &self.controllers {
            controller_key(c)?;
        }
        for (k, g) in &self.gains.0 {
            let law = controller_key(k)?.1.ok_or_else(|| {
                ControlError::invalid("gains", format!("`{k}` takes no SMC gains"))
            })?;
            if g.law != law {
                return Err(ControlError::invalid(
                    format!("gains.{k}"),
                    format!("are {} gains", g.law.name()),
                ));
            }
            g.validate()?;
        }
        Ok(())
    }

    pub(super) fn sim(&self) -> Result<SimConfig, ControlError> {
        Ok(SimOptions {
            backend: self.backend,
            ground: self.ground,
            actuator: self.actuation.mode(),
            vehicle: self.vehicle.clone(),
            aero: self.aero,
            ..SimOptions::default()
        }
        .build()?)
    }

    /// The gains flown for an SMC key.
    pub(super) fn smc_gains(&self, key: &str, law: LawKind) -> SmcGains {
        self.gains
            .get(key)
            .cloned()
            .unwrap_or_else(|| SmcGains::paper(law))
    }
}

/// The normalised key of a controller name and its law (`None` for `pid`, `se3`).
pub(super) fn controller_key(name: &str) -> Result<(&'static str, Option<LawKind>), ControlError> {
    let n = name.trim().to_ascii_lowercase().replace('_', "-");
    let i = ControllerSpec::NAMES
        .iter()
        .position(|k| *k == n)
        .ok_or_else(|| ControlError::unknown("controller", name, &ControllerSpec::NAMES))?;
    Ok((ControllerSpec::NAMES[i], LawKind::ALL.get(i).copied()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn actuation_names_aliases_and_error() {
        assert_eq!(Actuation::NAMES, ["ideal", "rotors"]);
        for a in [Actuation::Ideal, Actuation::Rotors] {
            assert_eq!(a.name().parse::<Actuation>().unwrap(), a);
            assert_eq!(
                serde_json::to_string(&a).unwrap(),
                format!("\"{}\"", a.name())
            );
            assert_eq!(Actuation::of_mode(a.mode()), a);
        }
        assert_eq!(" Wrench ".parse::<Actuation>().unwrap(), Actuation::Ideal);
        assert_eq!(
            "ROTOR_SPEEDS".parse::<Actuation>().unwrap(),
            Actuation::Rotors
        );
        let e = "magic".parse::<Actuation>().unwrap_err().to_string();
        assert_eq!(
            e,
            "unknown actuation `magic` (expected one of: ideal, rotors)"
        );
    }
}
