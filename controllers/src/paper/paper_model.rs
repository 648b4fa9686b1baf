//! The paper's simplified Euler-angle model as a second, independent plant.
//!
//! This is the paper's own plant (eqs 12–17 with the body rates taken as the Euler rates),
//! integrated by semi-implicit Euler at 1 ms, no ground, ideal actuation. Flying our controllers on it separates what the *controllers* do from what the
//! full Newton–Euler plant (rapier or the exact integrator) adds: large tilts, the Euler-rate
//! kinematics, the rigid-body gyroscopic coupling. It is a reference for the reproduction, not a
//! backend of the simulator.

use quadsmc_env::math::body_rates_from_euler;
use quadsmc_env::{Measurement, NoiseStream, QuadParams, RefPoint, RotorMixer, Scenario, Wrench};

use crate::controller::{ControlOutput, Controller};
use crate::error::ControlError;
use crate::flight::runner::Signals;

/// State `X = [φ, θ, ψ, x, y, z]`, `X'` of the simplified model.
///
/// ```
/// use quadsmc_controllers::paper_model::PaperModel;
/// use quadsmc_env::QuadParams;
/// let p = QuadParams::default();
/// let mut plant = PaperModel::new(&p);
/// plant.step([p.m * p.g, 0.0, 0.0, 0.0], [0.0; 6], 1e-3);
/// assert!(plant.outputs()[5].abs() < 1e-12); // hover thrust holds it
/// ```
#[derive(Clone, Debug)]
pub struct PaperModel {
    params: QuadParams,
    mixer: RotorMixer,
    x: [f64; 6],
    v: [f64; 6],
}

impl PaperModel {
    /// At rest, level, at the origin.
    pub fn new(params: &QuadParams) -> Self {
        Self {
            params: *params,
            mixer: RotorMixer::new(params),
            x: [0.0; 6],
            v: [0.0; 6],
        }
    }

    /// `X = [φ, θ, ψ, x, y, z]` (rad, m).
    pub fn outputs(&self) -> [f64; 6] {
        self.x
    }

    /// `X'` (rad/s, m/s).
    pub fn rates(&self) -> [f64; 6] {
        self.v
    }

    /// The noise-free measurement at time `t` (body rates from eq 4).
    pub fn measurement(&self, t: f64) -> Measurement {
        let euler = [self.x[0], self.x[1], self.x[2]];
        let rates = [self.v[0], self.v[1], self.v[2]];
        Measurement {
            time: t,
            position: [self.x[3], self.x[4], self.x[5]],
            velocity: [self.v[3], self.v[4], self.v[5]],
            euler,
            euler_rates: rates,
            body_rates: body_rates_from_euler(euler, rates).to_array(),
        }
    }

    /// One semi-implicit Euler step under wrench `u` and disturbance accelerations `d` (eq 28):
    /// `φ'' = [l U2 + (Iy − Iz) θ'ψ' − Jr Ω_r θ' − Kfax φ'|φ'|]/Ix` and likewise for θ, ψ;
    /// `x'' = [(cφ sθ cψ + sφ sψ) U1 − Kftx x']/m`, ..., `z'' = [cφ cθ U1 − Kftz z']/m − g`.
    pub fn step(&mut self, u: Wrench, d: [f64; 6], dt: f64) {
        let p = &self.params;
        let omega_r = self
            .mixer
            .net_rotor_speed(self.mixer.rotor_speeds(u, f64::INFINITY));
        let (sph, cph) = self.x[0].sin_cos();
        let (sth, cth) = self.x[1].sin_cos();
        let (sps, cps) = self.x[2].sin_cos();
        let [dph, dth, dps, vx, vy, vz] = self.v;
        let a = [
            (p.l * u[1] + (p.iy - p.iz) * dth * dps
                - p.jr * omega_r * dth
                - p.kfax * dph * dph.abs())
                / p.ix,
            (p.l * u[2] + (p.iz - p.ix) * dph * dps + p.jr * omega_r * dph
                - p.kfay * dth * dth.abs())
                / p.iy,
            (u[3] + (p.ix - p.iy) * dph * dth - p.kfaz * dps * dps.abs()) / p.iz,
            ((cph * sth * cps + sph * sps) * u[0] - p.kftx * vx) / p.m,
            ((cph * sth * sps - sph * cps) * u[0] - p.kfty * vy) / p.m,
            (cph * cth * u[0] - p.kftz * vz) / p.m - p.g,
        ];
        for i in 0..6 {
            self.v[i] += dt * (a[i] + d[i]);
            self.x[i] += dt * self.v[i];
        }
    }
}

/// Flies `controller` (built for the nominal vehicle, ideal wrench output) through `scenario` on
/// the simplified model of the scenario's plant parameters, at step `dt`, and returns the same
/// signals as [`crate::flight::runner::fly`] (errors against the commanded attitude and the reference).
/// Stops early, with the signals so far, if the state stops being finite.
pub fn fly_paper_model(
    controller: &mut dyn Controller,
    scenario: &Scenario,
    nominal: &QuadParams,
    dt: f64,
) -> Result<Signals, ControlError> {
    fly_paper_model_observed(controller, scenario, nominal, dt, 0, &mut |_| {})
}

/// One instant of a flight on the simplified model, handed to the observer of
/// [`fly_paper_model_observed`] before the step.
#[derive(Clone, Copy, Debug)]
pub struct PaperInstant<'a> {
    /// Time since the start, s.
    pub time: f64,
    /// True `X = [φ, θ, ψ, x, y, z]`.
    pub outputs: &'a [f64; 6],
    /// True body rates `Ω`, rad/s.
    pub body_rates: [f64; 3],
    /// The scenario's reference at this instant.
    pub reference: &'a RefPoint,
    /// What the controller commanded at this instant.
    pub output: &'a ControlOutput,
}

/// [`fly_paper_model`] with the noise stream seeded by `seed` (scenarios that fix their own
/// seed keep it), showing every instant to `observe` (e.g. to record the attitude or the tilt
/// `acos(cos φ cos θ)` the flight reaches).
pub fn fly_paper_model_observed(
    controller: &mut dyn Controller,
    scenario: &Scenario,
    nominal: &QuadParams,
    dt: f64,
    seed: u64,
    observe: &mut dyn FnMut(PaperInstant<'_>),
) -> Result<Signals, ControlError> {
    crate::error::positive("dt", dt)?;
    let params = scenario.params.apply(nominal)?;
    let mut plant = PaperModel::new(&params);
    plant.x[3..].copy_from_slice(&scenario.initial_position);
    plant.x[2] = scenario.initial_yaw;
    let mut noise = scenario.noise.map(|spec| NoiseStream::new(spec, seed));
    controller.reset();
    let n = (scenario.duration / dt).round() as usize;
    let mut s = Signals {
        dt,
        ..Default::default()
    };
    for k in 0..n {
        let t = k as f64 * dt;
        let truth = plant.measurement(t);
        let mut m = truth;
        if let Some(noise) = &mut noise {
            let e = noise.sample(t);
            for i in 0..3 {
                m.euler[i] += e[i];
                m.position[i] += e[i + 3];
            }
        }
        let r = scenario.reference.sample(t);
        let o = controller.control(&m, &r, dt);
        let x = truth.outputs();
        let target = [
            o.setpoint[0],
            o.setpoint[1],
            r.yaw[0],
            r.position[0],
            r.position[1],
            r.position[2],
        ];
        if !x.iter().chain(&o.wrench).all(|v| v.is_finite()) {
            break;
        }
        observe(PaperInstant {
            time: t,
            outputs: &x,
            body_rates: truth.body_rates,
            reference: &r,
            output: &o,
        });
        for (i, e) in s.errors.iter_mut().enumerate() {
            e.push(x[i] - target[i]);
        }
        let w = plant.mixer.rotor_speeds(o.wrench, f64::INFINITY);
        for i in 0..4 {
            s.wrench[i].push(o.wrench[i]);
        }
        for (i, r) in s.rotor_speeds.iter_mut().enumerate() {
            r.push(w[i]);
        }
        let d = scenario.disturbance.map_or([0.0; 6], |d| d.at(t));
        plant.step(o.wrench, d, dt);
    }
    Ok(s)
}
