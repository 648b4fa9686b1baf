//! The MSMC attitude channels as the environment's inner attitude loop: what
//! `action_mode = "attitude"` flies in Rust and in Python alike
//! ([`crate::inner_loop::env_inner_loop`] chooses it).

use quadsmc_env::{AttitudeLoop, EnvConfig, Measurement, QuadParams};

use super::model::ControlModel;
use super::presets::SmcGains;
use super::reaching::LawKind;
use super::smc::SmcChannel;
use crate::error::ControlError;

/// `[U2, U3, U4]` from attitude set-points `[φd, θd, ψd]` with the φ, θ, ψ channels of a
/// sliding-mode controller (set-point rates zero, as the trait specifies), for
/// `quadsmc_env::ActionMode::Attitude`.
///
/// ```
/// use quadsmc_controllers::MsmcAttitudeLoop;
/// use quadsmc_env::{AttitudeLoop, Measurement, QuadParams};
/// let mut l = MsmcAttitudeLoop::paper(&QuadParams::default());
/// let [u2, _, _] = l.torques([0.1, 0.0, 0.0], &Measurement::default(), 1e-3);
/// assert!(u2 > 0.0); // roll right: positive roll torque
/// ```
#[derive(Clone, Debug)]
pub struct MsmcAttitudeLoop {
    model: ControlModel,
    channels: [SmcChannel; 3],
    /// Optional symmetric bounds on `[U2, U3, U4]` (N, N, N·m).
    limits: Option<[f64; 3]>,
}

impl MsmcAttitudeLoop {
    /// MSMC's Table 2 attitude gains, ε = 0.1 (the hover value), `δ² = ε`, no torque limit.
    pub fn paper(params: &QuadParams) -> Self {
        Self::new(params, &SmcGains::paper(LawKind::ModifiedExponential), 0.1)
            .expect("paper gains are valid")
    }

    /// The attitude channels of `gains` (any law) with smoothing constant `epsilon`.
    pub fn new(params: &QuadParams, gains: &SmcGains, epsilon: f64) -> Result<Self, ControlError> {
        params.validate()?;
        let all = gains.channels(gains.epsilon_or(epsilon))?;
        Ok(Self {
            model: ControlModel::new(params),
            channels: std::array::from_fn(|i| SmcChannel {
                surface: all[i].0,
                law: all[i].1,
            }),
            limits: None,
        })
    }

    /// The paper's MSMC attitude channels with torques limited to what clamped rotors can add
    /// around hover without touching the thrust: `|U2|, |U3| ≤ b ω_h²`, `|U4| ≤ d ω_h²` (hover
    /// speed `ω_h`), so that even all three at their limits keep every rotor within
    /// `[ω_h²/4, 1.75 ω_h²]` ⊂ `[0, ω_max²]` for `ω_max ≥ 1.33 ω_h`.
    ///
    /// Why: the environment's attitude mode sends a wrench to a rotor-speed actuator that clamps
    /// each rotor; an unlimited yaw demand (MSMC asks `Iz λψ² · 1 rad ≈ 380 N·m` per radian of
    /// yaw error) puts two rotors at 0 and two at ω_max, and the thrust jumps with it. The
    /// sliding-mode loops themselves are unchanged: under saturation their steep sliding lines
    /// (slope λ/2 ≈ 70–85/s) still overshoot large set-point steps.
    pub fn for_rotors(params: &QuadParams, omega_max: f64) -> Result<Self, ControlError> {
        crate::error::positive("omega_max", omega_max)?;
        let hover_sq = params.hover_rotor_speed().powi(2);
        if omega_max * omega_max < 1.75 * hover_sq {
            return Err(ControlError::invalid(
                "omega_max",
                format!(
                    "{omega_max} rad/s leaves no margin above hover ({:.0} rad/s)",
                    hover_sq.sqrt()
                ),
            ));
        }
        Self::paper(params).with_limits([
            params.b * hover_sq,
            params.b * hover_sq,
            params.d * hover_sq,
        ])
    }

    /// Clamps the torques to `±limits` (e.g. what the rotors can deliver about hover: the
    /// paper's gains ask for far more than `b ω_max²` on a 0.1 rad error).
    pub fn with_limits(mut self, limits: [f64; 3]) -> Result<Self, ControlError> {
        for (i, l) in limits.iter().enumerate() {
            crate::error::positive(&format!("limits[{i}]"), *l)?;
        }
        self.limits = Some(limits);
        Ok(self)
    }
}

/// Fraction of the wrench-mode torque ranges (`b ω_max²` for roll and pitch, `2 d ω_max²` for
/// yaw) the environment's attitude loop may ask for. The paper's gains ask for far more than the
/// rotors give on a 0.1 rad error, and a loop that lives in saturation overshoots. 0.25 was chosen
/// by flying the SE(3) controller through the attitude mode on `hover` and `circle` at 100 Hz
/// (0.1: tilts over; 0.25 and 0.5: flies both; 1.0: tilts over on `circle`), when the env still
/// clamped each rotor on its own; it now allocates a wrench with priorities
/// (`RotorMixer::prioritised_speeds`), so the cap may be revisited.
pub const TORQUE_LIMIT_FRACTION: f64 = 0.25;

impl MsmcAttitudeLoop {
    /// The loop behind an environment's attitude mode: MSMC's Table 2 attitude gains for the
    /// nominal vehicle of `config`, the scenario's ε, torques clamped to
    /// [`TORQUE_LIMIT_FRACTION`] of the wrench-mode ranges (`b ω_max²`, `b ω_max²`,
    /// `2 d ω_max²`).
    pub fn for_env(config: &EnvConfig) -> Result<Self, ControlError> {
        let p = &config.sim.nominal;
        let w2 = config.sim.actuator.omega_max.powi(2);
        let f = TORQUE_LIMIT_FRACTION;
        let gains = SmcGains::paper(LawKind::ModifiedExponential);
        Self::new(p, &gains, config.scenario.epsilon)?.with_limits([
            f * p.b * w2,
            f * p.b * w2,
            f * 2.0 * p.d * w2,
        ])
    }
}

impl AttitudeLoop for MsmcAttitudeLoop {
    fn torques(&mut self, setpoint: [f64; 3], m: &Measurement, _dt: f64) -> [f64; 3] {
        let f = self.model.drift(m.output_rates());
        std::array::from_fn(|i| {
            let (u, _) = self.channels[i].control(
                m.euler[i] - setpoint[i],
                m.euler_rates[i],
                0.0,
                f[i],
                self.model.b[i],
            );
            match self.limits {
                Some(l) => u.clamp(-l[i], l[i]),
                None => u,
            }
        })
    }

    fn reset(&mut self) {}

    fn boxed_clone(&self) -> Box<dyn AttitudeLoop> {
        Box::new(self.clone())
    }
}
