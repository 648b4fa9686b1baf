//! Reaching laws: the switching term `σ(S)` of `S' = −λS − σ(S)` (Section 4 of the paper).
//!
//! | law | `σ(S)` | paper's controller |
//! |---|---|---|
//! | [`SignLaw`] | `k sign(S)` | SMC (classical exponential reaching law) |
//! | [`SaturationLaw`] | `k sat(S/μ)` | S-SMC |
//! | [`SmoothSignLaw`] | `k S / sqrt(S² + δ²)` | SSF-SMC |
//! | [`ModifiedExponentialLaw`] | `k e^(−R S²) S / sqrt(S² + δ²)` | MSMC (proposed) |
//!
//! Every `σ` is odd and has the sign of `S`, so `S σ(S) ≥ 0` and `V = S²/2` decreases while the
//! disturbance stays below what `λ|S| + |σ(S)|` can reject.

use serde::{Deserialize, Serialize};
use std::str::FromStr;

use crate::error::{non_negative, positive, ControlError};

/// The switching term of a reaching law.
pub trait ReachingLaw {
    /// `σ(S)`, in the units of the channel's acceleration (rad/s² or m/s²).
    fn switching(&self, s: f64) -> f64;
}

/// `σ = k sign(S)` (eq 35), `sign(0) = 0`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SignLaw {
    /// Reaching gain `k ≥ 0`, in the channel's acceleration unit (rad/s² or m/s²).
    pub k: f64,
}

impl ReachingLaw for SignLaw {
    #[inline]
    fn switching(&self, s: f64) -> f64 {
        if s > 0.0 {
            self.k
        } else if s < 0.0 {
            -self.k
        } else {
            0.0
        }
    }
}

/// `σ = k sat(S/μ)`, `sat(x) = clamp(x, −1, 1)` (eq 41): linear inside the boundary layer `|S| ≤ μ`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SaturationLaw {
    /// Reaching gain `k ≥ 0`, in the channel's acceleration unit (rad/s² or m/s²).
    pub k: f64,
    /// Boundary-layer half width μ > 0, in the units of `S`.
    pub mu: f64,
}

impl ReachingLaw for SaturationLaw {
    #[inline]
    fn switching(&self, s: f64) -> f64 {
        self.k * (s / self.mu).clamp(-1.0, 1.0)
    }
}

/// The paper's smooth signum `SSF(S) = S / sqrt(S² + δ²)` times `k` (eq 44); `δ → 0` gives the
/// sign law back.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SmoothSignLaw {
    /// Reaching gain `k ≥ 0`, in the channel's acceleration unit (rad/s² or m/s²).
    pub k: f64,
    /// δ² > 0 (see [`SmoothSignBoundary`] for how it follows from ε).
    pub delta_sq: f64,
}

impl ReachingLaw for SmoothSignLaw {
    #[inline]
    fn switching(&self, s: f64) -> f64 {
        // The literal `k S / sqrt(S² + δ²)`, in this order of operations (bit for bit what the
        // flights were), unless `S²` overflows: see [`smooth_sign`].
        let s2 = s * s;
        if s2.is_finite() {
            self.k * s / (s2 + self.delta_sq).sqrt()
        } else {
            self.k * s.signum()
        }
    }
}

/// The smooth signum `S / sqrt(S² + δ²)` (dimensionless, in (−1, 1)), finite for every finite or
/// infinite `S`.
///
/// **Choice**: written literally, `S²` overflows for `|S| > 1.3e154`, so the quotient becomes
/// `S/∞ = 0` (the law switches *off* far from the surface) and `S = ±∞` gives `∞/∞ = NaN`. Where
/// `S²` is not finite the exact value is `sign(S)` to the last bit (`δ²/S²` is below 1e-308), so
/// that is returned; everywhere else the literal formula is kept, so that flights are bit for
/// bit what they were. A NaN `S` stays NaN: a non-finite input must not be hidden.
#[inline]
pub fn smooth_sign(s: f64, delta_sq: f64) -> f64 {
    let s2 = s * s;
    if s2.is_finite() {
        s / (s2 + delta_sq).sqrt()
    } else {
        s.signum()
    }
}

/// The Gaussian kernel `e^(−R S²)` of the modified law (dimensionless, in [0, 1]).
///
/// **Choice**: `R = 0` is the kernel switched off (exactly 1, also for `S = ±∞`, where the literal
/// `e^(−0·∞)` is NaN); for `R > 0` and `S² = ∞` the kernel is 0, which `exp(−∞)` gives already.
#[inline]
pub fn gaussian_kernel(s: f64, r: f64) -> f64 {
    if r == 0.0 {
        1.0
    } else {
        (-r * (s * s)).exp()
    }
}

/// The modified exponential reaching law (eqs 45, 51): the smooth signum weighted by the
/// Gaussian kernel `e^(−R S²)`, `σ = k e^(−R S²) S / sqrt(S² + δ²)`.
///
/// **Choice** (docs/PAPER.md §3): the printed eqs 47 and 51 show `S²` in the numerator where the
/// reaching law (eq 45) and the stability argument need the odd `S`; the odd form is used (the
/// even one leaves a standing offset in x and y). The kernel's amplitude `A` is absorbed into `k`
/// and its `1/2` into the tuned `R` (eq 51).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModifiedExponentialLaw {
    /// Reaching gain `k ≥ 0`, in the channel's acceleration unit (rad/s² or m/s²).
    pub k: f64,
    /// Kernel constant `R ≥ 0`, in `1/S²`.
    pub r: f64,
    /// δ² > 0, in the units of `S²`.
    pub delta_sq: f64,
}

impl ReachingLaw for ModifiedExponentialLaw {
    #[inline]
    fn switching(&self, s: f64) -> f64 {
        // As the smooth signum: the literal order of operations, `sign(S)` once `S²` overflows
        // ([`smooth_sign`], [`gaussian_kernel`]).
        let s2 = s * s;
        let kernel = gaussian_kernel(s, self.r);
        if s2.is_finite() {
            self.k * kernel * s / (s2 + self.delta_sq).sqrt()
        } else {
            self.k * kernel * s.signum()
        }
    }
}

/// How the smooth signum's `δ²` follows from the paper's ε (docs/PAPER.md §3, a **choice**).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SmoothSignBoundary {
    /// `δ² = ε` (δ ≈ 0.32 at ε = 0.1): the reading that reproduces the paper's SSF-SMC results;
    /// the `paper` presets use it.
    #[default]
    Eps,
    /// `δ² = e^(−1/ε)` as printed (δ ≈ 0.0067 at ε = 0.1): practically a sign function.
    ExpInvEps,
}

quadsmc_env::named_enum!(SmoothSignBoundary: "smooth-signum boundary" => ControlError {
    Eps => "eps",
    ExpInvEps => "exp_inv_eps",
});

impl SmoothSignBoundary {
    /// δ² for a smoothing constant ε.
    pub fn delta_sq(&self, epsilon: f64) -> f64 {
        match self {
            SmoothSignBoundary::Eps => epsilon,
            SmoothSignBoundary::ExpInvEps => (-1.0 / epsilon).exp(),
        }
    }
}

/// Which of the four reaching laws, by name. Also accepts the paper's controller names
/// (`smc`, `s_smc`, `ssf_smc`, `msmc`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LawKind {
    /// `k sign(S)` (SMC).
    #[serde(alias = "smc")]
    Sign,
    /// `k sat(S/μ)` (S-SMC).
    #[serde(alias = "s_smc")]
    Saturation,
    /// The smooth signum (SSF-SMC).
    #[serde(alias = "ssf_smc")]
    SmoothSign,
    /// The modified exponential law (MSMC).
    #[serde(alias = "msmc")]
    ModifiedExponential,
}

quadsmc_env::named_enum!(LawKind {
    Sign => "sign",
    Saturation => "saturation",
    SmoothSign => "smooth_sign",
    ModifiedExponential => "modified_exponential",
});

impl LawKind {
    /// The four laws in the paper's order.
    pub const ALL: [LawKind; 4] = [
        LawKind::Sign,
        LawKind::Saturation,
        LawKind::SmoothSign,
        LawKind::ModifiedExponential,
    ];
    /// The paper's name of the controller built on this law.
    pub fn controller_name(&self) -> &'static str {
        ["SMC", "S-SMC", "SSF-SMC", "MSMC"][*self as usize]
    }

    /// Tuned parameters per channel: λ, k (and R for the modified exponential law).
    pub fn params_per_channel(&self) -> usize {
        if *self == LawKind::ModifiedExponential {
            3
        } else {
            2
        }
    }

    /// Whether the law uses ε (and a [`SmoothSignBoundary`]).
    pub fn is_smooth(&self) -> bool {
        matches!(self, LawKind::SmoothSign | LawKind::ModifiedExponential)
    }
}

impl FromStr for LawKind {
    type Err = ControlError;
    /// Case-insensitive; `-` and `_` are interchangeable.
    fn from_str(s: &str) -> Result<Self, ControlError> {
        let n = s.trim().to_ascii_lowercase().replace('-', "_");
        Ok(match n.as_str() {
            "sign" | "smc" => Self::Sign,
            "saturation" | "s_smc" | "ssmc" => Self::Saturation,
            "smooth_sign" | "ssf" | "ssf_smc" => Self::SmoothSign,
            "modified_exponential" | "msmc" => Self::ModifiedExponential,
            _ => {
                return Err(ControlError::unknown(
                    "reaching law",
                    s,
                    &[
                        "sign (smc)",
                        "saturation (s-smc)",
                        "smooth_sign (ssf-smc)",
                        "modified_exponential (msmc)",
                    ],
                ))
            }
        })
    }
}

/// One of the four laws with its parameters: what a channel of the controller holds.
///
/// ```
/// use quadsmc_controllers::{Law, ReachingLaw};
/// let law = Law::smooth_sign(2.0, 0.1).unwrap();
/// assert!((law.switching(1e3) - 2.0).abs() < 1e-6); // far from the surface: ≈ k sign(S)
/// assert!(law.switching(0.0) == 0.0);
/// assert!(Law::saturation(1.0, 0.0).is_err()); // μ must be > 0
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "law", rename_all = "snake_case")]
pub enum Law {
    /// SMC.
    Sign(SignLaw),
    /// S-SMC.
    Saturation(SaturationLaw),
    /// SSF-SMC.
    SmoothSign(SmoothSignLaw),
    /// MSMC.
    ModifiedExponential(ModifiedExponentialLaw),
}

impl Law {
    /// `k sign(S)`; `k ≥ 0`.
    pub fn sign(k: f64) -> Result<Self, ControlError> {
        non_negative("k", k)?;
        Ok(Law::Sign(SignLaw { k }))
    }

    /// `k sat(S/μ)`; `k ≥ 0`, `μ > 0`.
    pub fn saturation(k: f64, mu: f64) -> Result<Self, ControlError> {
        non_negative("k", k)?;
        positive("mu", mu)?;
        Ok(Law::Saturation(SaturationLaw { k, mu }))
    }

    /// `k S / sqrt(S² + δ²)`; `k ≥ 0`, `δ² > 0`.
    pub fn smooth_sign(k: f64, delta_sq: f64) -> Result<Self, ControlError> {
        non_negative("k", k)?;
        positive("delta_sq", delta_sq)?;
        Ok(Law::SmoothSign(SmoothSignLaw { k, delta_sq }))
    }

    /// `k e^(−R S²) S / sqrt(S² + δ²)`; `k, R ≥ 0`, `δ² > 0`.
    pub fn modified_exponential(k: f64, r: f64, delta_sq: f64) -> Result<Self, ControlError> {
        non_negative("k", k)?;
        non_negative("r", r)?;
        positive("delta_sq", delta_sq)?;
        Ok(Law::ModifiedExponential(ModifiedExponentialLaw {
            k,
            r,
            delta_sq,
        }))
    }

    /// Which of the four laws this is.
    pub fn kind(&self) -> LawKind {
        match self {
            Law::Sign(_) => LawKind::Sign,
            Law::Saturation(_) => LawKind::Saturation,
            Law::SmoothSign(_) => LawKind::SmoothSign,
            Law::ModifiedExponential(_) => LawKind::ModifiedExponential,
        }
    }

    /// The reaching gain `k`.
    pub fn k(&self) -> f64 {
        match self {
            Law::Sign(l) => l.k,
            Law::Saturation(l) => l.k,
            Law::SmoothSign(l) => l.k,
            Law::ModifiedExponential(l) => l.k,
        }
    }
}

impl ReachingLaw for Law {
    #[inline]
    fn switching(&self, s: f64) -> f64 {
        match self {
            Law::Sign(l) => l.switching(s),
            Law::Saturation(l) => l.switching(s),
            Law::SmoothSign(l) => l.switching(s),
            Law::ModifiedExponential(l) => l.switching(s),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_law_is_odd_and_has_the_sign_of_s() {
        let laws = [
            Law::sign(2.0).unwrap(),
            Law::saturation(2.0, 0.1).unwrap(),
            Law::smooth_sign(2.0, 0.1).unwrap(),
            Law::modified_exponential(2.0, 0.5, 0.1).unwrap(),
        ];
        for law in laws {
            for s in [1e-6, 0.05, 0.3, 1.0, 4.0] {
                let (p, n) = (law.switching(s), law.switching(-s));
                assert_eq!(p, -n, "{law:?}");
                assert!(p >= 0.0, "{law:?}");
            }
        }
    }

    #[test]
    fn saturation_is_linear_inside_the_layer() {
        let l = SaturationLaw { k: 3.0, mu: 0.1 };
        assert!((l.switching(0.05) - 1.5).abs() < 1e-12);
        assert_eq!(l.switching(0.5), 3.0);
    }

    #[test]
    fn names_parse() {
        for k in LawKind::ALL {
            assert_eq!(k.name().parse::<LawKind>().unwrap(), k);
            assert_eq!(k.controller_name().parse::<LawKind>().unwrap(), k);
        }
        let e = "sigmoid".parse::<LawKind>().unwrap_err().to_string();
        assert!(e.contains("sigmoid") && e.contains("msmc"), "{e}");
        let e = "exp".parse::<SmoothSignBoundary>().unwrap_err().to_string();
        assert!(e.contains("exp_inv_eps"), "{e}");
    }

    /// Far from the surface every law is its `k sign(S)` limit (the kernel's 0 for MSMC), for
    /// finite `S` whose square overflows and for `S = ±∞`; before the fix the smooth signum gave
    /// 0 at `|S| = 1e300` and NaN at `±∞`.
    #[test]
    fn laws_are_finite_and_right_for_huge_and_infinite_s() {
        let k = 2.0;
        let cases = [
            (Law::sign(k).unwrap(), k),
            (Law::saturation(k, 0.1).unwrap(), k),
            (Law::smooth_sign(k, 0.1).unwrap(), k),
            (Law::smooth_sign(k, (-10.0f64).exp()).unwrap(), k),
            (Law::modified_exponential(k, 0.5, 0.1).unwrap(), 0.0),
            // R = 0: no kernel, the smooth signum's limit.
            (Law::modified_exponential(k, 0.0, 0.1).unwrap(), k),
        ];
        for (law, limit) in cases {
            for s in [1e160, 1e300, f64::MAX, f64::INFINITY] {
                let (p, n) = (law.switching(s), law.switching(-s));
                assert!(p.is_finite() && n.is_finite(), "{law:?} at {s}: {p}, {n}");
                assert_eq!(p, limit, "{law:?} at {s}");
                assert_eq!(n, -limit, "{law:?} at -{s}");
            }
        }
        // Just below the overflow the literal formula is still used and already at its limit.
        let l = Law::smooth_sign(k, 0.1).unwrap();
        assert_eq!(l.switching(1e150), k);
        assert!(
            smooth_sign(f64::NAN, 0.1).is_nan(),
            "a NaN input is not hidden"
        );
        assert_eq!(gaussian_kernel(f64::INFINITY, 0.0), 1.0);
        assert_eq!(gaussian_kernel(f64::INFINITY, 1.0), 0.0);
    }

    #[test]
    fn boundary_forms() {
        assert_eq!(SmoothSignBoundary::Eps.delta_sq(0.1), 0.1);
        assert!((SmoothSignBoundary::ExpInvEps.delta_sq(0.1) - (-10.0f64).exp()).abs() < 1e-18);
    }
}
