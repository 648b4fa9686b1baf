//! The interface every controller of the benchmark implements.

use quadsmc_env::{Command, Measurement, RefPoint, Wrench};

/// What one control step produced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlOutput {
    /// What goes to the actuators.
    pub command: Command,
    /// The attitude set-points `[φd, θd, ψd]`, rad (`ψd` as tracked, continuous).
    pub setpoint: [f64; 3],
    /// The wrench `[U1, U2, U3, U4]` the controller asked for, before any rotor allocation.
    pub wrench: Wrench,
}

/// A quadcopter flight controller: measurement and reference in, actuator command out.
///
/// Controllers are built from the *nominal* parameters (`Simulator::nominal_params`), never
/// from the plant's.
pub trait Controller: Send + Sync + std::fmt::Debug {
    /// Short display name ("MSMC", "PID", ...).
    fn name(&self) -> &str;
    /// Forget internal state (integrators, filters) before a new flight.
    fn reset(&mut self);
    /// One control step: `dt` is the time since the previous step (the control period).
    fn control(
        &mut self,
        measurement: &Measurement,
        reference: &RefPoint,
        dt: f64,
    ) -> ControlOutput;
    /// A boxed copy in its current state.
    fn boxed_clone(&self) -> Box<dyn Controller>;
}

impl Clone for Box<dyn Controller> {
    fn clone(&self) -> Self {
        self.boxed_clone()
    }
}
