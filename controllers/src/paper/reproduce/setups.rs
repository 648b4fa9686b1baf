//! The set-ups of the reproduction's sections: the cascade, stops, smooth-signum boundary and
//! actuation each section flies with, and the three candidates of the main section in order of
//! faithfulness to the paper (see the [module docs](super)).

use super::options::Actuation;
use crate::cascade::setpoints::{CascadeOptions, Eq27Yaw, ThrustMode};
use crate::flight::stop::StopConditions;
use crate::sliding_mode::reaching::SmoothSignBoundary;

/// Candidate set-ups of the main section, most faithful first.
pub const CANDIDATES: [&str; 3] = ["literal", "tilt_limit", "tilt_compensated"];

/// A set-up of the flights of one section.
#[derive(Clone, Debug)]
pub(super) struct Setup {
    pub(super) name: &'static str,
    pub(super) description: String,
    /// `None`: the paper's simplified model instead of the simulator.
    pub(super) simulator: bool,
    pub(super) cascade: CascadeOptions,
    pub(super) stop: StopConditions,
    pub(super) boundary: Option<SmoothSignBoundary>,
    /// Actuation other than the options' (the `ideal` comparison of a `rotors` run).
    pub(super) actuation: Option<Actuation>,
}

fn divergence_stops() -> StopConditions {
    StopConditions {
        max_impact_speed: None,
        ..StopConditions::divergence()
    }
}

pub(super) fn candidate(name: &str, tilt_limit: f64) -> Setup {
    let (name, description, cascade) = match name {
        "literal" => (
            "literal",
            "The paper's cascade as printed (eqs 26-27: U1 = Uz, no clamp on the attitude \
             set-points, zero set-point rates), stopped when the tilt passes 90 deg or an error \
             passes pi rad (psi: 4 pi) or 10 m."
                .to_string(),
            CascadeOptions::paper(),
        ),
        "tilt_limit" => (
            "tilt_limit",
            format!(
                "The paper's cascade with the roll and pitch set-points clamped to \
                 {tilt_limit} rad ({:.0} deg) (docs/PAPER.md §2's tilt limit); same stops.",
                tilt_limit.to_degrees()
            ),
            CascadeOptions {
                tilt_limit: Some(tilt_limit),
                ..CascadeOptions::paper()
            },
        ),
        _ => (
            "tilt_compensated",
            format!(
                "Set-points clamped to {tilt_limit} rad, thrust U1 = Uz/(cos phi cos theta), \
                 eq 27 rotated by the measured yaw; same stops."
            ),
            CascadeOptions {
                thrust: ThrustMode::TiltCompensated,
                tilt_limit: Some(tilt_limit),
                eq27_yaw: Eq27Yaw::Measured,
                ..CascadeOptions::paper()
            },
        ),
    };
    Setup {
        name,
        description,
        simulator: true,
        cascade,
        stop: divergence_stops(),
        boundary: None,
        actuation: None,
    }
}
