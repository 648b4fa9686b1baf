//! The sliding surface `S = e' + λ e` of one channel (eq 32).

use serde::{Deserialize, Serialize};

use crate::error::{positive, ControlError};

/// A first-order sliding surface: on `S = 0` the error decays as `e^(−λt)`, so `λ` (1/s) is the
/// bandwidth of the sliding motion.
///
/// ```
/// use quadsmc_controllers::SlidingSurface;
/// let s = SlidingSurface::new(2.0).unwrap();
/// assert_eq!(s.value(1.0, -2.0), 0.0); // e' = −λe: on the surface
/// assert!(SlidingSurface::new(-1.0).is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlidingSurface {
    /// λ > 0, 1/s.
    pub lambda: f64,
}

impl SlidingSurface {
    /// The surface of slope `lambda > 0`, 1/s.
    pub fn new(lambda: f64) -> Result<Self, ControlError> {
        positive("lambda", lambda)?;
        Ok(Self { lambda })
    }

    /// `S = e' + λ e`.
    #[inline]
    pub fn value(&self, e: f64, e_dot: f64) -> f64 {
        e_dot + self.lambda * e
    }

    /// `2λ e' + λ² e`: with `S' = e'' + λe'`, the control law that sets `e'' = −2λe' − λ²e − σ`
    /// gives `S' = −λS − σ(S)` (the exponential reaching law, eq 35).
    #[inline]
    pub fn linear_feedback(&self, e: f64, e_dot: f64) -> f64 {
        self.lambda * (2.0 * e_dot + self.lambda * e)
    }

    /// `V = S²/2`, the Lyapunov candidate of eq 38.
    #[inline]
    pub fn lyapunov(&self, e: f64, e_dot: f64) -> f64 {
        let s = self.value(e, e_dot);
        0.5 * s * s
    }
}
