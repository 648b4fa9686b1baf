//! The bounds of every size and rate a user can set, in one place.
//!
//! Each quantity that decides how much memory is allocated or how long one call runs has a
//! named maximum here; the constructor that takes it checks it with [`at_most`] (or
//! [`control_substeps`](crate::control_substeps) for rates) and the error names the argument.
//! A failed allocation aborts the process (it cannot be caught), so the bounds keep every
//! allocation far below what a workstation has; docs/LIMITS.md lists them for users.

use crate::error::FieldError;

/// Highest physics rate, Hz (a 1 µs step).
pub const MAX_PHYSICS_HZ: f64 = 1e6;
/// Lowest physics rate, Hz (a 1 s step: slower has no physical meaning for a quadcopter).
pub const MIN_PHYSICS_HZ: f64 = 1.0;
/// Most physics steps per control step (`substeps`, `control_every`): one env step or control
/// period is at most this many physics steps.
pub const MAX_SUBSTEPS: usize = 10_000;
/// Most environment steps of one episode.
pub const MAX_EPISODE_STEPS: f64 = 1e9;
/// Most environments of a vector env (each holds its own simulator).
pub const MAX_NUM_ENVS: usize = 65_536;
/// Most points of a sampled reference path (`reference_path(n)`: 13 floats a point).
pub const MAX_PATH_POINTS: usize = 10_000_000;
/// Most physics steps of one recorded flight, 5.5 h at 1 kHz: what a workstation holds. Its
/// signals take 112 bytes a step in Rust; `quadsmc.fly` holds them twice while it copies them
/// into numpy, about 250 bytes a step at the peak (5 GB at the limit; docs/LIMITS.md, Memory).
pub const MAX_FLIGHT_STEPS: f64 = 2e7;
/// Most full samples one flight keeps (about 400 bytes each).
pub const MAX_FLIGHT_SAMPLES: f64 = 5e6;
/// Most flights of one batch (`fly_batch`).
pub const MAX_BATCH_FLIGHTS: usize = 1_000_000;
/// Most physics steps of all the flights of one batch together (what the returned signals
/// hold at once).
pub const MAX_BATCH_STEPS: f64 = 2e8;
/// Largest swarm (`particles`).
pub const MAX_PARTICLES: usize = 100_000;
/// Most swarm iterations (`iterations`).
pub const MAX_ITERATIONS: usize = 1_000_000;
/// Most flights of one tuning run (`particles × iterations`).
pub const MAX_EVALUATIONS: f64 = 1e9;
/// Most worker threads (`threads`, `num_threads`).
pub const MAX_THREADS: usize = 1024;
/// Highest rotor speed limit, rad/s (about 950 000 rpm).
pub const MAX_OMEGA: f64 = 1e5;
/// Largest standard deviation of a measurement noise sample (`sqrt(power / sample_time)`),
/// in the output's unit (m or rad).
pub const MAX_NOISE_STD: f64 = 1e6;
/// Largest acceleration of a reference signal (a sine's `A (2π/T)²`, a step is exempt), in the
/// signal's unit per s².
pub const MAX_REFERENCE_ACCELERATION: f64 = 1e12;
/// Largest vehicle parameter of each kind (Table 1 names): far above any flying machine, low
/// enough that the forces they make stay finite.
pub const MAX_PARAMS: [(&str, f64); 15] = [
    ("m", 1e4),
    ("g", 1e3),
    ("ix", 1e4),
    ("iy", 1e4),
    ("iz", 1e4),
    ("l", 1e2),
    ("b", 1.0),
    ("d", 1.0),
    ("jr", 1e2),
    ("kftx", 1e3),
    ("kfty", 1e3),
    ("kftz", 1e3),
    ("kfax", 1e3),
    ("kfay", 1e3),
    ("kfaz", 1e3),
];
/// Longest motor time constant, s.
pub const MAX_MOTOR_TIME_CONSTANT: f64 = 1e3;

/// Largest half-width of a random task (`task.start`, `task.setpoint` in m; `task.start_yaw`,
/// `task.setpoint_yaw` in rad): wider draws overflow the observation's float32.
pub const MAX_TASK_WIDTH: f64 = 1e3;

/// Checks that the count `value` of `field` is at most `max`.
///
/// ```
/// use quadsmc_env::limits::{at_most, MAX_NUM_ENVS};
/// assert!(at_most("num_envs", 4, MAX_NUM_ENVS).is_ok());
/// let e = at_most("num_envs", 1 << 40, MAX_NUM_ENVS).unwrap_err();
/// assert!(e.to_string().contains("`num_envs`"));
/// ```
pub fn at_most(field: &str, value: usize, max: usize) -> Result<(), FieldError> {
    if value > max {
        return Err(FieldError::new(
            field,
            format!("must be <= {max}, got {value}"),
        ));
    }
    Ok(())
}

/// Checks that the count `value` of `field` is between 1 and `max`.
pub fn count(field: &str, value: usize, max: usize) -> Result<(), FieldError> {
    if value == 0 {
        return Err(FieldError::new(field, "must be >= 1, got 0"));
    }
    at_most(field, value, max)
}

/// Checks that the real `value` of `field` is at most `max` (and finite: NaN fails).
pub fn real_at_most(field: &str, value: f64, max: f64) -> Result<(), FieldError> {
    crate::error::finite(field, value)?;
    if value > max {
        return Err(FieldError::new(
            field,
            format!("must be <= {max:e}, got {value:e}"),
        ));
    }
    Ok(())
}
