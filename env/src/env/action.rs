//! Actions: what the four normalised components mean, their physical ranges, and the loops an
//! action mode runs inside the environment at the physics rate ([`InnerLoop`]: the attitude
//! mode's attitude loop, the residual mode's base controller).

use serde::{Deserialize, Serialize};

use crate::actuator::{ActuatorMode, Command};
use crate::mixer::{RotorMixer, Wrench};
use crate::reference::RefPoint;
use crate::sim::Simulator;
use crate::state::Measurement;

/// Length of the action vector.
pub const ACT_DIM: usize = 4;

/// What the four normalised action components mean. Every component is in `[-1, 1]`; values
/// outside are clipped to it (the only change the environment makes to an action).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ActionMode {
    /// `ω_i = (a_i + 1)/2 · ω_max`, rotor speeds clamped to `[0, ω_max]` by construction.
    #[default]
    RotorSpeeds,
    /// `U1 = (a0 + 1)/2 · 4bω_max²`, `U2, U3 = a · bω_max²`, `U4 = a3 · 2dω_max²`, applied as an
    /// ideal wrench.
    Wrench,
    /// The wrench of `Wrench` (collective thrust and body moments) asked of the rotors: the
    /// rotor mixer turns it into speeds clamped to `[0, ω_max]` (prioritised: roll and pitch,
    /// then thrust, then yaw), the path the controllers' commands take on rotors.
    ThrustMoments,
    /// Collective thrust `U1` as in `Wrench`, roll and pitch set-points `a1, a2 · max_tilt`, yaw
    /// set-point `ψ_ref + a3 · π`; an attitude loop inside tracks them at the physics rate and the
    /// rotors are clamped to `[0, ω_max]`.
    Attitude,
    /// A bounded correction to a base controller's wrench: a flight controller
    /// ([`BaseController`], e.g. the rotor-tuned SSF-SMC) runs inside the environment at the
    /// physics rate, and the action adds `δU = a ⊙ β · [2bω_max², bω_max², bω_max², 2dω_max²]`
    /// (β the bound, a fraction of each wrench component's half-range in the `wrench` mode) to
    /// its `[U1..U4]`; the sum goes through the controller's rotor allocation and clamping. The
    /// action `0` flies the base controller exactly.
    Residual,
}

crate::named_enum!(ActionMode: "action mode" {
    RotorSpeeds => "rotor_speeds",
    Wrench => "wrench",
    ThrustMoments => "thrust_moments",
    Attitude => "attitude",
    Residual => "residual",
});

impl ActionMode {
    /// The actuator that realises this mode.
    pub fn actuator_mode(&self) -> ActuatorMode {
        match self {
            ActionMode::Wrench => ActuatorMode::Wrench,
            ActionMode::RotorSpeeds
            | ActionMode::ThrustMoments
            | ActionMode::Attitude
            | ActionMode::Residual => ActuatorMode::RotorSpeeds,
        }
    }
}

/// The physical ranges behind the normalised actions of an environment: one place for the
/// mapping in both directions (the env's `step` and a controller acting through the env).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActionScale {
    /// The action mode the ranges are for.
    pub mode: ActionMode,
    /// Upper rotor speed ω_max, rad/s.
    pub omega_max: f64,
    /// Lower (idle) rotor speed ω_min, rad/s: the rotor-speed box is `[ω_min, ω_max]`.
    pub omega_min: f64,
    /// With `hover_centred`: each rotor's hover speed (rad/s) and the hover thrust (N), where
    /// `a = 0` maps to; `None`: the boxes map linearly.
    pub hover: Option<([f64; 4], f64)>,
    /// `b ω_max²`: one rotor's largest thrust, N (U1 spans `[0, 4bω_max²]`, U2 and U3
    /// `±bω_max²`).
    pub rotor_thrust: f64,
    /// `2 d ω_max²`: the yaw moment range ±, N·m.
    pub yaw_moment: f64,
    /// Roll/pitch set-point range ±, rad (attitude mode).
    pub max_tilt: f64,
    /// The residual mode's bound β: the correction's largest share of each wrench component's
    /// half-range (`2bω_max²`, `bω_max²`, `bω_max²`, `2dω_max²`).
    pub residual_bound: f64,
}

/// What an attitude-mode action asks for: a collective thrust held over the environment step
/// and attitude set-points the inner loop tracks at every physics step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeTarget {
    /// Collective thrust U1, N.
    pub thrust: f64,
    /// Roll set-point φd, rad.
    pub roll: f64,
    /// Pitch set-point θd, rad.
    pub pitch: f64,
    /// Yaw set-point relative to the reference yaw, `ψd − ψ_ref`, rad.
    pub yaw_offset: f64,
}

impl AttitudeTarget {
    /// The set-points `[φd, θd, ψd]`, rad, when the reference yaw is `yaw_ref`.
    pub fn setpoint(&self, yaw_ref: f64) -> [f64; 3] {
        [self.roll, self.pitch, yaw_ref + self.yaw_offset]
    }
}

impl ActionScale {
    /// The ranges of action mode `mode` for a vehicle of thrust and drag coefficients `b`, `d`
    /// with rotor limit `omega_max` (rad/s) and attitude set-point range `max_tilt` (rad); an
    /// env's is `ActionScale::new(&config)`.
    pub(crate) fn from_parts(
        mode: ActionMode,
        [omega_min, omega_max]: [f64; 2],
        b: f64,
        d: f64,
        max_tilt: f64,
        hover: Option<([f64; 4], f64)>,
        residual_bound: f64,
    ) -> Self {
        Self {
            mode,
            omega_max,
            omega_min,
            hover,
            rotor_thrust: b * omega_max * omega_max,
            yaw_moment: 2.0 * d * omega_max * omega_max,
            max_tilt,
            residual_bound,
        }
    }

    /// The command of a normalised action (in attitude mode the wrench's U1; U2..U4 come from
    /// the attitude loop; in residual mode the correction [`residual`](Self::residual), which
    /// the base controller's wrench receives).
    pub fn command(&self, a: &[f64; ACT_DIM]) -> Command {
        match self.mode {
            ActionMode::RotorSpeeds => Command::RotorSpeeds(std::array::from_fn(|i| {
                from_unit(
                    a[i],
                    self.omega_min,
                    self.hover.map(|h| h.0[i]),
                    self.omega_max,
                )
            })),
            ActionMode::Wrench | ActionMode::ThrustMoments | ActionMode::Attitude => {
                Command::Wrench([
                    self.thrust(a[0]),
                    a[1] * self.rotor_thrust,
                    a[2] * self.rotor_thrust,
                    a[3] * self.yaw_moment,
                ])
            }
            ActionMode::Residual => Command::Wrench(self.residual(a)),
        }
    }

    /// Residual mode: the correction `δU` (N, N, N, N·m) of a normalised action, at most
    /// `residual_bound` of each wrench component's half-range.
    pub fn residual(&self, a: &[f64; ACT_DIM]) -> Wrench {
        let b = self.residual_bound;
        [
            a[0] * b * 2.0 * self.rotor_thrust,
            a[1] * b * self.rotor_thrust,
            a[2] * b * self.rotor_thrust,
            a[3] * b * self.yaw_moment,
        ]
    }

    /// Attitude mode: the set-points `[φd, θd, ψd]` of a normalised action.
    pub fn attitude_setpoint(&self, a: &[f64; ACT_DIM], yaw_ref: f64) -> [f64; 3] {
        self.attitude_target(a).setpoint(yaw_ref)
    }

    /// Attitude mode: the thrust and set-points of a normalised action.
    pub fn attitude_target(&self, a: &[f64; ACT_DIM]) -> AttitudeTarget {
        AttitudeTarget {
            thrust: self.thrust(a[0]),
            roll: a[1] * self.max_tilt,
            pitch: a[2] * self.max_tilt,
            yaw_offset: a[3] * std::f64::consts::PI,
        }
    }

    /// Collective thrust U1, N, of the normalised thrust component `a0`.
    fn thrust(&self, a0: f64) -> f64 {
        from_unit(a0, 0.0, self.hover.map(|h| h.1), 4.0 * self.rotor_thrust)
    }

    /// The normalised action (not clipped) that asks for `command` (rotor speeds and wrench
    /// modes) or for thrust `command`'s U1 and `setpoint` (attitude mode); `mixer` converts
    /// between wrench and rotor speeds. In residual mode the base controller gives the command
    /// and the action that leaves it unchanged is `0`, whatever `command` is.
    pub fn action(
        &self,
        command: Command,
        setpoint: [f64; 3],
        yaw_ref: f64,
        mixer: &RotorMixer,
    ) -> [f64; ACT_DIM] {
        let wrench = |c: Command| match c {
            Command::Wrench(u) => u,
            Command::RotorSpeeds(w) => mixer.wrench(w),
        };
        let thrust =
            |u: [f64; 4]| to_unit(u[0], 0.0, self.hover.map(|h| h.1), 4.0 * self.rotor_thrust);
        match self.mode {
            ActionMode::RotorSpeeds => {
                let w = match command {
                    Command::RotorSpeeds(w) => w,
                    Command::Wrench(u) => mixer.rotor_speeds(u, self.omega_max),
                };
                std::array::from_fn(|i| {
                    to_unit(
                        w[i],
                        self.omega_min,
                        self.hover.map(|h| h.0[i]),
                        self.omega_max,
                    )
                })
            }
            ActionMode::Wrench | ActionMode::ThrustMoments => {
                let u = wrench(command);
                [
                    thrust(u),
                    u[1] / self.rotor_thrust,
                    u[2] / self.rotor_thrust,
                    u[3] / self.yaw_moment,
                ]
            }
            ActionMode::Attitude => [
                thrust(wrench(command)),
                setpoint[0] / self.max_tilt,
                setpoint[1] / self.max_tilt,
                (setpoint[2] - yaw_ref) / std::f64::consts::PI,
            ],
            ActionMode::Residual => [0.0; ACT_DIM],
        }
    }
}

/// `[-1, 1] → [0, 1]`.
fn half(x: f64) -> f64 {
    0.5 * (x + 1.0)
}

/// `a ∈ [−1, 1]` onto `[lo, hi]`: linearly, or with `mid` at `a = 0` (`[−1, 0] → [lo, mid]`,
/// `[0, 1] → [mid, hi]`).
fn from_unit(a: f64, lo: f64, mid: Option<f64>, hi: f64) -> f64 {
    match mid {
        None => lo + half(a) * (hi - lo),
        Some(m) if a <= 0.0 => m + a * (m - lo),
        Some(m) => m + a * (hi - m),
    }
}

/// The inverse of [`from_unit`] (not clipped).
fn to_unit(v: f64, lo: f64, mid: Option<f64>, hi: f64) -> f64 {
    match mid {
        None => 2.0 * (v - lo) / (hi - lo) - 1.0,
        Some(m) if v <= m => (v - m) / (m - lo),
        Some(m) => (v - m) / (hi - m),
    }
}

/// An inner attitude loop for [`ActionMode::Attitude`]: body moments from attitude set-points.
/// The controllers crate implements it with the MSMC attitude channels.
pub trait AttitudeLoop: Send + Sync + std::fmt::Debug {
    /// `[U2, U3, U4]` that steer the measured attitude to `setpoint = [φd, θd, ψd]`
    /// (set-point rates taken as zero).
    fn torques(&mut self, setpoint: [f64; 3], measurement: &Measurement, dt: f64) -> [f64; 3];
    /// Forget any internal state (filters, integrators).
    fn reset(&mut self);
    /// A boxed copy (the vector env clones its template).
    fn boxed_clone(&self) -> Box<dyn AttitudeLoop>;
}

/// The residual mode's settings ([`ActionMode::Residual`]): which controller is the base, with
/// which gains, and how large a correction the action may add.
///
/// ```
/// use quadsmc_env::ResidualOptions;
/// let r: ResidualOptions = serde_json::from_str(r#"{"controller": "msmc", "bound": 0.05}"#)?;
/// assert_eq!((r.gains.as_str(), r.bound), ("rotors", 0.05));
/// # Ok::<(), serde_json::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ResidualOptions {
    /// The base controller by name (`smc`, `s-smc`, `ssf-smc`, `msmc`, `pid`, `se3`), or an
    /// SMC gains `.json` file.
    pub controller: String,
    /// Its gain set (`rotors`: tuned on rotors for the vehicle flown; `paper`), or an SMC gains
    /// `.json` file.
    pub gains: String,
    /// β in `(0, 1]`: the correction's largest share of each wrench component's half-range.
    pub bound: f64,
}

impl Default for ResidualOptions {
    /// The rotor-tuned SSF-SMC, β = 0.1.
    fn default() -> Self {
        Self {
            controller: "ssf-smc".into(),
            gains: "rotors".into(),
            bound: 0.1,
        }
    }
}

impl ResidualOptions {
    /// Checks the bound (the controllers crate checks the names when it builds the base).
    pub fn validate(&self) -> Result<(), crate::error::ConfigError> {
        if !(self.bound.is_finite() && self.bound > 0.0 && self.bound <= 1.0) {
            return Err(crate::error::ConfigError::invalid(
                "residual.bound",
                format!("must be in (0, 1], got {}", self.bound),
            ));
        }
        Ok(())
    }
}

/// A flight controller run inside an environment at the physics rate as the base of
/// [`ActionMode::Residual`]: its wrench, corrected by the action, goes through its own output
/// stage. The controllers crate implements it for any of its controllers (`ResidualBase`).
pub trait BaseController: Send + Sync + std::fmt::Debug {
    /// The wrench `[U1..U4]` the controller asks for at `measurement` and `reference`, `dt`
    /// after its previous call (its state advances).
    fn wrench(&mut self, measurement: &Measurement, reference: &RefPoint, dt: f64) -> Wrench;
    /// The actuator command that realises wrench `u` (the controller's rotor allocation and
    /// clamping to `[ω_min, ω_max]`).
    fn command(&self, u: Wrench) -> Command;
    /// Forget any internal state (integrators, filters, the tracked yaw).
    fn reset(&mut self);
    /// A boxed copy (the vector env clones its template).
    fn boxed_clone(&self) -> Box<dyn BaseController>;
}

/// What an action mode runs inside the environment at every physics step: the attitude mode's
/// attitude loop or the residual mode's base controller.
#[derive(Debug)]
pub enum InnerLoop {
    /// [`ActionMode::Attitude`]'s loop.
    Attitude(Box<dyn AttitudeLoop>),
    /// [`ActionMode::Residual`]'s base controller.
    Residual(Box<dyn BaseController>),
}

impl Clone for InnerLoop {
    fn clone(&self) -> Self {
        match self {
            Self::Attitude(l) => Self::Attitude(l.boxed_clone()),
            Self::Residual(c) => Self::Residual(c.boxed_clone()),
        }
    }
}

/// How an environment turns actions into commands: held as decoded, through the attitude
/// loop, or as the correction of the base controller. The loop exists exactly when the mode
/// needs it.
#[derive(Debug)]
pub(crate) enum Actuation {
    /// Rotor speeds or wrench: the decoded command is held for every physics step.
    Hold,
    /// Attitude mode: the loop computes the moments at every physics step.
    Attitude(Box<dyn AttitudeLoop>),
    /// Residual mode: the base controller's wrench at every physics step, plus the correction.
    Residual(Box<dyn BaseController>),
}

/// One environment step's action, decoded: what each mode needs over the substeps.
#[derive(Clone, Copy, Debug)]
pub(crate) enum DecodedAction {
    /// The command held for every physics step.
    Hold(Command),
    /// The thrust and set-points the attitude loop tracks.
    Attitude(AttitudeTarget),
    /// The correction added to the base controller's wrench.
    Residual(Wrench),
}

impl Actuation {
    /// The actuation of `mode` with `inner`, the loop it needs (`None` for the modes that need
    /// none; a loop given to a mode that does not use it is dropped).
    pub(crate) fn new(
        mode: ActionMode,
        inner: Option<InnerLoop>,
    ) -> Result<Self, crate::error::ConfigError> {
        let missing = |what: &str| {
            Err(crate::error::ConfigError::invalid(
                "action_mode",
                format!(
                    "`{}` needs {what} (quadsmc_controllers builds it)",
                    mode.name()
                ),
            ))
        };
        match (mode, inner) {
            (ActionMode::Attitude, Some(InnerLoop::Attitude(l))) => Ok(Actuation::Attitude(l)),
            (ActionMode::Attitude, _) => missing("an attitude loop"),
            (ActionMode::Residual, Some(InnerLoop::Residual(c))) => Ok(Actuation::Residual(c)),
            (ActionMode::Residual, _) => missing("a base controller"),
            (ActionMode::RotorSpeeds | ActionMode::Wrench | ActionMode::ThrustMoments, _) => {
                Ok(Actuation::Hold)
            }
        }
    }

    /// Decodes the clipped normalised action `a` with `scale`.
    pub(crate) fn decode(&self, scale: &ActionScale, a: &[f64; ACT_DIM]) -> DecodedAction {
        match self {
            Actuation::Hold => DecodedAction::Hold(scale.command(a)),
            Actuation::Attitude(_) => DecodedAction::Attitude(scale.attitude_target(a)),
            Actuation::Residual(_) => DecodedAction::Residual(scale.residual(a)),
        }
    }

    /// Forgets the loop's state, if there is a loop.
    pub(crate) fn reset(&mut self) {
        match self {
            Actuation::Hold => {}
            Actuation::Attitude(inner) => inner.reset(),
            Actuation::Residual(base) => base.reset(),
        }
    }

    /// The command of the next physics step of `sim` under `decoded` (the inner loop measures
    /// the state).
    pub(crate) fn command(&mut self, decoded: &DecodedAction, sim: &mut Simulator) -> Command {
        match (decoded, self) {
            (DecodedAction::Hold(command), _) => *command,
            (DecodedAction::Attitude(target), Actuation::Attitude(inner)) => {
                let m = sim.measure();
                let yaw_ref = sim.reference().yaw[0];
                let [u2, u3, u4] = inner.torques(target.setpoint(yaw_ref), &m, sim.dt());
                Command::Wrench([target.thrust, u2, u3, u4])
            }
            (DecodedAction::Residual(delta), Actuation::Residual(base)) => {
                let m = sim.measure();
                let mut u = base.wrench(&m, &sim.reference(), sim.dt());
                // A zero component leaves the base's wrench untouched, bit for bit (−0 too):
                // the zero action is the base controller's own flight.
                for (ui, di) in u.iter_mut().zip(delta) {
                    if *di != 0.0 {
                        *ui += di;
                    }
                }
                base.command(u)
            }
            (DecodedAction::Attitude(_) | DecodedAction::Residual(_), _) => {
                unreachable!("an inner-loop action is decoded only with its loop")
            }
        }
    }
}
