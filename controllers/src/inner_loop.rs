//! The loops an environment's action mode runs inside at the physics rate, built from the
//! environment's configuration: the attitude mode's [`MsmcAttitudeLoop`] and the residual
//! mode's base controller ([`ResidualBase`]). [`env_with_inner_loop`] and
//! [`vec_env_with_inner_loop`] are how every front end builds an environment.

use quadsmc_env::{
    ActionMode, BaseController, Command, EnvConfig, InnerLoop, Measurement, QuadEnv, RefPoint,
    VecEnv, Wrench,
};

use crate::cascade::{OutputMode, OutputStage};
use crate::controller::Controller;
use crate::error::ControlError;
use crate::flight::GainsChoice;
use crate::sliding_mode::MsmcAttitudeLoop;
use crate::spec::ControllerSpec;

/// A controller of this crate as the residual mode's base: its wrench at every physics step,
/// the policy's correction added, then its own output stage (the nominal mixer's prioritised
/// allocation, rotors clamped to `[ω_min, ω_max]`). With a zero correction it commands what
/// the controller commands on its own in the closed-loop runner.
///
/// ```
/// use quadsmc_controllers::env_with_inner_loop;
/// use quadsmc_env::{ActionMode, EnvConfig, Scenario};
/// let mut config = EnvConfig::new(Scenario::preset("hover")?);
/// config.action_mode = ActionMode::Residual; // the rotor-tuned SSF-SMC by default
/// let mut env = env_with_inner_loop(config)?;
/// env.reset(Some(0));
/// let step = env.step(&[0.0; 4])?; // no correction: the SSF-SMC flies
/// assert!(!step.terminated);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug)]
pub struct ResidualBase {
    controller: Box<dyn Controller>,
    stage: OutputStage,
}

impl ResidualBase {
    /// The base named by `config.residual` (controller and gains, for the configuration's
    /// vehicle and scenario), handing rotor speeds to the env's rotor actuator.
    pub fn for_env(config: &EnvConfig) -> Result<Self, ControlError> {
        let r = &config.residual;
        let named = |field: &'static str| {
            move |e: ControlError| ControlError::invalid(field, e.to_string())
        };
        let spec = ControllerSpec::by_name(&r.controller).map_err(named("residual.controller"))?;
        let spec = GainsChoice::Named(r.gains.clone())
            .apply(spec, &config.sim.nominal, config.sim.vehicle)
            .map_err(named("residual.gains"))?;
        // The actuator the env will run (its action mode sets it), not the one `config` holds.
        let mut actuator = config.sim.actuator;
        actuator.mode = config.action_mode.actuator_mode();
        let output = OutputMode::for_actuator(&actuator);
        let nominal = &config.sim.nominal;
        Ok(Self {
            controller: spec.build(nominal, &config.scenario, output)?,
            stage: OutputStage::new(nominal, output),
        })
    }

    /// The base controller's display name ("SSF-SMC", ...).
    pub fn name(&self) -> &str {
        self.controller.name()
    }
}

impl BaseController for ResidualBase {
    fn wrench(&mut self, measurement: &Measurement, reference: &RefPoint, dt: f64) -> Wrench {
        self.controller.control(measurement, reference, dt).wrench
    }

    fn command(&self, u: Wrench) -> Command {
        self.stage.command(u)
    }

    fn reset(&mut self) {
        self.controller.reset();
    }

    fn boxed_clone(&self) -> Box<dyn BaseController> {
        Box::new(Self {
            controller: self.controller.boxed_clone(),
            stage: self.stage,
        })
    }
}

/// The inner loop an environment of `config` needs: [`MsmcAttitudeLoop::for_env`] for
/// [`ActionMode::Attitude`], [`ResidualBase::for_env`] for [`ActionMode::Residual`], `None`
/// otherwise.
pub fn env_inner_loop(config: &EnvConfig) -> Result<Option<InnerLoop>, ControlError> {
    Ok(match config.action_mode {
        ActionMode::Attitude => Some(InnerLoop::Attitude(Box::new(MsmcAttitudeLoop::for_env(
            config,
        )?))),
        ActionMode::Residual => Some(InnerLoop::Residual(Box::new(ResidualBase::for_env(
            config,
        )?))),
        ActionMode::RotorSpeeds | ActionMode::Wrench | ActionMode::ThrustMoments => None,
    })
}

/// An environment of `config` with the inner loop its action mode needs ([`env_inner_loop`]);
/// every action mode works.
///
/// ```
/// use quadsmc_controllers::env_with_inner_loop;
/// use quadsmc_env::{ActionMode, EnvConfig, Scenario};
/// let mut config = EnvConfig::new(Scenario::preset("hover")?);
/// config.action_mode = ActionMode::Attitude;
/// let mut env = env_with_inner_loop(config)?;
/// env.reset(Some(0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn env_with_inner_loop(config: EnvConfig) -> Result<QuadEnv, ControlError> {
    let l = env_inner_loop(&config)?;
    Ok(QuadEnv::with_inner_loop(config, l)?)
}

/// `n` environments of `config` with the inner loop its action mode needs
/// ([`env_inner_loop`]).
pub fn vec_env_with_inner_loop(config: EnvConfig, n: usize) -> Result<VecEnv, ControlError> {
    let l = env_inner_loop(&config)?;
    Ok(VecEnv::new(config, n, l.as_ref())?)
}
