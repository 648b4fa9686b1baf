//! The attitude loop behind `action_mode="attitude"`: the MSMC attitude channels of
//! `quadsmc-controllers`.

use pyo3::exceptions::PyValueError;
use pyo3::PyResult;
use quadsmc_controllers::{LawKind, MsmcAttitudeLoop, SmcGains};
use quadsmc_env::{ActionMode, AttitudeLoop, EnvConfig};

/// Fraction of the wrench-mode torque ranges (`b ω_max²` for roll and pitch, `2 d ω_max²` for
/// yaw) the attitude loop may ask for. The paper's gains ask for far more than the rotors give
/// on a 0.1 rad error, and a loop that lives in saturation overshoots. 0.25 was chosen by flying
/// the SE(3) controller through the attitude mode on `hover` and `circle` at 100 Hz (0.1: tilts
/// over; 0.25 and 0.5: flies both; 1.0: tilts over on `circle`), when the env still clamped each
/// rotor on its own; it now allocates a wrench with priorities (`RotorMixer::prioritised_speeds`),
/// so the cap may be revisited.
pub const TORQUE_LIMIT_FRACTION: f64 = 0.25;

/// The inner loop an env of `config` needs (`None` unless the mode is `attitude`): MSMC's
/// Table 2 attitude gains for the nominal vehicle, the scenario's ε, torques clamped to
/// [`TORQUE_LIMIT_FRACTION`] of the wrench-mode ranges.
pub fn attitude_loop(config: &EnvConfig) -> PyResult<Option<Box<dyn AttitudeLoop>>> {
    if config.action_mode != ActionMode::Attitude {
        return Ok(None);
    }
    let p = &config.sim.nominal;
    let w2 = config.sim.actuator.omega_max.powi(2);
    let f = TORQUE_LIMIT_FRACTION;
    let gains = SmcGains::paper(LawKind::ModifiedExponential);
    let l = MsmcAttitudeLoop::new(p, &gains, config.scenario.epsilon)
        .and_then(|l| l.with_limits([f * p.b * w2, f * p.b * w2, f * 2.0 * p.d * w2]))
        .map_err(|e| PyValueError::new_err(format!("attitude loop: {e}")))?;
    Ok(Some(Box::new(l)))
}
