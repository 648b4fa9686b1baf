//! A physics-rate record of an episode, for metrics computed exactly as the closed-loop
//! runner's (same sampling, same signals), whatever drives the env.

use crate::actuator::ActuatorOutput;
use crate::sim::Simulator;

use super::episode::tracking_errors;

/// What the plant did at every physics step of the current episode.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    /// Physics step, s.
    pub dt: f64,
    /// Per channel `[φ, θ, ψ, x, y, z]` after each physics step, true state: φ and θ themselves
    /// (against level: an agent commands no attitude set-point), `ψ − ψd` continuous,
    /// `x − xd`, `y − yd`, `z − zd` against the reference (rad, m).
    pub errors: [Vec<f64>; 6],
    /// The wrench `[U1..U4]` the actuators applied over each step (N, N, N, N·m).
    pub wrench: [Vec<f64>; 4],
    /// The rotor speeds behind it, rad/s.
    pub rotor_speeds: [Vec<f64>; 4],
}

impl Recording {
    /// An empty record of steps of `dt` seconds.
    pub fn new(dt: f64) -> Self {
        Self {
            dt,
            ..Self::default()
        }
    }

    /// Physics steps recorded.
    pub fn len(&self) -> usize {
        self.errors[0].len()
    }

    /// Whether nothing is recorded.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Forgets the steps (a new episode).
    pub fn clear(&mut self) {
        self.errors.iter_mut().for_each(Vec::clear);
        self.wrench.iter_mut().for_each(Vec::clear);
        self.rotor_speeds.iter_mut().for_each(Vec::clear);
    }

    /// Appends the step `sim` just took with actuator output `out`.
    pub(crate) fn push(&mut self, sim: &Simulator, out: &ActuatorOutput) {
        let truth = sim.truth();
        let e = tracking_errors(&truth, &sim.reference());
        let channels = [truth.euler[0], truth.euler[1], e[3], e[0], e[1], e[2]];
        for (v, x) in self.errors.iter_mut().zip(channels) {
            v.push(x);
        }
        for i in 0..4 {
            self.wrench[i].push(out.wrench[i]);
            self.rotor_speeds[i].push(out.rotor_speeds[i]);
        }
    }
}
