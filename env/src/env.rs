//! The reinforcement-learning interface: `reset(seed)` / `step(action)`.
//!
//! An environment step holds the action for `substeps` physics steps (zero-order hold), then
//! returns the observation, reward, `terminated` / `truncated` and an info record.

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::str::FromStr;

use crate::actuator::{ActuatorMode, Command};
use crate::error::{non_negative, positive, ConfigError, StepError};
use crate::math::{euler_rates, quat_from_euler_zyx, wrap_angle, DMat3, DVec3};
use crate::mixer::RotorMixer;
use crate::params::QuadParams;
use crate::reference::RefPoint;
use crate::scenario::Scenario;
use crate::sim::{SimConfig, Simulator};
use crate::state::Measurement;

/// Length of the observation vector.
pub const OBS_DIM: usize = 24;
/// Length of the action vector.
pub const ACT_DIM: usize = 4;
/// Seed of an environment reset without a seed before it was ever seeded.
pub const DEFAULT_SEED: u64 = 0;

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
    /// Collective thrust `U1` as in `Wrench`, roll and pitch set-points `a1, a2 · max_tilt`, yaw
    /// set-point `ψ_ref + a3 · π`; an attitude loop inside tracks them at the physics rate and the
    /// rotors are clamped to `[0, ω_max]`.
    Attitude,
}

impl ActionMode {
    pub const NAMES: [&'static str; 3] = ["rotor_speeds", "wrench", "attitude"];

    pub fn name(&self) -> &'static str {
        Self::NAMES[*self as usize]
    }

    /// The actuator that realises this mode.
    pub fn actuator_mode(&self) -> ActuatorMode {
        match self {
            ActionMode::Wrench => ActuatorMode::Wrench,
            ActionMode::RotorSpeeds | ActionMode::Attitude => ActuatorMode::RotorSpeeds,
        }
    }
}

impl FromStr for ActionMode {
    type Err = ConfigError;
    fn from_str(s: &str) -> Result<Self, ConfigError> {
        match s {
            "rotor_speeds" => Ok(Self::RotorSpeeds),
            "wrench" => Ok(Self::Wrench),
            "attitude" => Ok(Self::Attitude),
            _ => Err(ConfigError::unknown("action mode", s, &Self::NAMES)),
        }
    }
}

/// The physical ranges behind the normalised actions of an environment: one place for the
/// mapping in both directions (the env's `step` and a controller acting through the env).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActionScale {
    pub mode: ActionMode,
    /// Upper rotor speed ω_max, rad/s.
    pub omega_max: f64,
    /// `b ω_max²`: one rotor's largest thrust, N (U1 spans `[0, 4bω_max²]`, U2 and U3
    /// `±bω_max²`).
    pub rotor_thrust: f64,
    /// `2 d ω_max²`: the yaw moment range ±, N·m.
    pub yaw_moment: f64,
    /// Roll/pitch set-point range ±, rad (attitude mode).
    pub max_tilt: f64,
}

impl ActionScale {
    pub fn new(config: &EnvConfig) -> Self {
        let p = &config.sim.nominal;
        let wmax = config.sim.actuator.omega_max;
        Self {
            mode: config.action_mode,
            omega_max: wmax,
            rotor_thrust: p.b * wmax * wmax,
            yaw_moment: 2.0 * p.d * wmax * wmax,
            max_tilt: config.max_tilt_command,
        }
    }

    /// The command of a normalised action (in attitude mode the wrench's U1; U2..U4 come from
    /// the attitude loop).
    pub fn command(&self, a: &[f64; ACT_DIM]) -> Command {
        let half = |x: f64| 0.5 * (x + 1.0);
        match self.mode {
            ActionMode::RotorSpeeds => Command::RotorSpeeds(a.map(|x| half(x) * self.omega_max)),
            ActionMode::Wrench | ActionMode::Attitude => Command::Wrench([
                half(a[0]) * 4.0 * self.rotor_thrust,
                a[1] * self.rotor_thrust,
                a[2] * self.rotor_thrust,
                a[3] * self.yaw_moment,
            ]),
        }
    }

    /// Attitude mode: the set-points `[φd, θd, ψd]` of a normalised action.
    pub fn attitude_setpoint(&self, a: &[f64; ACT_DIM], yaw_ref: f64) -> [f64; 3] {
        [
            a[1] * self.max_tilt,
            a[2] * self.max_tilt,
            yaw_ref + a[3] * std::f64::consts::PI,
        ]
    }

    /// The normalised action (not clipped) that asks for `command` (rotor speeds and wrench
    /// modes) or for thrust `command`'s U1 and `setpoint` (attitude mode); `mixer` converts
    /// between wrench and rotor speeds.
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
        let thrust = |u: [f64; 4]| 2.0 * u[0] / (4.0 * self.rotor_thrust) - 1.0;
        match self.mode {
            ActionMode::RotorSpeeds => {
                let w = match command {
                    Command::RotorSpeeds(w) => w,
                    Command::Wrench(u) => mixer.rotor_speeds(u, self.omega_max),
                };
                w.map(|w| 2.0 * w / self.omega_max - 1.0)
            }
            ActionMode::Wrench => {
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
        }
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

/// When an episode ends early.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Termination {
    /// Largest tilt (angle of body z from vertical), rad.
    pub max_tilt: f64,
    /// Largest downward speed at ground contact, m/s.
    pub max_impact_speed: f64,
    /// Largest horizontal distance from the origin, m.
    pub max_horizontal: f64,
    /// Allowed altitude range `[min, max]`, m.
    pub altitude: [f64; 2],
}

impl Default for Termination {
    fn default() -> Self {
        Self {
            max_tilt: std::f64::consts::FRAC_PI_2,
            max_impact_speed: 3.0,
            max_horizontal: 50.0,
            altitude: [-1.0, 50.0],
        }
    }
}

/// Why an episode ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    Tilt,
    GroundImpact,
    OutOfBounds,
    NonFinite,
    /// Truncation: the episode's time ran out.
    TimeLimit,
}

impl EndReason {
    pub fn name(&self) -> &'static str {
        match self {
            EndReason::Tilt => "tilt",
            EndReason::GroundImpact => "ground_impact",
            EndReason::OutOfBounds => "out_of_bounds",
            EndReason::NonFinite => "non_finite",
            EndReason::TimeLimit => "time_limit",
        }
    }
}

/// Weights of the reward `r = −Δt (w_p|e_p|² + w_v|e_v|² + w_ψ wrap(e_ψ)² + w_tilt(φ² + θ²))
/// − w_u Δt |a − a_hover|² − w_crash [terminated]`, all from the true state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardWeights {
    pub position: f64,
    pub velocity: f64,
    pub yaw: f64,
    pub tilt: f64,
    pub control: f64,
    pub crash: f64,
}

impl Default for RewardWeights {
    fn default() -> Self {
        Self {
            position: 1.0,
            velocity: 0.05,
            yaw: 0.1,
            tilt: 0.0,
            control: 0.01,
            crash: 10.0,
        }
    }
}

/// Everything that defines an environment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvConfig {
    pub scenario: Scenario,
    /// Physics step, backend, actuator limits and lag, nominal parameters. The actuator mode is
    /// set from `action_mode`.
    #[serde(default)]
    pub sim: SimConfig,
    /// Physics steps per environment step (control period = `substeps × physics_dt`).
    #[serde(default = "default_substeps")]
    pub substeps: usize,
    /// Episode length, s; the scenario's duration when `None`.
    #[serde(default)]
    pub episode_seconds: Option<f64>,
    #[serde(default)]
    pub action_mode: ActionMode,
    #[serde(default)]
    pub termination: Termination,
    #[serde(default)]
    pub reward: RewardWeights,
    /// Domain randomisation: on reset each vehicle parameter of the plant is scaled by an
    /// independent `U[1 − r, 1 + r]` (0 = off). The controllers keep the nominal model.
    #[serde(default)]
    pub randomize: f64,
    /// Roll/pitch set-point range of the attitude mode, rad.
    #[serde(default = "default_max_tilt_command")]
    pub max_tilt_command: f64,
}

fn default_substeps() -> usize {
    10
}

fn default_max_tilt_command() -> f64 {
    0.6
}

impl EnvConfig {
    /// A scenario with defaults: 1 kHz physics, 100 Hz control, rapier, rotor-speed actions.
    pub fn new(scenario: Scenario) -> Self {
        Self {
            scenario,
            sim: SimConfig::default(),
            substeps: default_substeps(),
            episode_seconds: None,
            action_mode: ActionMode::default(),
            termination: Termination::default(),
            reward: RewardWeights::default(),
            randomize: 0.0,
            max_tilt_command: default_max_tilt_command(),
        }
    }

    /// Sets physics and control rates in Hz; the physics rate must be a multiple of the control
    /// rate.
    pub fn with_rates(mut self, physics_hz: f64, control_hz: f64) -> Result<Self, ConfigError> {
        self.substeps = crate::sim::control_substeps(physics_hz, control_hz)?;
        self.sim.physics_dt = 1.0 / physics_hz;
        Ok(self)
    }

    pub fn validate(&self) -> Result<(), ConfigError> {
        self.scenario.validate()?;
        self.sim.validate()?;
        if self.substeps == 0 {
            return Err(ConfigError::invalid("substeps", "must be >= 1"));
        }
        if let Some(s) = self.episode_seconds {
            positive("episode_seconds", s)?;
        }
        let t = &self.termination;
        positive("termination.max_tilt", t.max_tilt)?;
        positive("termination.max_impact_speed", t.max_impact_speed)?;
        positive("termination.max_horizontal", t.max_horizontal)?;
        if t.altitude[0].partial_cmp(&t.altitude[1]) != Some(std::cmp::Ordering::Less) {
            return Err(ConfigError::invalid(
                "termination.altitude",
                "needs min < max",
            ));
        }
        let r = &self.reward;
        for (name, v) in [
            ("position", r.position),
            ("velocity", r.velocity),
            ("yaw", r.yaw),
            ("tilt", r.tilt),
            ("control", r.control),
            ("crash", r.crash),
        ] {
            non_negative(&format!("reward.{name}"), v)?;
        }
        non_negative("randomize", self.randomize)?;
        if self.randomize >= 1.0 {
            return Err(ConfigError::invalid(
                "randomize",
                "must be < 1 (a fraction)",
            ));
        }
        if self.randomize > 0.0 {
            // Every randomised parameter lies between these two extremes (the product is
            // monotonic in the factor), so `reset` can never draw an invalid plant.
            let plant = self.scenario.params.apply(&self.sim.nominal)?;
            for factor in [1.0 - self.randomize, 1.0 + self.randomize] {
                plant.scaled(factor).validate().map_err(|e| {
                    ConfigError::invalid(
                        "randomize",
                        format!(
                            "scaling the plant's parameters by {factor} makes them invalid: {e}"
                        ),
                    )
                })?;
            }
        }
        positive("max_tilt_command", self.max_tilt_command)
    }

    /// Episode length in environment steps.
    pub fn max_steps(&self) -> u64 {
        let seconds = self.episode_seconds.unwrap_or(self.scenario.duration);
        let control_dt = self.sim.physics_dt * self.substeps as f64;
        (seconds / control_dt).round().max(1.0) as u64
    }
}

/// Running tracking statistics of an episode, from the true state: channels `[x, y, z, ψ]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodeStats {
    pub steps: u64,
    pub seconds: f64,
    /// `∫ e² dt` per channel.
    pub ise: [f64; 4],
    /// `∫ |e| dt` per channel.
    pub iae: [f64; 4],
    /// Largest `|e|` per channel.
    pub max_abs: [f64; 4],
    pub total_reward: f64,
}

impl EpisodeStats {
    /// Mean squared error per channel.
    pub fn mse(&self) -> [f64; 4] {
        self.ise.map(|v| {
            if self.seconds > 0.0 {
                v / self.seconds
            } else {
                0.0
            }
        })
    }
}

/// The info record of a step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StepInfo {
    pub time: f64,
    /// True tracking errors `[x, y, z, ψ]` (ψ continuous).
    pub errors: [f64; 4],
    pub end: Option<EndReason>,
    /// The episode's statistics (complete when `end` is set).
    pub stats: EpisodeStats,
}

/// What one step returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepResult {
    pub obs: [f32; OBS_DIM],
    pub reward: f64,
    pub terminated: bool,
    pub truncated: bool,
    pub info: StepInfo,
}

/// The observation: what a tracking agent needs, from the (noisy) measurement.
///
/// | index | content |
/// |---|---|
/// | 0–2 | position error `ξ − ξ_ref`, m |
/// | 3–5 | velocity error `ξ' − ξ_ref'`, m/s |
/// | 6–14 | rotation matrix `R` (body → inertial), row-major |
/// | 15 | yaw error `ψ − ψ_ref`, rad, continuous (not wrapped) |
/// | 16–18 | body rates `Ω`, rad/s |
/// | 19–21 | reference acceleration `ξ_ref''`, m/s² |
/// | 22–23 | reference yaw rate and acceleration |
pub fn observation(m: &Measurement, r: &RefPoint) -> [f32; OBS_DIM] {
    // Saturating cast: a huge but finite state must not become an infinite observation.
    let f = |x: f64| x.clamp(-(f32::MAX as f64), f32::MAX as f64) as f32;
    let mut o = [0f32; OBS_DIM];
    for i in 0..3 {
        o[i] = f(m.position[i] - r.position[i]);
        o[3 + i] = f(m.velocity[i] - r.velocity[i]);
        o[16 + i] = f(m.body_rates[i]);
        o[19 + i] = f(r.acceleration[i]);
    }
    let rot = DMat3::from_quat(quat_from_euler_zyx(m.euler[0], m.euler[1], m.euler[2]));
    for row in 0..3 {
        for col in 0..3 {
            o[6 + 3 * row + col] = rot.col(col)[row] as f32;
        }
    }
    o[15] = f(m.euler[2] - r.yaw[0]);
    o[22] = f(r.yaw[1]);
    o[23] = f(r.yaw[2]);
    o
}

/// The measurement and reference an observation was made from: the inverse of
/// [`observation`] up to what it drops (absolute position and reference position and velocity
/// become zero, the reference yaw is `ψ − e_ψ` with ψ from `R`, wrapped). Enough for a
/// controller that acts on errors, which is how controllers drive the env as policies.
pub fn measurement_from_observation(obs: &[f64; OBS_DIM], time: f64) -> (Measurement, RefPoint) {
    let r = |i: usize, j: usize| obs[6 + 3 * i + j];
    let euler = [
        r(2, 1).atan2(r(2, 2)),
        (-r(2, 0)).clamp(-1.0, 1.0).asin(),
        r(1, 0).atan2(r(0, 0)),
    ];
    let body_rates = [obs[16], obs[17], obs[18]];
    let m = Measurement {
        time,
        position: [obs[0], obs[1], obs[2]],
        velocity: [obs[3], obs[4], obs[5]],
        euler,
        euler_rates: euler_rates(euler, DVec3::from_array(body_rates)),
        body_rates,
    };
    let reference = RefPoint {
        position: [0.0; 3],
        velocity: [0.0; 3],
        acceleration: [obs[19], obs[20], obs[21]],
        yaw: [euler[2] - obs[15], obs[22], obs[23]],
    };
    (m, reference)
}

/// True tracking errors `[x, y, z, ψ]` of `truth` against `r`.
fn tracking_errors(truth: &Measurement, r: &RefPoint) -> [f64; 4] {
    [
        truth.position[0] - r.position[0],
        truth.position[1] - r.position[1],
        truth.position[2] - r.position[2],
        truth.euler[2] - r.yaw[0],
    ]
}

/// A single quadcopter environment.
///
/// ```
/// use quadsmc_env::{EnvConfig, QuadEnv, Scenario};
/// let mut env = QuadEnv::new(EnvConfig::new(Scenario::preset("hover").unwrap())).unwrap();
/// let obs = env.reset(Some(42));
/// let hover = env.hover_action();
/// let step = env.step(&hover).unwrap();
/// assert!(!step.terminated && obs.len() == 24);
/// ```
#[derive(Debug)]
pub struct QuadEnv {
    config: EnvConfig,
    sim: Simulator,
    attitude_loop: Option<Box<dyn AttitudeLoop>>,
    rng: ChaCha8Rng,
    max_steps: u64,
    steps: u64,
    stats: EpisodeStats,
    ended: Option<EndReason>,
    was_reset: bool,
    hover_action: [f64; ACT_DIM],
    last_obs: [f32; OBS_DIM],
}

impl QuadEnv {
    /// An environment without an attitude loop (not for [`ActionMode::Attitude`]).
    pub fn new(config: EnvConfig) -> Result<Self, ConfigError> {
        Self::with_attitude_loop(config, None)
    }

    /// An environment; [`ActionMode::Attitude`] needs `attitude_loop`.
    pub fn with_attitude_loop(
        mut config: EnvConfig,
        attitude_loop: Option<Box<dyn AttitudeLoop>>,
    ) -> Result<Self, ConfigError> {
        config.validate()?;
        if config.action_mode == ActionMode::Attitude && attitude_loop.is_none() {
            return Err(ConfigError::invalid(
                "action_mode",
                "`attitude` needs an attitude loop (quadsmc_controllers provides the MSMC one)",
            ));
        }
        config.sim.actuator.mode = config.action_mode.actuator_mode();
        let sim = Simulator::new(config.sim, config.scenario.clone())?;
        let max_steps = config.max_steps();
        let mut env = Self {
            hover_action: [0.0; ACT_DIM],
            config,
            sim,
            attitude_loop,
            rng: ChaCha8Rng::seed_from_u64(DEFAULT_SEED),
            max_steps,
            steps: 0,
            stats: EpisodeStats::default(),
            ended: None,
            was_reset: false,
            last_obs: [0.0; OBS_DIM],
        };
        env.hover_action = env.compute_hover_action();
        Ok(env)
    }

    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    pub fn simulator(&self) -> &Simulator {
        &self.sim
    }

    /// Steps per episode.
    pub fn max_steps(&self) -> u64 {
        self.max_steps
    }

    /// The normalised action that holds a hover with the nominal vehicle.
    pub fn hover_action(&self) -> [f64; ACT_DIM] {
        self.hover_action
    }

    fn compute_hover_action(&self) -> [f64; ACT_DIM] {
        let p = &self.config.sim.nominal;
        let hover = Command::Wrench([p.m * p.g, 0.0, 0.0, 0.0]);
        ActionScale::new(&self.config).action(hover, [0.0; 3], 0.0, &RotorMixer::new(p))
    }

    /// Starts an episode. `Some(seed)` reseeds the episode generator; `None` draws the next
    /// episode from it (gymnasium's semantics). Returns the first observation.
    pub fn reset(&mut self, seed: Option<u64>) -> [f32; OBS_DIM] {
        if let Some(s) = seed {
            self.rng = ChaCha8Rng::seed_from_u64(s);
        }
        let episode_seed = self.rng.next_u64();
        let mut params = self
            .sim
            .scenario()
            .params
            .apply(&self.config.sim.nominal)
            .expect("validated");
        if self.config.randomize > 0.0 {
            let mut rr = ChaCha8Rng::seed_from_u64(episode_seed ^ 0x005e_ed0f_d0a1_u64);
            let r = self.config.randomize;
            for name in QuadParams::NAMES.iter().filter(|n| **n != "g") {
                let f = 1.0 + r * (2.0 * rr.random::<f64>() - 1.0);
                let v = params.get(name).expect("known") * f;
                params
                    .set(name, v)
                    .expect("a positive factor keeps parameters valid");
            }
        }
        self.sim.reset_with_params(episode_seed, params);
        if let Some(l) = &mut self.attitude_loop {
            l.reset();
        }
        self.steps = 0;
        self.stats = EpisodeStats::default();
        self.ended = None;
        self.was_reset = true;
        let m = self.sim.measure();
        self.last_obs = observation(&m, &self.sim.reference());
        self.last_obs
    }

    /// The latest observation.
    pub fn last_obs(&self) -> &[f32; OBS_DIM] {
        &self.last_obs
    }

    /// Checks an action's length and finiteness.
    pub fn check_action(action: &[f64]) -> Result<(), StepError> {
        if action.len() != ACT_DIM {
            return Err(StepError::ActionShape {
                expected: ACT_DIM,
                got: action.len(),
            });
        }
        if let Some((index, &value)) = action.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(StepError::NonFiniteAction { index, value });
        }
        Ok(())
    }

    /// The physical command of a normalised action (attitude mode: set-points, handled per
    /// physics step).
    /// One environment step: the action held for `substeps` physics steps.
    pub fn step(&mut self, action: &[f64]) -> Result<StepResult, StepError> {
        Self::check_action(action)?;
        if !self.was_reset {
            return Err(StepError::NotReset);
        }
        if let Some(reason) = self.ended {
            return Err(StepError::EpisodeOver {
                reason: reason.name().into(),
            });
        }
        let a: [f64; ACT_DIM] = std::array::from_fn(|i| action[i].clamp(-1.0, 1.0));
        let scale = ActionScale::new(&self.config);
        let command = scale.command(&a);
        let dt = self.sim.dt();
        let mut end = None;
        for _ in 0..self.config.substeps {
            let cmd = match (&mut self.attitude_loop, self.config.action_mode) {
                (Some(inner), ActionMode::Attitude) => {
                    let m = self.sim.measure();
                    let yaw_ref = self.sim.reference().yaw[0];
                    let sp = scale.attitude_setpoint(&a, yaw_ref);
                    let [u2, u3, u4] = inner.torques(sp, &m, dt);
                    let Command::Wrench(u) = command else {
                        unreachable!()
                    };
                    Command::Wrench([u[0], u2, u3, u4])
                }
                _ => command,
            };
            self.sim.step(cmd);
            end = self.check_termination();
            if end.is_some() {
                break;
            }
        }
        self.steps += 1;
        let truth = self.sim.truth();
        let r = self.sim.reference();
        let control_dt = dt * self.config.substeps as f64;
        let errors = if truth.is_finite() {
            tracking_errors(&truth, &r)
        } else {
            [f64::NAN; 4]
        };
        let terminated = end.is_some();
        let mut reward = if terminated {
            -self.config.reward.crash
        } else {
            let w = &self.config.reward;
            let ev: f64 = (0..3)
                .map(|i| (truth.velocity[i] - r.velocity[i]).powi(2))
                .sum();
            let ep: f64 = errors[..3].iter().map(|e| e * e).sum();
            let tilt = truth.euler[0].powi(2) + truth.euler[1].powi(2);
            let du: f64 = (0..ACT_DIM)
                .map(|i| (a[i] - self.hover_action[i]).powi(2))
                .sum();
            -control_dt
                * (w.position * ep
                    + w.velocity * ev
                    + w.yaw * wrap_angle(errors[3]).powi(2)
                    + w.tilt * tilt
                    + w.control * du)
        };
        if !reward.is_finite() {
            reward = -self.config.reward.crash;
        }
        if !terminated {
            let s = &mut self.stats;
            for (i, e) in errors.iter().enumerate() {
                s.ise[i] += e * e * control_dt;
                s.iae[i] += e.abs() * control_dt;
                s.max_abs[i] = s.max_abs[i].max(e.abs());
            }
        }
        self.stats.steps = self.steps;
        self.stats.seconds = self.steps as f64 * control_dt;
        self.stats.total_reward += reward;
        let truncated = !terminated && self.steps >= self.max_steps;
        if truncated {
            end = Some(EndReason::TimeLimit);
        }
        self.ended = end;
        let m = self.sim.measure();
        self.last_obs = if m.is_finite() {
            observation(&m, &r)
        } else {
            // A diverged state: a finite placeholder so no NaN reaches a learner; the episode
            // has ended with `non_finite`.
            [0.0; OBS_DIM]
        };
        Ok(StepResult {
            obs: self.last_obs,
            reward,
            terminated,
            truncated,
            info: StepInfo {
                time: self.sim.time(),
                errors,
                end,
                stats: self.stats,
            },
        })
    }

    fn check_termination(&self) -> Option<EndReason> {
        let s = self.sim.state();
        let t = &self.config.termination;
        if !s.is_finite() {
            return Some(EndReason::NonFinite);
        }
        if self
            .sim
            .touchdown_speed()
            .is_some_and(|v| v > t.max_impact_speed)
        {
            return Some(EndReason::GroundImpact);
        }
        if s.tilt() > t.max_tilt {
            return Some(EndReason::Tilt);
        }
        let p = s.position;
        if p.x.hypot(p.y) > t.max_horizontal || p.z < t.altitude[0] || p.z > t.altitude[1] {
            return Some(EndReason::OutOfBounds);
        }
        None
    }

    /// The true tracking errors `[x, y, z, ψ]` now (ψ continuous), as `info.errors` reports them.
    pub fn errors(&self) -> [f64; 4] {
        tracking_errors(&self.sim.truth(), &self.sim.reference())
    }

    /// Whether the episode has ended (and why).
    pub fn ended(&self) -> Option<EndReason> {
        self.ended
    }
}
