//! The reinforcement-learning interface: `reset(seed)` / `step(action)`.
//!
//! An environment step holds the action for `substeps` physics steps (zero-order hold), then
//! returns the observation, reward, `terminated` / `truncated` and an info record.
//!
//! * [`action`]: what the action components mean ([`ActionMode`], [`ActionScale`]) and the
//!   loops a mode runs inside ([`InnerLoop`]: the attitude mode's [`AttitudeLoop`], the
//!   residual mode's [`BaseController`]).
//! * [`config`]: [`EnvConfig`] with its [`Termination`] limits, [`RewardWeights`] and rates
//!   ([`control_substeps`](crate::control_substeps)).
//! * [`observation`](mod@observation): the observation vector and its inverse.
//! * [`episode`]: [`EndReason`], [`EpisodeStats`], [`StepInfo`], [`StepResult`].
//! * [`QuadEnv`] (here): one environment; a step decodes the action, applies it for the
//!   substeps with the health check after each, observes, rewards and updates the statistics.

pub mod action;
pub mod config;
pub mod episode;
pub mod observation;
pub mod options;
pub mod recording;

pub use action::{
    ActionMode, ActionScale, AttitudeLoop, AttitudeTarget, BaseController, InnerLoop,
    ResidualOptions, ACT_DIM,
};
pub use config::{EnvConfig, RandomTask, RandomWind, RewardWeights, Termination};
pub use episode::{EndReason, EpisodeStats, StepInfo, StepResult};
pub use observation::{measurement_from_observation, observation, Obs, OBS_DIM, OBS_DIM_WIND};
pub use options::{apply_overrides, EnvOptions, NoiseOverride, WindOverride};
pub use recording::Recording;

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::actuator::{ActuatorOutput, Command};
use crate::error::{ConfigError, StepError};
use crate::mixer::RotorMixer;
use crate::params::QuadParams;
use crate::reference::Reference;
use crate::sim::Simulator;
use action::{Actuation, DecodedAction};
use episode::tracking_errors;

/// Seed of an environment reset without a seed before it was ever seeded.
pub const DEFAULT_SEED: u64 = 0;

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
    scale: ActionScale,
    actuation: Actuation,
    rng: ChaCha8Rng,
    max_steps: u64,
    steps: u64,
    stats: EpisodeStats,
    ended: Option<EndReason>,
    was_reset: bool,
    hover_action: [f64; ACT_DIM],
    last_obs: Obs,
    recording: Option<Recording>,
    /// The environment step under way (between `begin_step` and `finish_step`).
    pending: Option<PendingStep>,
}

/// An environment step under way: the clipped and decoded action, the physics steps taken,
/// the last actuator output and whether the episode ended.
#[derive(Clone, Copy, Debug)]
struct PendingStep {
    a: [f64; ACT_DIM],
    decoded: DecodedAction,
    substep: usize,
    out: ActuatorOutput,
    end: Option<EndReason>,
    running: bool,
}

impl QuadEnv {
    /// An environment without an inner loop (not for [`ActionMode::Attitude`] nor
    /// [`ActionMode::Residual`]).
    pub fn new(config: EnvConfig) -> Result<Self, ConfigError> {
        Self::with_inner_loop(config, None)
    }

    /// An environment; [`ActionMode::Attitude`] needs an [`InnerLoop::Attitude`] and
    /// [`ActionMode::Residual`] an [`InnerLoop::Residual`] (the other modes use none).
    pub fn with_inner_loop(
        mut config: EnvConfig,
        inner: Option<InnerLoop>,
    ) -> Result<Self, ConfigError> {
        config.validate()?;
        let actuation = Actuation::new(config.action_mode, inner)?;
        config.sim.actuator.mode = config.action_mode.actuator_mode();
        let sim = Simulator::new(config.sim, config.scenario.clone())?;
        let max_steps = config.max_steps();
        let scale = ActionScale::new(&config);
        let p = &config.sim.nominal;
        let hover = Command::Wrench([p.m * p.g, 0.0, 0.0, 0.0]);
        let hover_action = scale.action(hover, [0.0; 3], 0.0, &RotorMixer::new(p));
        Ok(Self {
            hover_action,
            config,
            sim,
            scale,
            actuation,
            rng: ChaCha8Rng::seed_from_u64(DEFAULT_SEED),
            max_steps,
            steps: 0,
            stats: EpisodeStats::default(),
            ended: None,
            was_reset: false,
            last_obs: Obs::zeros(false),
            recording: None,
            pending: None,
        })
    }

    /// The configuration (with the actuator mode set from the action mode).
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// The simulator inside: truth, plant, reference, time.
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

    /// Starts an episode. `Some(seed)` reseeds the episode generator; `None` draws the next
    /// episode from it (gymnasium's semantics). Returns the first observation.
    pub fn reset(&mut self, seed: Option<u64>) -> Obs {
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
        if self.config.task.is_random() {
            self.draw_task(episode_seed);
        }
        if self.config.random_wind.is_random() {
            let mut rr = ChaCha8Rng::seed_from_u64(episode_seed ^ 0x0077_1d5e_ed00_u64);
            let seconds = self.max_steps as f64 * self.config.control_dt();
            self.sim.scenario_mut().wind = Some(self.config.random_wind.draw(&mut rr, seconds));
        }
        self.sim.reset_with_params(episode_seed, params);
        if let Some(rec) = &mut self.recording {
            rec.clear();
        }
        self.actuation.reset();
        self.steps = 0;
        self.stats = EpisodeStats::default();
        self.ended = None;
        self.pending = None;
        self.was_reset = true;
        let m = self.sim.measure();
        self.last_obs = self.observe(&m, &self.sim.reference());
        self.last_obs
    }

    /// The observation of `m` against `r`, with the wind when the config observes it.
    fn observe(&self, m: &crate::state::Measurement, r: &crate::reference::RefPoint) -> Obs {
        Obs::new(
            observation(m, r),
            self.config.observe_wind.then(|| self.sim.wind()),
        )
    }

    /// Length of this env's observations ([`OBS_DIM`], or [`OBS_DIM_WIND`] with the wind).
    pub fn obs_dim(&self) -> usize {
        self.config.obs_dim()
    }

    /// Moves the simulator's start and set-point to this episode's draw of the random task
    /// (from the configured scenario, so draws do not accumulate).
    fn draw_task(&mut self, episode_seed: u64) {
        let task = self.config.task;
        let base = &self.config.scenario;
        let mut rr = ChaCha8Rng::seed_from_u64(episode_seed ^ 0x007a_5c0f_05e7_u64);
        let mut u = |half: f64| half * (2.0 * rr.random::<f64>() - 1.0);
        let p0 = base.initial_position;
        let start = [
            p0[0] + u(task.start),
            p0[1] + u(task.start),
            (p0[2] + u(task.start)).max(0.0),
        ];
        let start_yaw = base.initial_yaw + u(task.start_yaw);
        let reference = task.random_setpoint().then(|| {
            let r0 = base.reference.sample(0.0);
            Reference::hold(
                r0.position[0] + u(task.setpoint),
                r0.position[1] + u(task.setpoint),
                r0.position[2] + u(task.setpoint),
                r0.yaw[0] + u(task.setpoint_yaw),
            )
        });
        let s = self.sim.scenario_mut();
        s.initial_position = start;
        s.initial_yaw = start_yaw;
        if let Some(r) = reference {
            s.reference = r;
        }
    }

    /// Starts (`true`) or stops recording every physics step ([`Recording`]); a reset clears
    /// the record.
    pub fn set_recording(&mut self, on: bool) {
        self.recording = on.then(|| Recording::new(self.sim.dt()));
    }

    /// The physics-rate record of the episode so far, when recording.
    pub fn recording(&self) -> Option<&Recording> {
        self.recording.as_ref()
    }

    /// The latest observation.
    pub fn last_obs(&self) -> &Obs {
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

    /// One environment step: the action held for `substeps` physics steps.
    pub fn step(&mut self, action: &[f64]) -> Result<StepResult, StepError> {
        self.begin_step(action)?;
        while self.pending.is_some_and(|p| p.running) {
            let command = self.next_command();
            let out = self.sim.step(command);
            self.after_substep(out);
        }
        Ok(self.finish_step())
    }

    /// Starts an environment step in a shared world: checks, clips and decodes `action`. The
    /// vector env then runs [`apply_substep`](Self::apply_substep), the world's step and
    /// [`sync_substep`](Self::sync_substep) while [`stepping`](Self::stepping), and ends with
    /// [`finish_step`](Self::finish_step): the same arithmetic as [`step`](Self::step).
    pub(crate) fn begin_step(&mut self, action: &[f64]) -> Result<(), StepError> {
        self.check_step(action)?;
        self.sim.unpark();
        let a: [f64; ACT_DIM] = std::array::from_fn(|i| action[i].clamp(-1.0, 1.0));
        self.pending = Some(PendingStep {
            decoded: self.actuation.decode(&self.scale, &a),
            a,
            substep: 0,
            out: ActuatorOutput::default(),
            end: None,
            running: self.config.substeps > 0,
        });
        Ok(())
    }

    /// Whether the step begun is still applying its action (more physics steps to take).
    #[inline]
    pub(crate) fn stepping(&self) -> bool {
        self.pending.is_some_and(|p| p.running)
    }

    /// Takes the vehicle out of its shared world's simulation while it does not step (a
    /// vector env's env reset for the next step): the world's other vehicles must not move it.
    pub(crate) fn park(&mut self) {
        self.sim.park();
    }

    /// Whether a step is begun and not finished.
    #[inline]
    pub(crate) fn in_step(&self) -> bool {
        self.pending.is_some()
    }

    /// Applies the next physics step's loads to the body in the shared world.
    #[inline]
    pub(crate) fn apply_substep(&mut self) {
        let command = self.next_command();
        let out = self.sim.apply_step(command);
        if let Some(p) = &mut self.pending {
            p.out = out;
        }
    }

    /// After the shared world's step: reads the state and checks for the episode's end; an
    /// ended flight's body leaves the world's simulation until the reset.
    #[inline]
    pub(crate) fn sync_substep(&mut self) {
        self.sim.sync_step();
        let out = self.pending.map(|p| p.out).unwrap_or_default();
        self.after_substep(out);
        if self.pending.is_some_and(|p| p.end.is_some()) {
            self.sim.park();
        }
    }

    #[inline]
    fn next_command(&mut self) -> Command {
        let decoded = self.pending.expect("a step begun").decoded;
        self.actuation.command(&decoded, &mut self.sim)
    }

    /// Records the physics step and ends the action's hold at an episode end or after the
    /// last substep.
    #[inline]
    fn after_substep(&mut self, out: ActuatorOutput) {
        if let Some(rec) = &mut self.recording {
            rec.push(&self.sim, &out);
        }
        let end = self.config.termination.check(&self.sim);
        let substeps = self.config.substeps;
        if let Some(p) = &mut self.pending {
            p.substep += 1;
            p.end = end;
            p.running = end.is_none() && p.substep < substeps;
        }
    }

    /// Ends the step begun: observation, reward, flags, statistics.
    pub(crate) fn finish_step(&mut self) -> StepResult {
        let pending = self.pending.take().expect("a step begun");
        let a = pending.a;
        let mut end = pending.end;
        self.steps += 1;
        let truth = self.sim.truth();
        let r = self.sim.reference();
        let m = self.sim.measure();
        // A non-finite reference or (noisy) measurement ends the episode like a diverged state:
        // a learner never sees a NaN, nor a placeholder without `terminated`.
        if end.is_none() && !(r.is_finite() && m.is_finite()) {
            end = Some(EndReason::NonFinite);
        }
        let control_dt = self.config.control_dt();
        let errors = if truth.is_finite() && r.is_finite() {
            tracking_errors(&truth, &r)
        } else {
            [f64::NAN; 4]
        };
        let mut reward = self.config.reward.reward(
            (&truth, &r, &errors),
            &a,
            &self.hover_action,
            control_dt,
            end.is_some(),
        );
        if !reward.is_finite() {
            // Huge but finite errors can overflow the squared sum: the episode ends here.
            end = Some(EndReason::NonFinite);
            reward = -self.config.reward.crash;
        }
        let terminated = end.is_some();
        self.stats
            .record(self.steps, control_dt, &errors, reward, terminated);
        let truncated = !terminated && self.steps >= self.max_steps;
        if truncated {
            end = Some(EndReason::TimeLimit);
        }
        self.ended = end;
        self.last_obs = if terminated && !(m.is_finite() && r.is_finite()) {
            Obs::zeros(self.config.observe_wind)
        } else {
            self.observe(&m, &r)
        };
        StepResult {
            obs: self.last_obs,
            reward,
            terminated,
            truncated,
            info: StepInfo {
                time: self.sim.time(),
                errors,
                wind: self.sim.wind(),
                end,
                stats: self.stats,
            },
        }
    }

    /// The simulator, for the vector env to move the plant into a shared world.
    pub(crate) fn simulator_mut(&mut self) -> &mut Simulator {
        &mut self.sim
    }

    /// Refuses a malformed action and a step outside an episode.
    fn check_step(&self, action: &[f64]) -> Result<(), StepError> {
        Self::check_action(action)?;
        if !self.was_reset {
            return Err(StepError::NotReset);
        }
        if let Some(reason) = self.ended {
            return Err(StepError::EpisodeOver {
                reason: reason.name().into(),
            });
        }
        Ok(())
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
