//! Baseline 2: the geometric tracking controller on SE(3) of Lee, Leok and McClamroch
//! (CDC 2010), written for this crate's z-up inertial frame.

use quadsmc_env::math::{euler_zyx, quat_from_euler_zyx, DMat3, DQuat, DVec3};
use quadsmc_env::{Measurement, QuadParams, RefPoint};
use serde::{Deserialize, Serialize};

use crate::cascade::allocation::{OutputMode, OutputStage};
use crate::controller::{ControlOutput, Controller};
use crate::error::{non_negative, positive, ControlError};

/// Gains of [`Se3Controller`] in SI units.
///
/// Defaults (documented choice): per-axis position gains `kx = m ωn²`, `kv = 2 m ωn` with
/// ωn = 2 rad/s (x, y) and 3 rad/s (z), critically damped; attitude `kR = J ω²`,
/// `kΩ = 2ζ J ω` with ω = 20 rad/s, ζ = 0.9 for roll and pitch, ω = 5 rad/s, ζ = 1 for yaw; a
/// small clamped position integral (an extension of the 2010 controller, as in Goodarzi, Lee and
/// Lee 2013) so that the parameter-varied scenarios (mass ×2, ×0.5) do not keep a metre of
/// altitude error.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Se3Gains {
    /// Position gain per axis `[x, y, z]`, N/m.
    pub kx: [f64; 3],
    /// Velocity gain, N·s/m.
    pub kv: [f64; 3],
    /// Position-integral gain, N/(m·s).
    pub ki: [f64; 3],
    /// Bound on each position integral, m·s.
    pub integral_limit: f64,
    /// The integrals only run while `|e| ≤ zone` (m) on their axis, so that set-point steps do
    /// not wind them up.
    pub integral_zone: f64,
    /// Attitude gain per body axis, N·m (per unit of `e_R`).
    pub kr: [f64; 3],
    /// Angular-rate gain, N·m·s/rad.
    pub komega: [f64; 3],
    /// Largest yaw step handed to the attitude error, rad. `e_R` sees yaw modulo 2π and would take
    /// the short way round to ψd = 5 or 10 rad; the yaw set-point is fed as `ψ + clamp(ψd − ψ)`
    /// with the continuous yaw ψ, so the rotation error stays below 90° in yaw and the vehicle
    /// turns the long way the reference asks for.
    pub yaw_step_limit: f64,
}

impl Se3Gains {
    /// The default gains for a vehicle with `params` (they scale with mass and inertia).
    pub fn for_params(p: &QuadParams) -> Self {
        let wp = [2.0, 2.0, 3.0];
        let (wr, zr) = ([20.0, 20.0, 5.0], [0.9, 0.9, 1.0]);
        let j = [p.ix, p.iy, p.iz];
        Self {
            kx: wp.map(|w| p.m * w * w),
            kv: wp.map(|w| 2.0 * p.m * w),
            ki: [0.3 * p.m, 0.3 * p.m, 1.0 * p.m],
            integral_limit: 5.0,
            integral_zone: 0.5,
            kr: std::array::from_fn(|i| j[i] * wr[i] * wr[i]),
            komega: std::array::from_fn(|i| 2.0 * zr[i] * j[i] * wr[i]),
            yaw_step_limit: 1.0,
        }
    }

    /// Checks every gain and limit (fields named `se3.*`).
    pub fn validate(&self) -> Result<(), ControlError> {
        for i in 0..3 {
            positive(&format!("se3.kx[{i}]"), self.kx[i])?;
            positive(&format!("se3.kv[{i}]"), self.kv[i])?;
            non_negative(&format!("se3.ki[{i}]"), self.ki[i])?;
            positive(&format!("se3.kr[{i}]"), self.kr[i])?;
            positive(&format!("se3.komega[{i}]"), self.komega[i])?;
        }
        non_negative("se3.integral_limit", self.integral_limit)?;
        non_negative("se3.integral_zone", self.integral_zone)?;
        positive("se3.yaw_step_limit", self.yaw_step_limit)?;
        if self.yaw_step_limit >= std::f64::consts::FRAC_PI_2 {
            return Err(ControlError::invalid("se3.yaw_step_limit", "must be < π/2"));
        }
        Ok(())
    }
}

impl Default for Se3Gains {
    fn default() -> Self {
        Self::for_params(&QuadParams::default())
    }
}

/// The geometric controller: thrust `f = F·R e3` and moment
/// `M = −kR e_R − kΩ e_Ω + Ω × JΩ`, with `F = −kx e_x − kv e_v − ki ∫e_x + m g e3 + m ẍd`,
/// `R_d = [b1d, b2d, b3d]`, `b3d = F/|F|`, `b1d` from the yaw set-point, `e_R = ½ (R_dᵀR − RᵀR_d)^∨`,
/// `e_Ω = Ω` (desired angular rate taken as zero: the scenarios hold yaw constant).
///
/// ```
/// use quadsmc_controllers::{Controller, OutputMode, Se3Controller, Se3Gains};
/// use quadsmc_env::{Measurement, QuadParams, RefPoint};
/// let p = QuadParams::default();
/// let mut se3 = Se3Controller::new(Se3Gains::for_params(&p), &p, OutputMode::Wrench).unwrap();
/// let out = se3.control(&Measurement::default(), &RefPoint::default(), 1e-3);
/// assert!((out.wrench[0] - p.m * p.g).abs() < 1e-9 && out.wrench[3].abs() < 1e-12);
/// ```
#[derive(Clone, Debug)]
pub struct Se3Controller {
    gains: Se3Gains,
    m: f64,
    g: f64,
    l: f64,
    inertia: DVec3,
    integral: DVec3,
    output: OutputStage,
}

impl Se3Controller {
    /// The controller for a vehicle with nominal parameters `params`, handing `output` to the actuators.
    pub fn new(
        gains: Se3Gains,
        params: &QuadParams,
        output: OutputMode,
    ) -> Result<Self, ControlError> {
        gains.validate()?;
        params.validate()?;
        output.validate()?;
        Ok(Self {
            gains,
            m: params.m,
            g: params.g,
            l: params.l,
            inertia: params.inertia(),
            integral: DVec3::ZERO,
            output: OutputStage::new(params, output),
        })
    }

    /// The gains.
    pub fn gains(&self) -> &Se3Gains {
        &self.gains
    }
}

fn vee(m: DMat3) -> DVec3 {
    // Column-major: m.col(j)[i] = m[i][j]; the skew part [.]^∨ = (m32, m13, m21).
    DVec3::new(m.y_axis.z, m.z_axis.x, m.x_axis.y)
}

impl Controller for Se3Controller {
    fn name(&self) -> &str {
        "SE3"
    }

    fn reset(&mut self) {
        self.integral = DVec3::ZERO;
    }

    fn control(&mut self, m: &Measurement, r: &RefPoint, dt: f64) -> ControlOutput {
        let g = &self.gains;
        let v3 = |a: [f64; 3]| DVec3::from_array(a);
        let ex = v3(m.position) - v3(r.position);
        let ev = v3(m.velocity) - v3(r.velocity);
        let lim = g.integral_limit;
        let zone = g.integral_zone;
        let ex_int =
            DVec3::from_array(ex.to_array().map(|e| if e.abs() <= zone { e } else { 0.0 }));
        self.integral = (self.integral + ex_int * dt).clamp(DVec3::splat(-lim), DVec3::splat(lim));
        let force = -v3(g.kx) * ex - v3(g.kv) * ev - v3(g.ki) * self.integral
            + DVec3::new(0.0, 0.0, self.m * self.g)
            + self.m * v3(r.acceleration);

        let rot = DMat3::from_quat(quat_from_euler_zyx(m.euler[0], m.euler[1], m.euler[2]));
        let thrust = force.dot(rot.z_axis);

        let psi = m.euler[2];
        let psi_c = psi + (r.yaw[0] - psi).clamp(-g.yaw_step_limit, g.yaw_step_limit);
        let b3d = force.try_normalize().unwrap_or(DVec3::Z);
        let b1c = DVec3::new(psi_c.cos(), psi_c.sin(), 0.0);
        let b2d = b3d.cross(b1c).try_normalize().unwrap_or(DVec3::Y);
        let b1d = b2d.cross(b3d);
        let rd = DMat3::from_cols(b1d, b2d, b3d);

        let e_r = 0.5 * vee(rd.transpose() * rot - rot.transpose() * rd);
        let omega = v3(m.body_rates);
        let moment = -v3(g.kr) * e_r - v3(g.komega) * omega + omega.cross(self.inertia * omega);

        let wrench = [thrust, moment.x / self.l, moment.y / self.l, moment.z];
        let sp = euler_zyx(DQuat::from_mat3(&rd));
        // Report the continuous yaw set-point the reference asks for; φd, θd from R_d.
        ControlOutput {
            command: self.output.command(wrench),
            setpoint: [sp[0], sp[1], r.yaw[0]],
            wrench,
        }
    }

    fn boxed_clone(&self) -> Box<dyn Controller> {
        Box::new(self.clone())
    }
}
