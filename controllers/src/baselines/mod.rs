//! The two controllers the sliding-mode family is measured against: a cascaded PID
//! position/attitude controller ([`pid`], through the same eq-27 cascade) and the geometric
//! tracking controller on SE(3) ([`se3`], which commands the thrust direction directly).

pub mod pid;
pub mod se3;

pub use pid::{PidController, PidGains};
pub use se3::{Se3Controller, Se3Gains};
