//! The cascade every position controller shares: from the position loops' force to what the
//! actuators apply.
//!
//! The x, y, z loops ask for a force `Ux, Uy, Uz`; eq 27 turns it into roll and pitch set-points
//! for the attitude loops and the thrust `U1` ([`setpoints`]: thrust mode, tilt limit, yaw of
//! eq 27, set-point rates). The attitude loops' torques `U2..U4` with `U1` form the wrench, which
//! [`allocation`] hands to the actuators as it is or as the four rotor speeds of the mixer. The
//! sliding-mode family and the PID baseline both fly through it; the MSMC attitude loop that the
//! environment's `attitude` mode uses is made of sliding-mode channels and lives with them
//! ([`crate::sliding_mode::attitude_loop`]).

pub mod allocation;
pub mod setpoints;

pub use allocation::{Allocation, OutputMode, OutputStage};
pub use setpoints::{
    attitude_setpoints, CascadeOptions, Eq27Yaw, SetpointFilter, SetpointRates, ThrustMode,
};
