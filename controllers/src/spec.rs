//! Controllers by description: what to build, serialisable, for batches and front ends.

use quadsmc_env::{QuadParams, Scenario, VehicleKind};
use serde::{Deserialize, Serialize};

use crate::baselines::pid::{PidController, PidGains};
use crate::baselines::se3::{Se3Controller, Se3Gains};
use crate::cascade::allocation::OutputMode;
use crate::cascade::setpoints::CascadeOptions;
use crate::controller::Controller;
use crate::error::ControlError;
use crate::sliding_mode::presets::SmcGains;
use crate::sliding_mode::reaching::LawKind;
use crate::sliding_mode::smc::SlidingModeController;

/// One of the six controllers with its settings.
///
/// In JSON: `{"type": "smc", "gains": {...}}`, `{"type": "pid"}`, `{"type": "se3"}`.
///
/// ```
/// use quadsmc_controllers::{ControllerSpec, OutputMode};
/// use quadsmc_env::{QuadParams, Scenario, VehicleKind};
/// let spec = ControllerSpec::by_name("ssf-smc").unwrap();
/// let c = spec.build(&QuadParams::default(), &Scenario::preset("hover").unwrap(), OutputMode::Wrench).unwrap();
/// assert_eq!(c.name(), "SSF-SMC");
/// assert!(ControllerSpec::by_name("lqr").is_err());
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ControllerSpec {
    /// A sliding-mode controller; ε from the gains or else the scenario.
    Smc {
        /// The gains (with the reaching law).
        gains: SmcGains,
        /// The cascade options.
        #[serde(default)]
        cascade: CascadeOptions,
    },
    /// The cascaded PID baseline.
    Pid {
        /// Its gains.
        #[serde(default)]
        gains: PidGains,
    },
    /// `gains: None` scales the default gains to the nominal vehicle.
    Se3 {
        /// Its gains.
        #[serde(default)]
        gains: Option<Se3Gains>,
    },
}

impl ControllerSpec {
    /// Accepted by [`ControllerSpec::by_name`] (besides a `.json` gains file).
    pub const NAMES: [&'static str; 6] = ["smc", "s-smc", "ssf-smc", "msmc", "pid", "se3"];

    /// A paper SMC (Table 2) with the paper cascade.
    pub fn paper(law: LawKind) -> Self {
        Self::smc(SmcGains::paper(law))
    }

    /// An SMC with the `rotors` gains ([`SmcGains::rotors`]) and the rotor cascade
    /// ([`CascadeOptions::rotor`]): the sliding-mode controllers for clamped rotors.
    pub fn rotors(law: LawKind) -> Self {
        Self::Smc {
            gains: SmcGains::rotors(law),
            cascade: CascadeOptions::rotor(),
        }
    }

    /// [`ControllerSpec::rotors`] for `vehicle`: its `rotors` gains
    /// ([`SmcGains::rotors_for`]) with the rotor cascade.
    pub fn rotors_for(vehicle: VehicleKind, law: LawKind) -> Result<Self, ControlError> {
        Ok(Self::Smc {
            gains: SmcGains::rotors_for(vehicle, law)?,
            cascade: CascadeOptions::rotor(),
        })
    }

    /// Names of the gain sets [`ControllerSpec::with_gain_set`] takes.
    pub const GAIN_SETS: [&'static str; 3] = ["paper", "default", "rotors"];

    /// This controller with a named gain set: `paper` or `default` (Table 2 for the sliding-mode
    /// controllers, the defaults for PID and SE(3)) or `rotors` (the SMCs' gains tuned for
    /// clamped rotors with the rotor cascade, [`ControllerSpec::rotors`]; PID and SE(3) keep
    /// their defaults, which fly the rotors as they are).
    pub fn with_gain_set(self, set: &str) -> Result<Self, ControlError> {
        self.with_gain_set_for(set, VehicleKind::Paper)
    }

    /// [`ControllerSpec::with_gain_set`] on `vehicle`: `rotors` are that vehicle's
    /// ([`SmcGains::rotors_for`]).
    pub fn with_gain_set_for(self, set: &str, vehicle: VehicleKind) -> Result<Self, ControlError> {
        match (set, self) {
            ("paper" | "default", s) => Ok(s),
            ("rotors", Self::Smc { gains, .. }) => Self::rotors_for(vehicle, gains.law),
            ("rotors", s) => Ok(s),
            (other, _) => Err(ControlError::unknown("gain set", other, &Self::GAIN_SETS)),
        }
    }

    /// An SMC with `gains` and the paper cascade.
    pub fn smc(gains: SmcGains) -> Self {
        Self::Smc {
            gains,
            cascade: CascadeOptions::paper(),
        }
    }

    /// The four paper SMCs, then PID and SE(3) with default gains.
    pub fn all() -> [Self; 6] {
        [
            Self::paper(LawKind::Sign),
            Self::paper(LawKind::Saturation),
            Self::paper(LawKind::SmoothSign),
            Self::paper(LawKind::ModifiedExponential),
            Self::Pid {
                gains: PidGains::default(),
            },
            Self::Se3 { gains: None },
        ]
    }

    /// `smc`, `s-smc`, `ssf-smc`, `msmc` (paper gains), `pid`, `se3`, or the path of an SMC gains
    /// JSON file.
    pub fn by_name(name: &str) -> Result<Self, ControlError> {
        let n = name.trim().to_ascii_lowercase().replace('_', "-");
        match n.as_str() {
            "pid" => Ok(Self::Pid {
                gains: PidGains::default(),
            }),
            "se3" | "se(3)" | "geometric" => Ok(Self::Se3 { gains: None }),
            _ if name.ends_with(".json") => Ok(Self::smc(SmcGains::load(name)?)),
            _ => match name.parse::<LawKind>() {
                Ok(law) => Ok(Self::paper(law)),
                Err(_) => Err(ControlError::unknown("controller", name, &Self::NAMES)),
            },
        }
    }

    /// This controller with its gains completed from `patch`, a JSON object of some fields of the
    /// gains' JSON form (`{"lambda": [...]}`, `{"position_kp": [...]}`, ...): the fields given
    /// replace those of the current gains (for SE(3) without gains, the defaults scaled to
    /// `nominal`), the others are kept. The result is validated; an unknown field is an error.
    pub fn with_gains_patch(
        self,
        patch: serde_json::Map<String, serde_json::Value>,
        nominal: &QuadParams,
    ) -> Result<Self, ControlError> {
        fn merged<T: Serialize>(
            base: &T,
            patch: serde_json::Map<String, serde_json::Value>,
        ) -> serde_json::Value {
            let mut full = serde_json::to_value(base).expect("gains serialise");
            if let Some(obj) = full.as_object_mut() {
                obj.extend(patch);
            }
            full
        }
        let invalid = |e: serde_json::Error| ControlError::invalid("gains", e.to_string());
        Ok(match self {
            Self::Smc { gains, cascade } => {
                let full = merged(&gains, patch);
                let gains = SmcGains::from_json(&full.to_string())?;
                Self::Smc { gains, cascade }
            }
            Self::Pid { gains } => {
                let gains: PidGains =
                    serde_json::from_value(merged(&gains, patch)).map_err(invalid)?;
                gains.validate()?;
                Self::Pid { gains }
            }
            Self::Se3 { gains } => {
                let base = gains.unwrap_or_else(|| Se3Gains::for_params(nominal));
                let gains: Se3Gains =
                    serde_json::from_value(merged(&base, patch)).map_err(invalid)?;
                gains.validate()?;
                Self::Se3 { gains: Some(gains) }
            }
        })
    }

    /// Display name of the controller this builds.
    pub fn name(&self) -> String {
        match self {
            Self::Smc { gains, .. } => gains.name.clone(),
            Self::Pid { .. } => "PID".into(),
            Self::Se3 { .. } => "SE3".into(),
        }
    }

    /// The controller for a vehicle with nominal parameters `nominal` flying `scenario`
    /// (which gives ε to the smooth laws), handing `output` to the actuators.
    pub fn build(
        &self,
        nominal: &QuadParams,
        scenario: &Scenario,
        output: OutputMode,
    ) -> Result<Box<dyn Controller>, ControlError> {
        Ok(match self {
            Self::Smc { gains, cascade } => Box::new(
                SlidingModeController::builder(gains.clone())
                    .epsilon(scenario.epsilon)
                    .cascade(*cascade)
                    .output(output)
                    .build(nominal)?,
            ),
            Self::Pid { gains } => Box::new(PidController::new(*gains, nominal, output)?),
            Self::Se3 { gains } => {
                let g = gains.unwrap_or_else(|| Se3Gains::for_params(nominal));
                Box::new(Se3Controller::new(g, nominal, output)?)
            }
        })
    }
}
