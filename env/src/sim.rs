//! The simulator: one physics step at a time, with truth and measurement.
//!
//! Each step: the scenario's disturbance at `t` → the actuator realises the command → the plant
//! integrates `dt` → the continuous yaw is updated. The measurement adds the scenario's noise to
//! the outputs `[φ, θ, ψ, x, y, z]`; the truth is never touched by it.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::actuator::{Actuator, ActuatorConfig, ActuatorMode, ActuatorOutput, Command};
use crate::aero::{AeroOptions, Aerodynamics};
use crate::dynamics::PlantInput;
use crate::error::{positive, ConfigError};
use crate::limits::{MAX_PHYSICS_HZ, MAX_SUBSTEPS, MIN_PHYSICS_HZ};
use crate::math::{quat_from_euler_zyx, yaw_zyx, DVec3};
use crate::noise::NoiseStream;
use crate::params::QuadParams;
use crate::plant::{BackendKind, Plant, PlantConfig};
use crate::reference::RefPoint;
use crate::scenario::Scenario;
use crate::state::{Measurement, QuadState, YawUnwrapper};
use crate::vehicle::{Vehicle, VehicleChoice, VehicleKind};
use crate::wind::Wind;

/// Height below which the vehicle counts as touching the ground, m.
const CONTACT_HEIGHT: f64 = 5e-3;

/// How the vehicle is simulated: physics step, backend, actuators, nominal parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// Physics step, s (1 ms, the paper's).
    pub physics_dt: f64,
    /// Backend and ground.
    pub plant: PlantConfig,
    /// Actuator mode, rotor speed limit and motor lag.
    pub actuator: ActuatorConfig,
    /// The nominal vehicle (Table 1): what controllers assume, and what the plant is before the
    /// scenario's parameter variation.
    pub nominal: QuadParams,
    /// The aerodynamic model beyond Table 1's drag, and its coefficients.
    #[serde(default)]
    pub aero: Aerodynamics,
    /// Which vehicle `nominal`, the motors and the coefficients describe (the controllers'
    /// presets are looked up by it).
    #[serde(default)]
    pub vehicle: VehicleKind,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            physics_dt: 1e-3,
            plant: PlantConfig::default(),
            actuator: ActuatorConfig::default(),
            nominal: QuadParams::default(),
            aero: Aerodynamics::default(),
            vehicle: VehicleKind::Paper,
        }
    }
}

impl SimConfig {
    /// Checks the physics step, actuator and nominal parameters.
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("physics_dt", self.physics_dt)?;
        if !(1.0 / MAX_PHYSICS_HZ..=1.0 / MIN_PHYSICS_HZ).contains(&self.physics_dt) {
            return Err(ConfigError::invalid(
                "physics_dt",
                format!(
                    "must be between {:e} s and {} s (physics rates {MIN_PHYSICS_HZ} Hz to {MAX_PHYSICS_HZ:e} Hz), got {}",
                    1.0 / MAX_PHYSICS_HZ,
                    1.0 / MIN_PHYSICS_HZ,
                    self.physics_dt
                ),
            ));
        }
        self.actuator.validate()?;
        self.aero.validate()?;
        if self.aero.ground_effect && !self.plant.ground {
            return Err(ConfigError::invalid(
                "aero.ground_effect",
                "needs a ground (`ground=True`)",
            ));
        }
        self.nominal.validate()
    }
}

/// The simulator settings a front end sets by name (the Python `EnvConfig` and `fly`, the
/// command-line tools), built into a [`SimConfig`] in one place. Every field defaults to
/// [`SimConfig::default`]: rapier over a ground, 1 kHz physics, the ideal wrench actuator,
/// Table 1's vehicle. The vehicle sets the nominal parameters, the rotor range, the motor lag
/// and the aerodynamic coefficients; `params`, `omega_max`, `motor_time_constant` and `aero`
/// override them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimOptions {
    /// The plant's integrator.
    pub backend: BackendKind,
    /// Physics rate, Hz (the step is `1 / physics_hz`).
    pub physics_hz: f64,
    /// What the actuator realises: the wrench `[U1..U4]` or clamped rotor speeds.
    pub actuator: ActuatorMode,
    /// The vehicle: a preset's name (`paper`, `crazyflie`, `iris`), a vehicle file's path or
    /// an inline table ([`VehicleSpec`](crate::vehicle::VehicleSpec)); `None`: the scenario's,
    /// else `paper`.
    pub vehicle: Option<VehicleChoice>,
    /// Upper rotor speed, rad/s (`None`: the vehicle's).
    pub omega_max: Option<f64>,
    /// First-order motor lag time constant, s (`None`: the vehicle's; `0`: instantaneous).
    pub motor_time_constant: Option<f64>,
    /// Overrides of the nominal vehicle's parameters by name ([`QuadParams::NAMES`]).
    pub params: BTreeMap<String, f64>,
    /// Whether there is a ground at z = 0.
    pub ground: bool,
    /// The aerodynamics: `"paper"` (Table 1's linear drag alone), `"full"` (with airframe and
    /// rotor drag), or a map of [`Aerodynamics`]' fields (`model`, `ground_effect`,
    /// `air_density`, `drag_area`, `rotor_drag`, `rotor_radius`); what it leaves out is the
    /// vehicle's (the paper's vehicle: `paper`; the others: `full`).
    pub aero: AeroOptions,
}

impl Default for SimOptions {
    fn default() -> Self {
        let sim = SimConfig::default();
        Self {
            backend: sim.plant.backend,
            physics_hz: 1.0 / sim.physics_dt,
            actuator: sim.actuator.mode,
            vehicle: None,
            omega_max: None,
            motor_time_constant: None,
            params: BTreeMap::new(),
            ground: sim.plant.ground,
            aero: AeroOptions::default(),
        }
    }
}

impl SimOptions {
    /// The validated simulator configuration; the error names the offending field.
    pub fn build(&self) -> Result<SimConfig, ConfigError> {
        self.build_with(None)
    }

    /// [`SimOptions::build`] for flights of `scenario`: its `vehicle` unless these options
    /// name one.
    pub fn build_for(&self, scenario: &Scenario) -> Result<SimConfig, ConfigError> {
        self.build_with(scenario.vehicle.as_deref())
    }

    fn build_with(&self, scenario_vehicle: Option<&str>) -> Result<SimConfig, ConfigError> {
        physics_rate("physics_hz", self.physics_hz)?;
        let vehicle = match (&self.vehicle, scenario_vehicle) {
            (Some(v), _) => v.resolve()?,
            (None, Some(name)) => Vehicle::load(name)?,
            (None, None) => Vehicle::paper(),
        };
        let mut sim = SimConfig {
            physics_dt: 1.0 / self.physics_hz,
            ..SimConfig::default()
        };
        sim.plant.backend = self.backend;
        sim.plant.ground = self.ground;
        sim.vehicle = vehicle.kind;
        sim.nominal = vehicle.params;
        sim.actuator.mode = self.actuator;
        sim.actuator.omega_max = self.omega_max.unwrap_or(vehicle.motor.omega_max);
        sim.actuator.omega_min = vehicle.motor.omega_min;
        sim.actuator.motor_time_constant = match self.motor_time_constant {
            None => vehicle.motor.time_constant,
            Some(0.0) => None,
            Some(t) => Some(t),
        };
        sim.actuator.max_rotor_acceleration = vehicle.motor.max_acceleration;
        // The actuator's own rule, with the fields named as the user passed them.
        sim.actuator.check("")?;
        for (name, value) in &self.params {
            sim.nominal.set(name, *value)?;
        }
        sim.aero = self.aero.resolve(&vehicle.aero);
        sim.validate()?;
        Ok(sim)
    }
}

/// Checks a physics rate `value` (Hz) of argument `field`: finite, between [`MIN_PHYSICS_HZ`]
/// and [`MAX_PHYSICS_HZ`].
pub fn physics_rate(field: &str, value: f64) -> Result<(), ConfigError> {
    positive(field, value)?;
    if !(MIN_PHYSICS_HZ..=MAX_PHYSICS_HZ).contains(&value) {
        return Err(ConfigError::invalid(
            field,
            format!("must be between {MIN_PHYSICS_HZ} and {MAX_PHYSICS_HZ:e} Hz, got {value}"),
        ));
    }
    Ok(())
}

/// Physics steps per control step for rates `physics_hz` and `control_hz`, Hz: both finite and
/// positive, the physics rate within [`physics_rate`]'s range and a whole multiple of the
/// control rate (the controller acts on physics steps), at most [`MAX_SUBSTEPS`] physics steps
/// per control step. The one place this check is written: the env, the runner and the Python
/// front ends all call it.
///
/// ```
/// use quadsmc_env::control_substeps;
/// assert_eq!(control_substeps(1000.0, 100.0), Ok(10));
/// assert!(control_substeps(1000.0, 300.0).unwrap_err().to_string().contains("whole multiple"));
/// ```
pub fn control_substeps(physics_hz: f64, control_hz: f64) -> Result<usize, ConfigError> {
    physics_rate("physics_hz", physics_hz)?;
    positive("control_hz", control_hz)?;
    let ratio = physics_hz / control_hz;
    if ratio < 1.0 - 1e-9 || (ratio - ratio.round()).abs() > 1e-6 {
        return Err(ConfigError::invalid(
            "control_hz",
            format!(
                "physics_hz ({physics_hz}) must be a whole multiple of control_hz ({control_hz})"
            ),
        ));
    }
    let substeps = ratio.round();
    if substeps > MAX_SUBSTEPS as f64 {
        return Err(ConfigError::invalid(
            "control_hz",
            format!(
                "physics_hz / control_hz = {substeps:e} physics steps per control step, more than {MAX_SUBSTEPS}"
            ),
        ));
    }
    Ok(substeps as usize)
}

/// A quadcopter flying one scenario.
///
/// ```
/// use quadsmc_env::{Command, Scenario, SimConfig, Simulator};
/// let mut sim = Simulator::new(SimConfig::default(), Scenario::preset("hover").unwrap()).unwrap();
/// sim.reset(0);
/// let hover = sim.plant_params().m * sim.plant_params().g;
/// for _ in 0..100 {
///     sim.step(Command::Wrench([hover, 0.0, 0.0, 0.0]));
/// }
/// assert!(sim.truth().position[2].abs() < 1e-3);
/// ```
#[derive(Debug)]
pub struct Simulator {
    config: SimConfig,
    scenario: Scenario,
    plant_params: QuadParams,
    plant: Plant,
    actuator: Actuator,
    noise: Option<NoiseStream>,
    wind: Option<Wind>,
    /// The wind of the last physics step, m/s.
    last_wind: [f64; 3],
    yaw: YawUnwrapper,
    steps: u64,
    state: QuadState,
    touchdown_speed: Option<f64>,
}

impl Simulator {
    /// A simulator of `scenario` (validated with `config`); call [`reset`](Self::reset) before stepping.
    pub fn new(config: SimConfig, scenario: Scenario) -> Result<Self, ConfigError> {
        config.validate()?;
        scenario.validate()?;
        if let Some(noise) = &scenario.noise {
            // The measurement is taken once per physics step: a shorter hold never shows, and
            // the stream would draw `duration / sample_time` samples (a hang for tiny values).
            if noise.sample_time < config.physics_dt * (1.0 - 1e-9) {
                return Err(ConfigError::invalid(
                    "noise.sample_time",
                    format!(
                        "must be >= physics_dt ({}), got {}",
                        config.physics_dt, noise.sample_time
                    ),
                ));
            }
        }
        let plant_params = scenario.params.apply(&config.nominal)?;
        let state = Self::initial_state(&scenario);
        let plant = Plant::new(&config.plant, &plant_params, &state, config.physics_dt);
        let actuator = Actuator::new(config.actuator, &plant_params);
        let mut sim = Self {
            config,
            scenario,
            plant_params,
            plant,
            actuator,
            noise: None,
            wind: None,
            last_wind: [0.0; 3],
            yaw: YawUnwrapper::new(0.0),
            steps: 0,
            state,
            touchdown_speed: None,
        };
        sim.reset(0);
        Ok(sim)
    }

    fn initial_state(scenario: &Scenario) -> QuadState {
        let p = scenario.initial_position;
        QuadState {
            attitude: quat_from_euler_zyx(0.0, 0.0, scenario.initial_yaw),
            ..QuadState::at_rest(DVec3::new(p[0], p[1], p[2]))
        }
    }

    /// Back to the scenario's start with the scenario's plant parameters; `seed` drives the
    /// noise stream when the scenario does not fix its own.
    pub fn reset(&mut self, seed: u64) {
        let params = self
            .scenario
            .params
            .apply(&self.config.nominal)
            .expect("validated");
        self.reset_with_params(seed, params);
    }

    /// Back to the start with explicit plant parameters (domain randomisation). The caller
    /// validates `params`.
    pub fn reset_with_params(&mut self, seed: u64, params: QuadParams) {
        self.plant_params = params;
        self.state = Self::initial_state(&self.scenario);
        self.plant
            .reset(&params, &self.state, self.config.physics_dt);
        self.actuator.reset(&params);
        self.noise = self.scenario.noise.map(|spec| NoiseStream::new(spec, seed));
        self.wind = self
            .scenario
            .wind
            .as_ref()
            .map(|spec| Wind::new(spec, seed));
        self.last_wind = self.wind.as_mut().map_or([0.0; 3], |w| w.at(0.0));
        // The scenario's yaw, not the wrapped one of the attitude: a start at ψ = 5 rad must
        // not hide a 2π step.
        self.yaw = YawUnwrapper::new(self.scenario.initial_yaw);
        self.steps = 0;
        self.touchdown_speed = None;
    }

    /// One physics step under `command` (held over the step). Returns what the actuators did.
    #[inline]
    pub fn step(&mut self, command: Command) -> ActuatorOutput {
        let (output, input) = self.actuate(command);
        self.plant.step(&input, self.config.physics_dt);
        self.advance();
        output
    }

    /// The first half of [`step`](Self::step) for a plant in a shared world: the actuators
    /// realise `command` and the plant's loads are applied; the world's owner then steps the
    /// world and calls [`sync_step`](Self::sync_step). The same arithmetic as `step`.
    #[inline]
    pub(crate) fn apply_step(&mut self, command: Command) -> ActuatorOutput {
        let (output, input) = self.actuate(command);
        self.plant.apply(&input, self.config.physics_dt);
        output
    }

    /// The second half of a shared-world step: reads the plant's state back.
    #[inline]
    pub(crate) fn sync_step(&mut self) {
        self.plant.sync();
        self.advance();
    }

    /// Takes the plant out of its shared world until the next reset (an ended episode).
    pub(crate) fn park(&mut self) {
        self.plant.park();
    }

    /// Puts a parked plant back into its shared world's simulation.
    pub(crate) fn unpark(&mut self) {
        self.plant.unpark();
    }

    /// The plant (for the vector env to move it into a shared world).
    pub(crate) fn plant_mut(&mut self) -> &mut Plant {
        &mut self.plant
    }

    #[inline]
    fn actuate(&mut self, command: Command) -> (ActuatorOutput, PlantInput) {
        let t = self.time();
        let dt = self.config.physics_dt;
        let output = self.actuator.step(command, dt);
        if let Some(w) = &mut self.wind {
            self.last_wind = w.at(t);
        }
        let input = PlantInput {
            actuator: output,
            disturbance: self.scenario.disturbance.map_or([0.0; 6], |d| d.at(t)),
            wind: self.last_wind,
            aero: self.config.aero,
        };
        (output, input)
    }

    /// After the plant integrated a step: state, step count, continuous yaw, touchdown.
    #[inline]
    fn advance(&mut self) {
        let vz_before = self.state.velocity.z;
        self.state = self.plant.state();
        self.steps += 1;
        if self.state.attitude.is_finite() {
            self.yaw.update(yaw_zyx(self.state.attitude));
        }
        let touching = self.state.position.z <= CONTACT_HEIGHT;
        self.touchdown_speed = (touching && vz_before < 0.0).then_some(-vz_before);
    }

    /// Simulated time, s (`steps × dt`, not a running sum).
    #[inline]
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.config.physics_dt
    }

    /// Physics steps since the last reset.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Physics step, s.
    pub fn dt(&self) -> f64 {
        self.config.physics_dt
    }

    /// The true rigid-body state.
    pub fn state(&self) -> &QuadState {
        &self.state
    }

    /// The true state in the paper's coordinates (continuous yaw).
    pub fn truth(&self) -> Measurement {
        Measurement::from_state(self.time(), &self.state, self.yaw.yaw())
    }

    /// What a controller sees: the truth with the scenario's noise on `[φ, θ, ψ, x, y, z]`.
    pub fn measure(&mut self) -> Measurement {
        let mut m = self.truth();
        if let Some(noise) = &mut self.noise {
            let n = noise.sample(m.time);
            for i in 0..3 {
                m.euler[i] += n[i];
                m.position[i] += n[i + 3];
            }
        }
        m
    }

    /// The wind the vehicle flew through in the last physics step (at the reset: at t = 0),
    /// inertial, m/s; zero without wind.
    pub fn wind(&self) -> [f64; 3] {
        self.last_wind
    }

    /// The reference at the current time.
    pub fn reference(&self) -> RefPoint {
        self.scenario.reference.sample(self.time())
    }

    /// The scenario flown.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The scenario, for the env's random tasks to move its start and reference before a
    /// reset (they keep it valid: finite values only).
    pub(crate) fn scenario_mut(&mut self) -> &mut Scenario {
        &mut self.scenario
    }

    /// The settings.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// What the controller assumes (Table 1 unless overridden).
    pub fn nominal_params(&self) -> &QuadParams {
        &self.config.nominal
    }

    /// What the plant really is in this flight.
    pub fn plant_params(&self) -> &QuadParams {
        &self.plant_params
    }

    /// The actuator and its motor state.
    pub fn actuator(&self) -> &Actuator {
        &self.actuator
    }

    /// The integrating backend.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// Downward speed at the moment the last step touched the ground, if it did.
    pub fn touchdown_speed(&self) -> Option<f64> {
        self.touchdown_speed
    }
}
