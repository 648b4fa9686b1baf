//! The attitude loop behind `action_mode="attitude"`.

use pyo3::exceptions::PyValueError;
use pyo3::PyResult;
use quadsmc_env::{ActionMode, AttitudeLoop, EnvConfig};

/// The inner loop an env of `config` needs (`None` unless the mode is `attitude`).
pub fn attitude_loop(config: &EnvConfig) -> PyResult<Option<Box<dyn AttitudeLoop>>> {
    if config.action_mode != ActionMode::Attitude {
        return Ok(None);
    }
    Err(PyValueError::new_err(
        "action_mode `attitude` is not available in this build: it needs the MSMC attitude loop of quadsmc-controllers",
    ))
}
