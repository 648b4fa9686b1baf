//! Sliding-mode control: the paper's controller family (SMC, S-SMC, SSF-SMC, MSMC).
//!
//! Each of the six channels `[φ, θ, ψ, x, y, z]` drives its tracking error `e` onto a sliding
//! surface `S = e' + λe` ([`surface`]) and holds it there with a reaching law `S' = −λS − σ(S)`
//! ([`reaching`]: the four switching terms `σ` that name the four controllers). Solving that for
//! the control input through the control-oriented model `X'' = f(X) + g(X)·U` ([`model`],
//! eqs 18–23) gives the one control law of [`smc`], written once for every law. [`presets`]
//! holds the gains (the paper's Table 2, the shipped `rotors` gains, JSON); [`attitude_loop`] is
//! the MSMC's attitude channels alone, the inner loop the environment's `attitude` action mode
//! flies.

pub mod attitude_loop;
pub mod model;
pub mod presets;
pub mod reaching;
pub mod smc;
pub mod surface;

pub use attitude_loop::{MsmcAttitudeLoop, TORQUE_LIMIT_FRACTION};
pub use model::{ControlModel, CHANNELS};
pub use presets::SmcGains;
pub use reaching::{
    Law, LawKind, ModifiedExponentialLaw, ReachingLaw, SaturationLaw, SignLaw, SmoothSignBoundary,
    SmoothSignLaw,
};
pub use smc::{SlidingModeController, SmcBuilder, SmcChannel, SmcDiagnostics};
pub use surface::SlidingSurface;
