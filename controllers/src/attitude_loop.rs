//! The MSMC attitude channels as the environment's inner attitude loop.

use quadsmc_env::{AttitudeLoop, Measurement, QuadParams};

use crate::error::ControlError;
use crate::model::ControlModel;
use crate::presets::SmcGains;
use crate::reaching::LawKind;
use crate::smc::SmcChannel;

/// `[U2, U3, U4]` from attitude set-points `[φd, θd, ψd]` with the φ, θ, ψ channels of a
/// sliding-mode controller (set-point rates zero, as the trait specifies), for
/// `quadsmc_env::ActionMode::Attitude`.
///
/// ```
/// use quadsmc_controllers::MsmcAttitudeLoop;
/// use quadsmc_env::{AttitudeLoop, Measurement, QuadParams};
/// let mut l = MsmcAttitudeLoop::paper(&QuadParams::default());
/// let [u2, _, _] = l.torques([0.1, 0.0, 0.0], &Measurement::default(), 1e-3);
/// assert!(u2 > 0.0); // roll right: positive roll torque
/// ```
#[derive(Clone, Debug)]
pub struct MsmcAttitudeLoop {
    model: ControlModel,
    channels: [SmcChannel; 3],
    /// Optional symmetric bounds on `[U2, U3, U4]` (N, N, N·m).
    limits: Option<[f64; 3]>,
}

impl MsmcAttitudeLoop {
    /// MSMC's Table 2 attitude gains, ε = 0.1 (the hover value), `δ² = ε`, no torque limit.
    pub fn paper(params: &QuadParams) -> Self {
        Self::new(params, &SmcGains::paper(LawKind::ModifiedExponential), 0.1).expect("paper gains are valid")
    }

    /// The attitude channels of `gains` (any law) with smoothing constant `epsilon`.
    pub fn new(params: &QuadParams, gains: &SmcGains, epsilon: f64) -> Result<Self, ControlError> {
        params.validate()?;
        let all = gains.channels(gains.epsilon_or(epsilon))?;
        Ok(Self {
            model: ControlModel::new(params),
            channels: std::array::from_fn(|i| SmcChannel {
                surface: all[i].0,
                law: all[i].1,
            }),
            limits: None,
        })
    }

    /// Clamps the torques to `±limits` (e.g. what the rotors can deliver about hover: the
    /// paper's gains ask for far more than `b ω_max²` on a 0.1 rad error).
    pub fn with_limits(mut self, limits: [f64; 3]) -> Result<Self, ControlError> {
        for (i, l) in limits.iter().enumerate() {
            crate::error::positive(&format!("limits[{i}]"), *l)?;
        }
        self.limits = Some(limits);
        Ok(self)
    }
}

impl AttitudeLoop for MsmcAttitudeLoop {
    fn torques(&mut self, setpoint: [f64; 3], m: &Measurement, _dt: f64) -> [f64; 3] {
        let f = self.model.drift(m.output_rates());
        std::array::from_fn(|i| {
            let (u, _) = self.channels[i].control(m.euler[i] - setpoint[i], m.euler_rates[i], 0.0, f[i], self.model.b[i]);
            match self.limits {
                Some(l) => u.clamp(-l[i], l[i]),
                None => u,
            }
        })
    }

    fn reset(&mut self) {}

    fn boxed_clone(&self) -> Box<dyn AttitudeLoop> {
        Box::new(self.clone())
    }
}
