//! Actuators: how a command becomes the wrench that acts on the body.
//!
//! * [`ActuatorMode::Wrench`] (ideal): `U1..U4` are applied exactly as commanded, as in the paper.
//!   The rotor speeds behind the rotor gyroscopic torque come from inverting the mixing, a
//!   negative `ω²` taken as zero (docs/PAPER.md §1, a documented choice).
//! * [`ActuatorMode::RotorSpeeds`] (realistic): each rotor speed is clamped to `[ω_min, ω_max]` and the
//!   wrench follows from the mixing of eq 24, so saturation is physical. A wrench command is
//!   turned into rotor speeds by [`RotorMixer::prioritised_speeds`] (roll/pitch, then thrust,
//!   then yaw) so that a saturated moment does not take the thrust with it.
//!
//! Either mode can add a first-order motor lag (time constant `τ`, off by default), on the rotor
//! speeds in rotor mode and on the four wrench components in ideal mode. Rotor mode also has an
//! idle speed `ω_min` (rotors clamp to `[ω_min, ω_max]`) and an optional rate limit on the rotor
//! speeds (`max_rotor_acceleration`, rad/s², after the lag). Both come from the vehicle
//! ([`crate::vehicle::Vehicle`]).

use serde::{Deserialize, Serialize};

use crate::error::{positive, ConfigError};
use crate::mixer::{RotorMixer, Wrench};
use crate::params::QuadParams;

/// Default upper rotor speed, rad/s: thrust-to-weight ≈ 3.0 with Table 1's `b` and `m`
/// (hover is ≈ 231 rad/s), a common margin for agile quadcopters.
pub const DEFAULT_OMEGA_MAX: f64 = 400.0;

/// Which physical quantity the actuator realises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ActuatorMode {
    /// `U1..U4` applied as given (the paper's model).
    #[default]
    Wrench,
    /// Rotor speeds clamped to `[0, ω_max]`, wrench from the mixing.
    RotorSpeeds,
}

crate::named_enum!(ActuatorMode: "actuator mode" {
    Wrench => "wrench",
    RotorSpeeds => "rotor_speeds",
});

/// What a controller or agent asks of the actuators.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Command {
    /// `[U1, U2, U3, U4]`.
    Wrench(Wrench),
    /// `[ω1, ω2, ω3, ω4]`, rad/s.
    RotorSpeeds([f64; 4]),
}

/// Actuator settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ActuatorConfig {
    /// Which quantity the actuator realises (the env sets it from its action mode).
    pub mode: ActuatorMode,
    /// Upper rotor speed, rad/s (rotor mode only).
    pub omega_max: f64,
    /// Lower (idle) rotor speed, rad/s (rotor mode only): armed motors do not stop.
    #[serde(default)]
    pub omega_min: f64,
    /// First-order motor lag time constant, s; `None` for instantaneous actuators.
    pub motor_time_constant: Option<f64>,
    /// Largest change of a rotor's speed, rad/s² (rotor mode only); `None` for no limit.
    #[serde(default)]
    pub max_rotor_acceleration: Option<f64>,
}

impl Default for ActuatorConfig {
    fn default() -> Self {
        Self {
            mode: ActuatorMode::Wrench,
            omega_max: DEFAULT_OMEGA_MAX,
            omega_min: 0.0,
            motor_time_constant: None,
            max_rotor_acceleration: None,
        }
    }
}

impl ActuatorConfig {
    /// Checks `omega_max` and the motor time constant (fields named `actuator.*`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.check("actuator.")
    }

    /// The one rule for the rotor limit and the motor lag, the fields named with `prefix`
    /// (`""` for a front end's keywords, `"actuator."` for the configuration's JSON form).
    pub fn check(&self, prefix: &str) -> Result<(), ConfigError> {
        let field = |name: &str| format!("{prefix}{name}");
        positive(&field("omega_max"), self.omega_max)?;
        crate::limits::real_at_most(
            &field("omega_max"),
            self.omega_max,
            crate::limits::MAX_OMEGA,
        )?;
        crate::error::non_negative(&field("omega_min"), self.omega_min)?;
        if self.omega_min >= self.omega_max {
            return Err(ConfigError::invalid(
                field("omega_min"),
                format!(
                    "must be below omega_max ({}), got {}",
                    self.omega_max, self.omega_min
                ),
            ));
        }
        if let Some(a) = self.max_rotor_acceleration {
            positive(&field("max_rotor_acceleration"), a)?;
        }
        if let Some(tau) = self.motor_time_constant {
            positive(&field("motor_time_constant"), tau)?;
            crate::limits::real_at_most(
                &field("motor_time_constant"),
                tau,
                crate::limits::MAX_MOTOR_TIME_CONSTANT,
            )?;
        }
        Ok(())
    }
}

/// What the actuators deliver during one physics step.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ActuatorOutput {
    /// The wrench `[U1, U2, U3, U4]` acting on the body (N, N, N, N·m).
    pub wrench: Wrench,
    /// The rotor speeds behind it, rad/s (the gyroscopic torque's `Ω_r`).
    pub rotor_speeds: [f64; 4],
}

/// The actuator: a mode, a mixer and (with a lag) the state of the motors.
#[derive(Clone, Debug)]
pub struct Actuator {
    config: ActuatorConfig,
    mixer: RotorMixer,
    /// Lagged state: rotor speeds in rotor mode, the wrench in ideal mode.
    lagged: Option<[f64; 4]>,
    output: ActuatorOutput,
}

impl Actuator {
    /// Motors at rest, with the mixer of vehicle `params`.
    pub fn new(config: ActuatorConfig, params: &QuadParams) -> Self {
        let mut a = Self {
            config,
            mixer: RotorMixer::new(params),
            lagged: None,
            output: ActuatorOutput::default(),
        };
        a.reset(params);
        a
    }

    /// The settings.
    pub fn config(&self) -> &ActuatorConfig {
        &self.config
    }

    /// The mixer between rotor speeds and wrench.
    pub fn mixer(&self) -> &RotorMixer {
        &self.mixer
    }

    /// Motors at rest.
    pub fn reset(&mut self, params: &QuadParams) {
        self.mixer = RotorMixer::new(params);
        self.lagged = None;
        self.output = ActuatorOutput::default();
    }

    /// Sets the motors to the state that delivers `command` right away (e.g. a hover start).
    pub fn settle(&mut self, command: Command) {
        self.lagged = None;
        self.output = self.realise(command, None, None);
        self.lagged = Some(self.lag_target(&self.output));
    }

    fn lag_target(&self, out: &ActuatorOutput) -> [f64; 4] {
        match self.config.mode {
            ActuatorMode::Wrench => out.wrench,
            ActuatorMode::RotorSpeeds => out.rotor_speeds,
        }
    }

    /// Instantaneous response to `command`, then the lag if any (`alpha` = `1 − e^(−dt/τ)`),
    /// then the rate limit over `dt` if any (`None`: the motors are set, as by `settle`).
    fn realise(&self, command: Command, alpha: Option<f64>, dt: Option<f64>) -> ActuatorOutput {
        match self.config.mode {
            ActuatorMode::Wrench => {
                let target = match command {
                    Command::Wrench(u) => u,
                    Command::RotorSpeeds(w) => self.mixer.wrench(w),
                };
                let wrench = lag(self.lagged, target, alpha);
                ActuatorOutput {
                    wrench,
                    rotor_speeds: self.mixer.rotor_speeds(wrench, f64::INFINITY),
                }
            }
            ActuatorMode::RotorSpeeds => {
                let target = match command {
                    // A wrench beyond the rotors' reach keeps roll/pitch, then thrust, then
                    // yaw, rather than clamping each rotor on its own.
                    Command::Wrench(u) => self.mixer.prioritised_speeds(
                        u,
                        self.config.omega_min,
                        self.config.omega_max,
                    ),
                    Command::RotorSpeeds(w) => {
                        w.map(|x| x.clamp(self.config.omega_min, self.config.omega_max))
                    }
                };
                let mut speeds = lag(self.lagged, target, alpha);
                if let (Some(a), Some(dt)) = (self.config.max_rotor_acceleration, dt) {
                    let was = self.output.rotor_speeds;
                    let most = a * dt;
                    speeds =
                        std::array::from_fn(|i| was[i] + (speeds[i] - was[i]).clamp(-most, most));
                }
                ActuatorOutput {
                    wrench: self.mixer.wrench(speeds),
                    rotor_speeds: speeds,
                }
            }
        }
    }

    /// Advances the motors by `dt` under `command` and returns what acts during this step.
    pub fn step(&mut self, command: Command, dt: f64) -> ActuatorOutput {
        let alpha = self
            .config
            .motor_time_constant
            .map(|tau| 1.0 - (-dt / tau).exp());
        self.output = self.realise(command, alpha, Some(dt));
        if alpha.is_some() {
            self.lagged = Some(self.lag_target(&self.output));
        }
        self.output
    }

    /// The most recent output.
    pub fn output(&self) -> &ActuatorOutput {
        &self.output
    }
}

/// First-order lag, exact for a command held over the step; no lag (`alpha = None`) or no state
/// yet returns the target. Motors start from rest (zero) when a lag is configured.
fn lag(state: Option<[f64; 4]>, target: [f64; 4], alpha: Option<f64>) -> [f64; 4] {
    match alpha {
        None => target,
        Some(a) => {
            let s = state.unwrap_or([0.0; 4]);
            std::array::from_fn(|i| s[i] + a * (target[i] - s[i]))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotor_mode_clamps() {
        let p = QuadParams::default();
        let cfg = ActuatorConfig {
            mode: ActuatorMode::RotorSpeeds,
            ..Default::default()
        };
        let mut a = Actuator::new(cfg, &p);
        let out = a.step(Command::RotorSpeeds([500.0, -3.0, 100.0, 200.0]), 1e-3);
        assert_eq!(out.rotor_speeds, [400.0, 0.0, 100.0, 200.0]);
    }

    #[test]
    fn rotor_mode_keeps_attitude_moments_of_an_infeasible_wrench() {
        let p = QuadParams::default();
        let cfg = ActuatorConfig {
            mode: ActuatorMode::RotorSpeeds,
            ..Default::default()
        };
        let mut a = Actuator::new(cfg, &p);
        // A yaw demand far beyond reach: independent clamping would put two rotors at 0 and two
        // at ω_max and lose the hover thrust; the prioritised allocation keeps the thrust.
        let hover = p.m * p.g;
        let out = a.step(Command::Wrench([hover, 0.0, 0.0, 10.0]), 1e-3);
        assert!((out.wrench[0] - hover).abs() < 1e-9, "{:?}", out.wrench);
        assert!(out.wrench[3] > 0.0);
        assert!(out.rotor_speeds.iter().all(|w| (0.0..=400.0).contains(w)));
    }

    #[test]
    fn ideal_mode_applies_wrench_unchanged() {
        let p = QuadParams::default();
        let mut a = Actuator::new(ActuatorConfig::default(), &p);
        let out = a.step(Command::Wrench([-1.0, 2.0, 3.0, 0.5]), 1e-3);
        assert_eq!(out.wrench, [-1.0, 2.0, 3.0, 0.5]);
        assert!(out.rotor_speeds.iter().all(|w| w.is_finite() && *w >= 0.0));
    }

    #[test]
    fn lag_reaches_63_percent_after_tau() {
        let p = QuadParams::default();
        let cfg = ActuatorConfig {
            mode: ActuatorMode::RotorSpeeds,
            motor_time_constant: Some(0.02),
            ..Default::default()
        };
        let mut a = Actuator::new(cfg, &p);
        let mut out = ActuatorOutput::default();
        for _ in 0..20 {
            out = a.step(Command::RotorSpeeds([300.0; 4]), 1e-3);
        }
        let expect = 300.0 * (1.0 - (-1.0f64).exp());
        assert!((out.rotor_speeds[0] - expect).abs() < 1e-9);
    }
}
