//! What defines an environment: scenario, simulator, rates, action mode, termination, reward.

use serde::{Deserialize, Serialize};

use super::{ActionMode, ActionScale, EndReason, ResidualOptions, ACT_DIM};
use crate::error::{non_negative, positive, ConfigError, FieldError};
use crate::math::wrap_angle;
use crate::reference::RefPoint;
use crate::scenario::Scenario;
use crate::sim::{control_substeps, SimConfig, Simulator};
use crate::state::Measurement;
use crate::wind::{DrydenSpec, Intensity, WindSpec, MAX_WIND_SPEED};
use rand::{Rng, RngExt};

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

impl Termination {
    /// Checks every limit (fields named `termination.*`).
    pub fn validate(&self) -> Result<(), FieldError> {
        positive("termination.max_tilt", self.max_tilt)?;
        positive("termination.max_impact_speed", self.max_impact_speed)?;
        positive("termination.max_horizontal", self.max_horizontal)?;
        if self.altitude[0].partial_cmp(&self.altitude[1]) != Some(std::cmp::Ordering::Less) {
            return Err(FieldError::new("termination.altitude", "needs min < max"));
        }
        Ok(())
    }

    /// Why the episode of `sim` must end now, if it must (the health check after each physics
    /// step, on the true state).
    pub(crate) fn check(&self, sim: &Simulator) -> Option<EndReason> {
        let s = sim.state();
        if !s.is_finite() {
            return Some(EndReason::NonFinite);
        }
        if sim
            .touchdown_speed()
            .is_some_and(|v| v > self.max_impact_speed)
        {
            return Some(EndReason::GroundImpact);
        }
        if s.tilt() > self.max_tilt {
            return Some(EndReason::Tilt);
        }
        let p = s.position;
        if p.x.hypot(p.y) > self.max_horizontal || p.z < self.altitude[0] || p.z > self.altitude[1]
        {
            return Some(EndReason::OutOfBounds);
        }
        None
    }
}

/// Weights of the reward `r = −Δt (w_p|e_p|² + w_d|e_p| + w_g(1 − exp(−|e_p|/σ_g)) +
/// w_v|e_v|² + w_ψ wrap(e_ψ)² + w_tilt(φ² + θ²)) − w_u Δt |a − a_hover|² − w_crash
/// [terminated]`, all from the true state (`e_ψ` itself, not wrapped, with `wrap_yaw = false`).
///
/// The squared terms fade near the goal (1 cm of error costs 10⁻⁴ m² per second); the distance
/// term `w_d|e_p|` keeps a constant pull down to the set-point, which a policy needs to learn
/// centimetre precision. The precision term `w_g(1 − exp(−|e_p|/σ_g))` pulls `w_g/σ_g` per
/// metre near the goal but costs at most `w_g` per second anywhere: a steep pull for the last
/// centimetres that, unlike a heavier distance term, does not make a far-off flight cost more
/// than a crash.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardWeights {
    /// `w_p`: penalty per second per m² of squared position error.
    pub position: f64,
    /// `w_d`: penalty per second per metre of position error `|e_p|` (not squared).
    pub distance: f64,
    /// `w_g`: the most the precision term costs per second (reached far from the goal).
    pub precision: f64,
    /// `σ_g`: the precision term's length scale, m (its pull near the goal is `w_g/σ_g`).
    pub precision_scale: f64,
    /// `w_v`: penalty per second per (m/s)² of squared velocity error.
    pub velocity: f64,
    /// `w_ψ`: penalty per second per rad² of squared (wrapped) yaw error.
    pub yaw: f64,
    /// `w_tilt`: penalty per second per rad² of `φ² + θ²`.
    pub tilt: f64,
    /// `w_u`: penalty per second of the squared distance of the (dimensionless) action from
    /// the hover action.
    pub control: f64,
    /// `w_crash`: the reward of a terminating step is `−w_crash`.
    pub crash: f64,
    /// Whether the yaw term takes the wrapped error (`true`, the shortest turn) or the
    /// continuous one (`false`: the turn the controllers make and Table 3's ψ ISE counts, from
    /// ψ = 0 to ψd = 5 rad the long way).
    pub wrap_yaw: bool,
}

impl Default for RewardWeights {
    fn default() -> Self {
        Self {
            position: 1.0,
            distance: 0.0,
            precision: 0.0,
            precision_scale: 0.05,
            velocity: 0.05,
            yaw: 0.1,
            tilt: 0.0,
            control: 0.01,
            crash: 10.0,
            wrap_yaw: true,
        }
    }
}

impl RewardWeights {
    /// Checks that every weight is finite and not negative and the precision scale positive
    /// (fields named `reward.*`).
    pub fn validate(&self) -> Result<(), FieldError> {
        positive("reward.precision_scale", self.precision_scale)?;
        for (name, v) in [
            ("position", self.position),
            ("distance", self.distance),
            ("precision", self.precision),
            ("velocity", self.velocity),
            ("yaw", self.yaw),
            ("tilt", self.tilt),
            ("control", self.control),
            ("crash", self.crash),
        ] {
            non_negative(&format!("reward.{name}"), v)?;
        }
        Ok(())
    }

    /// The reward of a step of `control_dt` seconds that ended at `truth` with tracking errors
    /// `errors` against `r`, after action `a` (hover action `hover`); `−crash` for a
    /// terminating step or a non-finite reward.
    pub(crate) fn reward(
        &self,
        step: (&Measurement, &RefPoint, &[f64; 4]),
        a: &[f64; ACT_DIM],
        hover: &[f64; ACT_DIM],
        control_dt: f64,
        terminated: bool,
    ) -> f64 {
        let (truth, r, errors) = step;
        let reward = if terminated {
            -self.crash
        } else {
            let ev: f64 = (0..3)
                .map(|i| (truth.velocity[i] - r.velocity[i]).powi(2))
                .sum();
            let ep: f64 = errors[..3].iter().map(|e| e * e).sum();
            let tilt = truth.euler[0].powi(2) + truth.euler[1].powi(2);
            let du: f64 = (0..ACT_DIM).map(|i| (a[i] - hover[i]).powi(2)).sum();
            let ey = if self.wrap_yaw {
                wrap_angle(errors[3])
            } else {
                errors[3]
            };
            let dist = ep.sqrt();
            -control_dt
                * (self.position * ep
                    + self.distance * dist
                    + self.precision * -(-dist / self.precision_scale).exp_m1()
                    + self.velocity * ev
                    + self.yaw * ey * ey
                    + self.tilt * tilt
                    + self.control * du)
        };
        reward
    }
}

/// Random tasks: on every reset the start and (optionally) the set-point are drawn afresh,
/// uniformly, from boxes around the scenario's own (all zero = the scenario as written).
///
/// `setpoint > 0` or `setpoint_yaw > 0` turns the episode into a hover task: the reference
/// becomes a constant set-point, the scenario's reference at t = 0 plus `U[−setpoint,
/// setpoint]³` (m) and `U[−setpoint_yaw, setpoint_yaw]` (rad). The start is the scenario's
/// initial position plus `U[−start, start]³` (altitude at least 0, the ground) and its yaw plus
/// `U[−start_yaw, start_yaw]`. Truth and reference move together, so what a controller sees is
/// an error from a random state to a random goal.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RandomTask {
    /// Half-width of the start-position box, m.
    pub start: f64,
    /// Half-width of the start-yaw interval, rad.
    pub start_yaw: f64,
    /// Half-width of the set-point box, m (0: keep the scenario's reference).
    pub setpoint: f64,
    /// Half-width of the set-point yaw interval, rad.
    pub setpoint_yaw: f64,
}

impl RandomTask {
    /// Checks that every half-width is finite and not negative (fields named `task.*`).
    pub fn validate(&self) -> Result<(), FieldError> {
        for (name, v) in [
            ("start", self.start),
            ("start_yaw", self.start_yaw),
            ("setpoint", self.setpoint),
            ("setpoint_yaw", self.setpoint_yaw),
        ] {
            let field = format!("task.{name}");
            non_negative(&field, v)?;
            crate::limits::real_at_most(&field, v, crate::limits::MAX_TASK_WIDTH)?;
        }
        Ok(())
    }

    /// Whether any part is random.
    pub fn is_random(&self) -> bool {
        *self != Self::default()
    }

    /// Whether the reference becomes a random constant set-point.
    pub fn random_setpoint(&self) -> bool {
        self.setpoint > 0.0 || self.setpoint_yaw > 0.0
    }
}

/// A wind model's name, as [`RandomWind::models`] lists them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WindKind {
    /// A steady wind.
    Constant,
    /// A sinusoidal wind.
    Sine,
    /// A "1 − cos" gust.
    Gust,
    /// Dryden turbulence over a mean wind.
    Dryden,
}

crate::named_enum!(WindKind: "wind model" {
    Constant => "constant",
    Sine => "sine",
    Gust => "gust",
    Dryden => "dryden",
});

/// Random wind (domain randomisation): on every reset one of `models` is drawn, uniformly,
/// with a speed `s ~ U[speed[0], speed[1]]` along a horizontal heading `U[0, 2π)`:
///
/// * `constant`: that velocity;
/// * `sine`: that amplitude (calm mean) with a period `U[2, 10]` s and a phase `U[0, 2π)`;
/// * `gust`: that peak, lasting `U[1, 4]` s and starting `U[0, ½ T]` into an episode of `T` s;
/// * `dryden`: that mean wind, under turbulence of an intensity drawn from `intensities`
///   (seeded by the episode).
///
/// No models (the default) keeps the scenario's wind.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RandomWind {
    /// The models drawn from (empty: off).
    pub models: Vec<WindKind>,
    /// The speed range `[min, max]`, m/s.
    pub speed: [f64; 2],
    /// The Dryden intensities drawn from.
    pub intensities: Vec<Intensity>,
}

impl Default for RandomWind {
    fn default() -> Self {
        Self {
            models: Vec::new(),
            speed: [0.0, 5.0],
            intensities: vec![Intensity::Light, Intensity::Moderate],
        }
    }
}

impl RandomWind {
    /// Checks the speed range and that `dryden` has intensities (fields named `random_wind.*`).
    pub fn validate(&self) -> Result<(), FieldError> {
        let [lo, hi] = self.speed;
        non_negative("random_wind.speed[0]", lo)?;
        non_negative("random_wind.speed[1]", hi)?;
        if lo > hi || hi > MAX_WIND_SPEED {
            return Err(FieldError::new(
                "random_wind.speed",
                format!("needs 0 <= min <= max <= {MAX_WIND_SPEED} m/s, got [{lo}, {hi}]"),
            ));
        }
        if self.models.contains(&WindKind::Dryden) && self.intensities.is_empty() {
            return Err(FieldError::new(
                "random_wind.intensities",
                "`dryden` is drawn from no intensity: name at least one",
            ));
        }
        Ok(())
    }

    /// Whether a wind is drawn on reset.
    pub fn is_random(&self) -> bool {
        !self.models.is_empty()
    }

    /// This episode's wind, drawn with `rng` for an episode of `seconds`.
    pub(crate) fn draw(&self, rng: &mut impl Rng, seconds: f64) -> WindSpec {
        let kind = self.models[rng.random_range(0..self.models.len())];
        let speed = self.speed[0] + (self.speed[1] - self.speed[0]) * rng.random::<f64>();
        let heading = std::f64::consts::TAU * rng.random::<f64>();
        let v = [speed * heading.cos(), speed * heading.sin(), 0.0];
        match kind {
            WindKind::Constant => WindSpec::Constant { velocity: v },
            WindKind::Sine => {
                let period = 2.0 + 8.0 * rng.random::<f64>();
                let phase = std::f64::consts::TAU * rng.random::<f64>();
                WindSpec::Sine {
                    amplitude: v,
                    period: [period; 3],
                    phase: [phase; 3],
                    mean: [0.0; 3],
                }
            }
            WindKind::Gust => {
                let duration = 1.0 + 3.0 * rng.random::<f64>();
                let start = 0.5 * seconds * rng.random::<f64>();
                WindSpec::Gust {
                    amplitude: v,
                    start,
                    duration,
                    mean: [0.0; 3],
                }
            }
            WindKind::Dryden => {
                let intensity = self.intensities[rng.random_range(0..self.intensities.len())];
                WindSpec::Dryden(DrydenSpec {
                    intensity: Some(intensity),
                    mean: v,
                    ..DrydenSpec::default()
                })
            }
        }
    }
}

/// Everything that defines an environment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvConfig {
    /// The flight: reference, disturbance, noise, parameter variation, duration.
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
    /// What the action components mean.
    #[serde(default)]
    pub action_mode: ActionMode,
    /// When an episode ends early.
    #[serde(default)]
    pub termination: Termination,
    /// Weights of the reward.
    #[serde(default)]
    pub reward: RewardWeights,
    /// Domain randomisation: on reset each vehicle parameter of the plant is scaled by an
    /// independent `U[1 − r, 1 + r]` (0 = off). The controllers keep the nominal model.
    #[serde(default)]
    pub randomize: f64,
    /// Roll/pitch set-point range of the attitude mode, rad.
    #[serde(default = "default_max_tilt_command")]
    pub max_tilt_command: f64,
    /// Whether `a = 0` is the hover: rotor speeds (and the collective thrust) map `[−1, 0]` to
    /// `[ω_min, ω_hover]` (`[0, m g]`) and `[0, 1]` to `[ω_hover, ω_max]` (`[m g, 4 b ω_max²]`);
    /// off: linearly onto the box.
    #[serde(default)]
    pub hover_centred: bool,
    /// The residual mode's base controller and bound (used by [`ActionMode::Residual`] only).
    #[serde(default)]
    pub residual: ResidualOptions,
    /// Random start and set-point on every reset.
    #[serde(default)]
    pub task: RandomTask,
    /// Random wind on every reset.
    #[serde(default)]
    pub random_wind: RandomWind,
    /// Whether the observation carries the true wind ([`OBS_DIM_WIND`](crate::env::OBS_DIM_WIND)
    /// components instead of [`OBS_DIM`](crate::OBS_DIM)).
    #[serde(default)]
    pub observe_wind: bool,
}

fn default_substeps() -> usize {
    10
}

/// The attitude mode's default roll/pitch set-point range, rad.
pub(crate) const DEFAULT_MAX_TILT_COMMAND: f64 = 0.6;

fn default_max_tilt_command() -> f64 {
    DEFAULT_MAX_TILT_COMMAND
}

impl ActionScale {
    /// The ranges of `config`'s action mode with its nominal vehicle and rotor limit.
    pub fn new(config: &EnvConfig) -> Self {
        let p = &config.sim.nominal;
        let hover = config.hover_centred.then(|| {
            let weight = p.m * p.g;
            (crate::RotorMixer::new(p).hover_speeds(weight), weight)
        });
        Self::from_parts(
            config.action_mode,
            [config.sim.actuator.omega_min, config.sim.actuator.omega_max],
            p.b,
            p.d,
            config.max_tilt_command,
            hover,
            config.residual.bound,
        )
    }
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
            hover_centred: false,
            residual: ResidualOptions::default(),
            task: RandomTask::default(),
            random_wind: RandomWind::default(),
            observe_wind: false,
        }
    }

    /// Sets physics and control rates in Hz; the physics rate must be a multiple of the control
    /// rate ([`control_substeps`]).
    pub fn with_rates(mut self, physics_hz: f64, control_hz: f64) -> Result<Self, ConfigError> {
        self.substeps = control_substeps(physics_hz, control_hz)?;
        self.sim.physics_dt = 1.0 / physics_hz;
        Ok(self)
    }

    /// Checks every field (and the scenario and simulator settings).
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.scenario.validate()?;
        self.sim.validate()?;
        crate::limits::count("substeps", self.substeps, crate::limits::MAX_SUBSTEPS)?;
        if let Some(s) = self.episode_seconds {
            positive("episode_seconds", s)?;
        }
        let seconds = self.episode_seconds.unwrap_or(self.scenario.duration);
        let steps = seconds / self.control_dt();
        let field = if self.episode_seconds.is_some() {
            "episode_seconds"
        } else {
            "scenario.duration"
        };
        if steps.is_nan() || steps > crate::limits::MAX_EPISODE_STEPS {
            return Err(ConfigError::invalid(
                field,
                format!(
                    "{seconds} s is {steps:e} control steps of {} s, more than {:e}",
                    self.control_dt(),
                    crate::limits::MAX_EPISODE_STEPS
                ),
            ));
        }
        self.termination.validate()?;
        self.reward.validate()?;
        self.task.validate()?;
        self.random_wind.validate()?;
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
        self.residual.validate()?;
        Ok(positive("max_tilt_command", self.max_tilt_command)?)
    }

    /// Episode length in environment steps: the episode's seconds over the control period,
    /// rounded to the nearest whole step and at least one (so an episode always lasts
    /// `max_steps × control_dt`, which [`episode_rounding`](Self::episode_rounding) reports
    /// when it differs from the seconds asked for).
    pub fn max_steps(&self) -> u64 {
        let seconds = self.episode_seconds.unwrap_or(self.scenario.duration);
        (seconds / self.control_dt()).round().max(1.0) as u64
    }

    /// How far the episode's length (`max_steps × control_dt`) is from the seconds asked
    /// for, s (positive: longer), when it is not a whole number of control steps.
    pub fn episode_rounding(&self) -> Option<f64> {
        let seconds = self.episode_seconds.unwrap_or(self.scenario.duration);
        let flown = self.max_steps() as f64 * self.control_dt();
        let diff = flown - seconds;
        (diff.abs() > 1e-9 * seconds.max(self.control_dt())).then_some(diff)
    }

    /// Length of the observation ([`OBS_DIM`](crate::OBS_DIM), or
    /// [`OBS_DIM_WIND`](crate::env::OBS_DIM_WIND) with `observe_wind`).
    pub fn obs_dim(&self) -> usize {
        if self.observe_wind {
            super::OBS_DIM_WIND
        } else {
            super::OBS_DIM
        }
    }

    /// Control period (one environment step), s.
    pub fn control_dt(&self) -> f64 {
        self.sim.physics_dt * self.substeps as f64
    }
}
