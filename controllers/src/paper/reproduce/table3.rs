//! The paper's reported numbers (Table 3) and the linear-theory yaw check (docs/PAPER.md,
//! "Sanity checks").

use serde::{Deserialize, Serialize};

use crate::flight::metrics::Channels;

/// A row of Table 3: hover ISE per channel and CF1, disturbed-circle MSE per channel and CF2.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table3Row {
    /// Hover ISE `[φ, θ, ψ, x, y, z]`, rad²·s (attitude) and m²·s (position).
    pub hover_ise: [f64; 6],
    /// Hover cost CF1 (eq 52).
    pub cf1: f64,
    /// Disturbed-circle MSE `[φ, θ, ψ, x, y, z]`, rad² (attitude) and m² (position).
    pub circle_mse: [f64; 6],
    /// Disturbed-circle cost CF2 (eq 53): the sum of the six MSEs.
    pub cf2: f64,
}

/// The paper's Table 3, controllers in the order SMC, S-SMC, SSF-SMC, MSMC.
pub const PAPER_TABLE3: [Table3Row; 4] = [
    Table3Row {
        hover_ise: [0.0208, 0.0273, 0.6287, 0.3388, 1.7165, 1.0957],
        cf1: 5.2544,
        circle_mse: [2.3744, 4.5995, 0.0437, 0.0041, 0.4863, 0.1941],
        cf2: 7.7022,
    },
    Table3Row {
        hover_ise: [0.0026, 0.0098, 0.4217, 0.3157, 1.5138, 0.8760],
        cf1: 4.1762,
        circle_mse: [1.2538, 0.7766, 0.0457, 1.2738e-4, 0.0911, 0.0016],
        cf2: 2.1689,
    },
    Table3Row {
        hover_ise: [0.0083, 0.0076, 0.1634, 0.2782, 1.2161, 0.9091],
        cf1: 3.4748,
        circle_mse: [0.0540, 0.0521, 0.0370, 2.0740e-4, 3.5796e-4, 1.9995e-4],
        cf2: 0.2128,
    },
    Table3Row {
        hover_ise: [0.0008, 0.0004, 0.0347, 0.2492, 1.0743, 0.8459],
        cf1: 2.9630,
        circle_mse: [0.0226, 0.0343, 0.0262, 1.3440e-4, 2.1168e-4, 3.9379e-6],
        cf2: 0.0835,
    },
];

/// The linear-theory yaw ISE of a 5 rad step: `5E²/(4λ)` (docs/PAPER.md, Sanity checks).
pub fn yaw_ise_theory(lambda: f64) -> f64 {
    5.0 * 25.0 / (4.0 * lambda)
}

/// Table 3 as it appears in `results.json` (`"paper"`): per controller key, the hover ISE
/// per channel with CF1 and the disturbed-circle MSE per channel with CF2.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PaperRow {
    /// Hover ISE per channel, rad²·s or m²·s.
    pub hover_ise: Channels,
    /// Hover cost CF1 (eq 52).
    pub cf1: f64,
    /// Disturbed-circle MSE per channel, rad² or m².
    pub circle_mse: Channels,
    /// Disturbed-circle cost CF2 (eq 53).
    pub cf2: f64,
}

impl From<Table3Row> for PaperRow {
    fn from(r: Table3Row) -> Self {
        Self {
            hover_ise: r.hover_ise.into(),
            cf1: r.cf1,
            circle_mse: r.circle_mse.into(),
            cf2: r.cf2,
        }
    }
}
