//! The sliding-mode controller family: one control law, four reaching laws.

use quadsmc_env::{Measurement, QuadParams, RefPoint};

use super::model::{channel, ControlModel};
use super::presets::SmcGains;
use super::reaching::{Law, LawKind, ReachingLaw};
use super::surface::SlidingSurface;
use crate::cascade::allocation::{OutputMode, OutputStage};
use crate::cascade::setpoints::{
    attitude_setpoints, CascadeOptions, SetpointFilter, SetpointRates,
};
use crate::controller::{ControlOutput, Controller};
use crate::error::ControlError;

/// One channel of a sliding-mode controller: a surface and a reaching law.
///
/// Its control law is the paper's eqs 37/42/47/51, written once for every law:
///
/// `U = (1/b) [Xd'' − f − σ(S) − 2λe' − λ²e]`, `S = e' + λe`,
///
/// which makes `S' = −λS − σ(S) + d` for a disturbance `d` of the channel's acceleration.
///
/// ```
/// use quadsmc_controllers::{Law, SlidingSurface, SmcChannel};
/// let ch = SmcChannel { surface: SlidingSurface::new(2.0).unwrap(), law: Law::sign(0.5).unwrap() };
/// // z channel at hover height, at rest: U = m g (b = 1/m, f = −g).
/// let (u, s) = ch.control(0.0, 0.0, 0.0, -9.806, 1.0 / 0.65);
/// assert_eq!(s, 0.0);
/// assert!((u - 0.65 * 9.806).abs() < 1e-12);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmcChannel {
    /// The sliding surface `S = e' + λe`.
    pub surface: SlidingSurface,
    /// The reaching law `σ(S)`.
    pub law: Law,
}

impl SmcChannel {
    /// `(U, S)` for error `e`, error rate `e_dot`, reference acceleration `xd_ddot`, drift `f` and
    /// input gain `b`.
    #[inline]
    pub fn control(&self, e: f64, e_dot: f64, xd_ddot: f64, f: f64, b: f64) -> (f64, f64) {
        let s = self.surface.value(e, e_dot);
        let u = (xd_ddot - f - self.law.switching(s) - self.surface.linear_feedback(e, e_dot)) / b;
        (u, s)
    }
}

/// Internals of the last control step, per channel `[φ, θ, ψ, x, y, z]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SmcDiagnostics {
    /// Sliding variables `S_i`.
    pub surface: [f64; 6],
    /// Switching terms `σ_i(S_i)`.
    pub switching: [f64; 6],
    /// Channel controls `[U2, U3, U4, Ux, Uy, Uz]`.
    pub channel_controls: [f64; 6],
    /// Errors `e_i` and their rates.
    pub error: [f64; 6],
    /// Error rates `e_i'`.
    pub error_rate: [f64; 6],
}

/// The paper's hierarchical sliding-mode controller (Figure 2): x, y, z and ψ loops, eq 27,
/// then the φ, θ loops; the same code for SMC, S-SMC, SSF-SMC and MSMC, which differ only in
/// their reaching law.
///
/// ```
/// use quadsmc_controllers::{Controller, LawKind, SlidingModeController, SmcGains};
/// use quadsmc_env::{Measurement, QuadParams, RefPoint};
/// let params = QuadParams::default();
/// let mut msmc = SlidingModeController::builder(SmcGains::paper(LawKind::ModifiedExponential))
///     .epsilon(0.1)
///     .build(&params)
///     .unwrap();
/// let out = msmc.control(&Measurement::default(), &RefPoint::default(), 1e-3);
/// assert!((out.wrench[0] - params.m * params.g).abs() < 1e-9); // at the set-point: hover thrust
/// assert_eq!(msmc.name(), "MSMC");
/// ```
#[derive(Clone, Debug)]
pub struct SlidingModeController {
    name: String,
    gains: SmcGains,
    epsilon: f64,
    model: ControlModel,
    channels: [SmcChannel; 6],
    cascade: CascadeOptions,
    filters: [SetpointFilter; 2],
    output: OutputStage,
    last: SmcDiagnostics,
}

/// Builds a [`SlidingModeController`]: gains, ε, cascade options and output mode.
#[derive(Clone, Debug)]
pub struct SmcBuilder {
    gains: SmcGains,
    epsilon: Option<f64>,
    cascade: CascadeOptions,
    output: OutputMode,
}

impl SmcBuilder {
    /// ε of the smooth laws, used when the gains do not fix it (pass the scenario's). Default 0.1.
    pub fn epsilon(mut self, epsilon: f64) -> Self {
        self.epsilon = Some(epsilon);
        self
    }

    /// The cascade options (default: the paper's).
    pub fn cascade(mut self, cascade: CascadeOptions) -> Self {
        self.cascade = cascade;
        self
    }

    /// What the controller hands to the actuators (default: the wrench).
    pub fn output(mut self, output: OutputMode) -> Self {
        self.output = output;
        self
    }

    /// The controller for a vehicle with (nominal) parameters `params`.
    pub fn build(self, params: &QuadParams) -> Result<SlidingModeController, ControlError> {
        params.validate()?;
        self.cascade.validate()?;
        self.output.validate()?;
        let epsilon = self.gains.epsilon_or(self.epsilon.unwrap_or(0.1));
        let channels = self
            .gains
            .channels(epsilon)?
            .map(|(surface, law)| SmcChannel { surface, law });
        Ok(SlidingModeController {
            name: self.gains.name.clone(),
            gains: self.gains,
            epsilon,
            model: ControlModel::new(params),
            channels,
            cascade: self.cascade,
            filters: [SetpointFilter::default(); 2],
            output: OutputStage::new(params, self.output),
            last: SmcDiagnostics::default(),
        })
    }
}

impl SlidingModeController {
    /// A builder with `gains`, the paper cascade and wrench output.
    pub fn builder(gains: SmcGains) -> SmcBuilder {
        SmcBuilder {
            gains,
            epsilon: None,
            cascade: CascadeOptions::paper(),
            output: OutputMode::Wrench,
        }
    }

    /// A paper controller (Table 2 gains, paper cascade, ideal wrench output) for ε `epsilon`.
    pub fn paper(law: LawKind, params: &QuadParams, epsilon: f64) -> Result<Self, ControlError> {
        Self::builder(SmcGains::paper(law))
            .epsilon(epsilon)
            .build(params)
    }

    /// The gains.
    pub fn gains(&self) -> &SmcGains {
        &self.gains
    }

    /// The ε in use.
    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }

    /// The six channels `[φ, θ, ψ, x, y, z]`.
    pub fn channels(&self) -> &[SmcChannel; 6] {
        &self.channels
    }

    /// The cascade options.
    pub fn cascade(&self) -> &CascadeOptions {
        &self.cascade
    }

    /// Sliding variables, switching terms and errors of the last step.
    pub fn diagnostics(&self) -> &SmcDiagnostics {
        &self.last
    }

    /// Runs one channel and records its diagnostics.
    #[inline]
    fn channel(&mut self, i: usize, e: f64, e_dot: f64, xd_ddot: f64, f: f64) -> f64 {
        let ch = &self.channels[i];
        let (u, s) = ch.control(e, e_dot, xd_ddot, f, self.model.b[i]);
        let d = &mut self.last;
        d.surface[i] = s;
        d.switching[i] = ch.law.switching(s);
        d.channel_controls[i] = u;
        d.error[i] = e;
        d.error_rate[i] = e_dot;
        u
    }
}

impl Controller for SlidingModeController {
    fn name(&self) -> &str {
        &self.name
    }

    fn reset(&mut self) {
        self.filters.iter_mut().for_each(SetpointFilter::reset);
        self.last = SmcDiagnostics::default();
    }

    fn control(&mut self, m: &Measurement, r: &RefPoint, dt: f64) -> ControlOutput {
        let x = m.outputs();
        let v = m.output_rates();
        let f = self.model.drift(v);

        // Outer loops: force components Ux, Uy, Uz (eq 26) and the yaw moment U4.
        let mut u_pos = [0.0; 3];
        for (j, slot) in u_pos.iter_mut().enumerate() {
            let i = channel::X + j;
            *slot = self.channel(
                i,
                x[i] - r.position[j],
                v[i] - r.velocity[j],
                r.acceleration[j],
                f[i],
            );
        }
        let [psi_d, dpsi_d, ddpsi_d] = r.yaw;
        let u4 = self.channel(channel::PSI, x[2] - psi_d, v[2] - dpsi_d, ddpsi_d, f[2]);

        // Eq 27, then the attitude loops U2, U3.
        let yaw = self.cascade.eq27_yaw(psi_d, x[2]);
        let sp = attitude_setpoints(u_pos, yaw).map(|a| self.cascade.limit_tilt(a));
        let mut u_att = [0.0; 2];
        for (i, slot) in u_att.iter_mut().enumerate() {
            let (rate, acc) = match self.cascade.setpoint_rates {
                SetpointRates::Zero => (0.0, 0.0),
                SetpointRates::Filtered { bandwidth } => {
                    self.filters[i].update(sp[i], bandwidth, dt)
                }
            };
            *slot = self.channel(i, x[i] - sp[i], v[i] - rate, acc, f[i]);
        }

        let u1 = self.cascade.thrust(u_pos[2], x[0], x[1]);
        let wrench = [u1, u_att[0], u_att[1], u4];
        ControlOutput {
            command: self.output.command(wrench),
            setpoint: [sp[0], sp[1], psi_d],
            wrench,
        }
    }

    fn boxed_clone(&self) -> Box<dyn Controller> {
        Box::new(self.clone())
    }
}
