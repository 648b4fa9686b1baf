//! The output stage: the controller's wrench `U1..U4` as an ideal wrench or as rotor speeds.

use quadsmc_env::{
    ActionMode, ActuatorConfig, ActuatorMode, Command, EnvConfig, QuadParams, RotorMixer, Wrench,
};
use serde::{Deserialize, Serialize};

use crate::error::{positive, ControlError};

/// How a wrench becomes rotor speeds when some rotor would leave `[0, ω_max]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Allocation {
    /// Invert eq 24 exactly, then clamp each rotor to `[0, ω_max]` (what the actuator does with
    /// a wrench command): every component of the wrench may come out wrong.
    Clamp,
    /// Roll and pitch first, then thrust, then yaw (the priority of common flight stacks):
    /// `U2`, `U3` are clamped to `±bω_max²` (each moves one pair of rotors symmetrically, by at
    /// most half the range), `U1` moves to the nearest value that leaves them room, `U4` gets
    /// what remains. Without
    /// attitude authority a quadcopter cannot recover; a thrust-first order leaves none when the
    /// z loop saturates (the paper's gains ask `U1` ≈ 40–70 N > 4bω_max² ≈ 19 N on the hover
    /// step), and a saturated yaw demand (> 100 N·m on a 5 rad step) must not take the rest.
    #[default]
    Prioritised,
}

/// What the controller hands to the actuators.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum OutputMode {
    /// `Command::Wrench(U1..U4)`, unlimited (the paper's model).
    #[default]
    Wrench,
    /// `Command::RotorSpeeds` through the nominal mixer, limited to `[omega_min, omega_max]`.
    RotorSpeeds {
        /// Upper rotor speed ω_max, rad/s.
        omega_max: f64,
        /// Idle rotor speed ω_min, rad/s.
        #[serde(default)]
        omega_min: f64,
        /// How a wrench that does not fit is cut down.
        allocation: Allocation,
    },
}

impl OutputMode {
    /// The natural output for an actuator: a wrench for ideal actuation, prioritised rotor speeds
    /// up to the actuator's `ω_max` for rotor actuation.
    pub fn for_actuator(actuator: &ActuatorConfig) -> Self {
        match actuator.mode {
            ActuatorMode::Wrench => OutputMode::Wrench,
            ActuatorMode::RotorSpeeds => OutputMode::RotorSpeeds {
                omega_max: actuator.omega_max,
                omega_min: actuator.omega_min,
                allocation: Allocation::Prioritised,
            },
        }
    }

    /// What a controller acting as a policy of an environment of `config` hands to the
    /// env's action mapping: prioritised rotor speeds up to the env's `ω_max` in the
    /// `rotor_speeds` mode, a wrench in the `wrench`, `thrust_moments` and `attitude` modes (the policy's wrench
    /// is turned into the attitude mode's thrust and set-points by `ActionScale::action`).
    pub fn for_env(config: &EnvConfig) -> Self {
        match config.action_mode {
            ActionMode::RotorSpeeds => OutputMode::RotorSpeeds {
                omega_max: config.sim.actuator.omega_max,
                omega_min: config.sim.actuator.omega_min,
                allocation: Allocation::Prioritised,
            },
            // Residual: the base controller flies; a controller acting as the policy adds no
            // correction (`ActionScale::action` is 0 in that mode).
            ActionMode::Wrench
            | ActionMode::ThrustMoments
            | ActionMode::Attitude
            | ActionMode::Residual => OutputMode::Wrench,
        }
    }

    /// Checks `omega_max` (field `output.omega_max`).
    pub fn validate(&self) -> Result<(), ControlError> {
        if let OutputMode::RotorSpeeds { omega_max, .. } = self {
            positive("output.omega_max", *omega_max)?;
        }
        Ok(())
    }
}

/// Turns wrenches into commands with the nominal mixer.
///
/// ```
/// use quadsmc_controllers::{Allocation, OutputMode, OutputStage};
/// use quadsmc_env::{Command, QuadParams};
/// let p = QuadParams::default();
/// let out = OutputStage::new(&p, OutputMode::RotorSpeeds { omega_max: 400.0, omega_min: 0.0, allocation: Allocation::Prioritised });
/// // A huge yaw demand: thrust is kept, yaw gets what is left.
/// let Command::RotorSpeeds(w) = out.command([p.m * p.g, 0.0, 0.0, 100.0]) else { unreachable!() };
/// let u = out.mixer().wrench(w);
/// assert!((u[0] - p.m * p.g).abs() < 1e-9 && u[3] > 0.0 && u[3] < 0.1);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputStage {
    mixer: RotorMixer,
    mode: OutputMode,
}

impl OutputStage {
    /// The stage for a vehicle with nominal parameters `params`.
    pub fn new(params: &QuadParams, mode: OutputMode) -> Self {
        Self {
            mixer: RotorMixer::new(params),
            mode,
        }
    }

    /// The output mode.
    pub fn mode(&self) -> OutputMode {
        self.mode
    }

    /// The nominal mixer.
    pub fn mixer(&self) -> &RotorMixer {
        &self.mixer
    }

    /// The command that realises `u` in this output mode.
    #[inline]
    pub fn command(&self, u: Wrench) -> Command {
        match self.mode {
            OutputMode::Wrench => Command::Wrench(u),
            OutputMode::RotorSpeeds {
                omega_max,
                allocation: Allocation::Clamp,
                ..
            } => Command::RotorSpeeds(self.mixer.rotor_speeds(u, omega_max)),
            OutputMode::RotorSpeeds {
                omega_max,
                omega_min,
                allocation: Allocation::Prioritised,
            } => Command::RotorSpeeds(self.mixer.prioritised_speeds(u, omega_min, omega_max)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stage(allocation: Allocation) -> OutputStage {
        OutputStage::new(
            &QuadParams::default(),
            OutputMode::RotorSpeeds {
                omega_max: 400.0,
                omega_min: 0.0,
                allocation,
            },
        )
    }

    #[test]
    fn feasible_wrenches_are_exact_in_both_allocations() {
        for a in [Allocation::Clamp, Allocation::Prioritised] {
            let out = stage(a);
            let u = [7.0, 0.2, -0.3, 0.01];
            let Command::RotorSpeeds(w) = out.command(u) else {
                panic!()
            };
            let back = out.mixer().wrench(w);
            for i in 0..4 {
                assert!((back[i] - u[i]).abs() < 1e-9, "{a:?} {i}");
            }
        }
    }

    #[test]
    fn prioritised_keeps_attitude_over_thrust() {
        let out = stage(Allocation::Prioritised);
        let p = QuadParams::default();
        // Full thrust and a roll demand: roll is kept, thrust gives way.
        let Command::RotorSpeeds(w) = out.command([100.0, 1.0, 0.0, 0.0]) else {
            panic!()
        };
        let back = out.mixer().wrench(w);
        assert!((back[1] - 1.0).abs() < 1e-9, "{back:?}");
        assert!(
            back[0] < 4.0 * p.b * 400.0 * 400.0 && back[0] > 15.0,
            "{back:?}"
        );
    }

    #[test]
    fn prioritised_keeps_thrust_and_attitude_under_a_yaw_overload() {
        let out = stage(Allocation::Prioritised);
        let u = [8.0, 1.0, -0.5, -150.0];
        let Command::RotorSpeeds(w) = out.command(u) else {
            panic!()
        };
        assert!(w.iter().all(|x| (0.0..=400.0).contains(x)));
        let back = out.mixer().wrench(w);
        assert!((back[0] - 8.0).abs() < 1e-9);
        assert!((back[1] - 1.0).abs() < 1e-9 && (back[2] + 0.5).abs() < 1e-9);
        assert!(back[3] < 0.0);
    }

    #[test]
    fn prioritised_clamps_thrust_and_survives_nan() {
        let out = stage(Allocation::Prioritised);
        let Command::RotorSpeeds(w) = out.command([1e3, f64::NAN, 0.0, 0.0]) else {
            panic!()
        };
        assert_eq!(w, [400.0; 4]);
        let Command::RotorSpeeds(w) = out.command([-5.0, 0.0, 0.0, 1.0]) else {
            panic!()
        };
        assert_eq!(w, [0.0; 4]);
        // Negative thrust with a roll demand: the least thrust that delivers the roll.
        let Command::RotorSpeeds(w) = out.command([-5.0, 1.0, 0.0, 0.0]) else {
            panic!()
        };
        let back = out.mixer().wrench(w);
        assert!(
            (back[1] - 1.0).abs() < 1e-9 && (back[0] - 2.0).abs() < 1e-9,
            "{back:?}"
        );
    }
}
