//! Gain sets of the sliding-mode family: the paper's Table 2, JSON files, flat vectors.
//!
//! One format for everything that produces or consumes SMC gains (the `paper` presets, the PSO
//! tuner, the Python front end):
//!
//! ```json
//! { "name": "MSMC", "law": "modified_exponential",
//!   "lambda": [153.14592, 132.69362, 171.37256, 3.04928, 2.79202, 6.81947],
//!   "k": [7.94719, 0.08776, 6.9615, 18.15754, 48.46309, 35.56046],
//!   "r": [1.48729, 4.17532, 0.27411, 1.5718, 1e-05, 1.40125],
//!   "mu": 0.1, "epsilon": null, "boundary": "eps" }
//! ```
//! Arrays are per channel in the order `[φ, θ, ψ, x, y, z]`; `epsilon: null` takes the
//! scenario's ε (0.1 hovering, 0.2 on trajectories, as the paper sets it).

use quadsmc_env::VehicleKind;
use serde::{Deserialize, Serialize};
use std::path::Path;

use super::model::CHANNELS;
use super::reaching::{Law, LawKind, SmoothSignBoundary};
use super::surface::SlidingSurface;
use crate::error::{non_negative, positive, ControlError};

/// Default S-SMC boundary layer μ. **Choice** (docs/PAPER.md §3): the paper gives no value; 0.1 is
/// small next to the surfaces' initial values
/// (|S| = λ|e| ≈ 2–1000 in the hover steps), so the law is a saturation, not a linear gain, in
/// the reaching phase.
pub const DEFAULT_MU: f64 = 0.1;

/// Per-channel gains of one sliding-mode controller and the form of its reaching law.
///
/// ```
/// use quadsmc_controllers::{LawKind, SmcGains};
/// let msmc = SmcGains::paper(LawKind::ModifiedExponential);
/// let v = msmc.to_vector(); // [λ1..λ6, k1..k6, R1..R6]
/// assert_eq!(v.len(), 18);
/// let back = msmc.with_vector(&v).unwrap();
/// assert_eq!(back, msmc);
/// assert!(msmc.with_vector(&v[..12]).is_err());
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SmcGains {
    /// Display name ("SMC", "S-SMC", "SSF-SMC", "MSMC" for the paper's).
    pub name: String,
    /// The reaching law.
    pub law: LawKind,
    /// Sliding-surface slopes λ > 0 per channel, 1/s.
    pub lambda: [f64; 6],
    /// Reaching gains k ≥ 0 per channel, rad/s² (attitude) and m/s² (position).
    pub k: [f64; 6],
    /// Gaussian-kernel constants R ≥ 0 (modified exponential law only; zeros otherwise).
    #[serde(default)]
    pub r: [f64; 6],
    /// Boundary layer μ of the saturation law.
    #[serde(default = "default_mu")]
    pub mu: f64,
    /// ε of the smooth signum, in (0, 1); `None` takes the scenario's.
    #[serde(default)]
    pub epsilon: Option<f64>,
    /// How δ² follows from ε.
    #[serde(default)]
    pub boundary: SmoothSignBoundary,
}

fn default_mu() -> f64 {
    DEFAULT_MU
}

/// Table 2 of the paper: (λ, k, R) per law, channels `[φ, θ, ψ, x, y, z]`.
const TABLE2: [([f64; 6], [f64; 6], [f64; 6]); 4] = [
    (
        [67.03035, 82.44825, 49.26941, 2.13331, 3.91519, 4.99033],
        [3.75243, 0.00001, 3.74008, 0.00001, 0.00001, 0.53839],
        [0.0; 6],
    ),
    (
        [212.80940, 175.80519, 73.23008, 3.69706, 4.26076, 6.17652],
        [30.00001, 2.89651, 0.81539, 6.00547, 2.48297, 1.26397],
        [0.0; 6],
    ),
    (
        [124.86942, 173.86590, 185.83627, 3.40799, 4.22160, 5.69886],
        [7.99816, 1.27273, 1.41473, 2.89196, 3.97825, 2.36012],
        [0.0; 6],
    ),
    (
        [153.14592, 132.69362, 171.37256, 3.04928, 2.79202, 6.81947],
        [7.94719, 0.08776, 6.96150, 18.15754, 48.46309, 35.56046],
        [1.48729, 4.17532, 0.27411, 1.57180, 0.00001, 1.40125],
    ),
];

/// The `rotors` presets, in the order of [`LawKind::ALL`]: gains tuned by the project's own
/// cold-start tuner for the Table 1 vehicle on clamped rotors (`ω ∈ [0, 400]` rad/s, no lag),
/// over the eight paper scenarios at once, flown with [`crate::CascadeOptions::rotor`]
/// (docs/TUNING.md, "Rotor presets": the command that produced them and how they differ from
/// Table 2).
const ROTORS: [&str; 4] = [
    include_str!("../../presets/rotors/smc.json"),
    include_str!("../../presets/rotors/s-smc.json"),
    include_str!("../../presets/rotors/ssf-smc.json"),
    include_str!("../../presets/rotors/msmc.json"),
];

/// The `rotors` presets of the other vehicles, tuned the same way for each
/// (docs/VEHICLES.md, "Controllers"), in the order of [`LawKind::ALL`].
const VEHICLE_ROTORS: [(VehicleKind, [&str; 4]); 2] = [
    (
        VehicleKind::Crazyflie,
        [
            include_str!("../../presets/rotors/crazyflie/smc.json"),
            include_str!("../../presets/rotors/crazyflie/s-smc.json"),
            include_str!("../../presets/rotors/crazyflie/ssf-smc.json"),
            include_str!("../../presets/rotors/crazyflie/msmc.json"),
        ],
    ),
    (
        VehicleKind::Iris,
        [
            include_str!("../../presets/rotors/iris/smc.json"),
            include_str!("../../presets/rotors/iris/s-smc.json"),
            include_str!("../../presets/rotors/iris/ssf-smc.json"),
            include_str!("../../presets/rotors/iris/msmc.json"),
        ],
    ),
];

impl SmcGains {
    /// Names of the gain sets [`SmcGains::preset`] takes.
    pub const SETS: [&'static str; 2] = ["paper", "rotors"];

    /// The gains `law` has in the named set: `paper` (Table 2, for the ideal wrench) or `rotors`
    /// (tuned for clamped rotors, [`SmcGains::rotors`]).
    pub fn preset(set: &str, law: LawKind) -> Result<Self, ControlError> {
        match set {
            "paper" => Ok(Self::paper(law)),
            "rotors" => Ok(Self::rotors(law)),
            _ => Err(ControlError::unknown("gain set", set, &Self::SETS)),
        }
    }

    /// Gains for `law` tuned for the default vehicle on clamped rotors over the eight paper
    /// scenarios; fly them with [`crate::CascadeOptions::rotor`] (as
    /// [`crate::ControllerSpec::rotors`] does).
    ///
    /// ```
    /// use quadsmc_controllers::{LawKind, SmcGains};
    /// let g = SmcGains::rotors(LawKind::ModifiedExponential);
    /// assert_eq!(g.law, LawKind::ModifiedExponential);
    /// assert_ne!(g.lambda, SmcGains::paper(g.law).lambda);
    /// ```
    pub fn rotors(law: LawKind) -> Self {
        // Shipped data, parsed and flown by the tests (tests/rotor_presets.rs).
        Self::from_json(ROTORS[law as usize]).expect("the shipped rotor presets parse")
    }

    /// The vehicles with shipped `rotors` gains ([`SmcGains::rotors_for`]).
    pub fn rotor_vehicles() -> Vec<VehicleKind> {
        std::iter::once(VehicleKind::Paper)
            .chain(VEHICLE_ROTORS.iter().map(|(v, _)| *v))
            .collect()
    }

    /// The `rotors` gains of `law` for `vehicle`: tuned by the project's tuner on that vehicle's
    /// rotors (its limits and lag) over the eight paper scenarios (docs/VEHICLES.md has the
    /// commands). A custom vehicle has none: tune its gains.
    pub fn rotors_for(vehicle: VehicleKind, law: LawKind) -> Result<Self, ControlError> {
        if vehicle == VehicleKind::Paper {
            return Ok(Self::rotors(law));
        }
        let files = VEHICLE_ROTORS
            .iter()
            .find(|(v, _)| *v == vehicle)
            .map(|(_, f)| f)
            .ok_or_else(|| {
                ControlError::invalid(
                    "gains",
                    format!(
                        "no `rotors` gains ship for the {} vehicle (they do for: {}); tune them \
                         (`quadsmc tune --vehicle ... --actuator rotor_speeds`) and pass the file",
                        vehicle.name(),
                        Self::rotor_vehicles()
                            .iter()
                            .map(|v| v.name())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })?;
        Ok(Self::from_json(files[law as usize]).expect("the shipped rotor presets parse"))
    }

    /// The paper's PSO-tuned gains (Table 2) for `law`, μ = [`DEFAULT_MU`], ε from the scenario,
    /// `δ² = ε`.
    pub fn paper(law: LawKind) -> Self {
        let (lambda, k, r) = TABLE2[law as usize];
        Self {
            name: law.controller_name().to_string(),
            law,
            lambda,
            k,
            r,
            mu: DEFAULT_MU,
            epsilon: None,
            boundary: SmoothSignBoundary::Eps,
        }
    }

    /// The four paper controllers, in the order SMC, S-SMC, SSF-SMC, MSMC.
    pub fn paper_all() -> [Self; 4] {
        LawKind::ALL.map(Self::paper)
    }

    /// A paper preset by controller or law name (`"msmc"`, `"SSF-SMC"`, `"sign"`, ...).
    pub fn paper_by_name(name: &str) -> Result<Self, ControlError> {
        Ok(Self::paper(name.parse()?))
    }

    /// Length of the flat parameter vector: 12 (λ, k) or 18 (λ, k, R for MSMC).
    pub fn dims(law: LawKind) -> usize {
        6 * law.params_per_channel()
    }

    /// The tuned parameters as a flat vector `[λ1..λ6, k1..k6]` (then `R1..R6` for MSMC): the
    /// paper's ordering of the PSO search space (Section 5.2).
    pub fn to_vector(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(Self::dims(self.law));
        v.extend_from_slice(&self.lambda);
        v.extend_from_slice(&self.k);
        if self.law == LawKind::ModifiedExponential {
            v.extend_from_slice(&self.r);
        }
        v
    }

    /// These gains with the tuned parameters replaced by `v` (layout of [`SmcGains::to_vector`]);
    /// law, μ, ε and boundary are kept. Validated.
    pub fn with_vector(&self, v: &[f64]) -> Result<Self, ControlError> {
        let n = Self::dims(self.law);
        if v.len() != n {
            return Err(ControlError::Length {
                what: format!("a {} parameter vector", self.law.name()),
                expected: n,
                got: v.len(),
            });
        }
        let mut g = self.clone();
        g.lambda.copy_from_slice(&v[0..6]);
        g.k.copy_from_slice(&v[6..12]);
        if self.law == LawKind::ModifiedExponential {
            g.r.copy_from_slice(&v[12..18]);
        }
        g.validate()?;
        Ok(g)
    }

    /// Gains of `law` from a flat vector, with the paper's μ, ε and boundary defaults.
    pub fn from_vector(law: LawKind, v: &[f64]) -> Result<Self, ControlError> {
        Self::paper(law).with_vector(v)
    }

    /// Names of the entries of [`SmcGains::to_vector`] (`lambda_phi`, ..., `r_z`).
    pub fn vector_names(law: LawKind) -> Vec<String> {
        let mut names = Vec::new();
        let groups: &[&str] = if law == LawKind::ModifiedExponential {
            &["lambda", "k", "r"]
        } else {
            &["lambda", "k"]
        };
        for g in groups {
            for c in CHANNELS {
                names.push(format!("{g}_{c}"));
            }
        }
        names
    }

    /// Rejects λ ≤ 0, k < 0, R < 0, μ ≤ 0, ε ∉ (0, 1) and non-finite values; the error names the
    /// field and channel.
    pub fn validate(&self) -> Result<(), ControlError> {
        for (i, c) in CHANNELS.iter().enumerate() {
            positive(&format!("lambda[{c}]"), self.lambda[i])?;
            non_negative(&format!("k[{c}]"), self.k[i])?;
            non_negative(&format!("r[{c}]"), self.r[i])?;
        }
        positive("mu", self.mu)?;
        if let Some(eps) = self.epsilon {
            check_epsilon(eps)?;
        }
        Ok(())
    }

    /// ε for a flight whose scenario sets `scenario_epsilon`.
    pub fn epsilon_or(&self, scenario_epsilon: f64) -> f64 {
        self.epsilon.unwrap_or(scenario_epsilon)
    }

    /// The sliding surface and reaching law of each channel for smoothing constant `epsilon`.
    pub fn channels(&self, epsilon: f64) -> Result<[(SlidingSurface, Law); 6], ControlError> {
        self.validate()?;
        if self.law.is_smooth() {
            check_epsilon(epsilon)?;
        }
        let delta_sq = self.boundary.delta_sq(epsilon);
        let mut out = [(SlidingSurface { lambda: 1.0 }, Law::sign(0.0)?); 6];
        for (i, slot) in out.iter_mut().enumerate() {
            let k = self.k[i];
            let law = match self.law {
                LawKind::Sign => Law::sign(k)?,
                LawKind::Saturation => Law::saturation(k, self.mu)?,
                LawKind::SmoothSign => Law::smooth_sign(k, delta_sq)?,
                LawKind::ModifiedExponential => Law::modified_exponential(k, self.r[i], delta_sq)?,
            };
            *slot = (SlidingSurface::new(self.lambda[i])?, law);
        }
        Ok(out)
    }

    /// Parses and validates gains from JSON.
    pub fn from_json(text: &str) -> Result<Self, ControlError> {
        let g: Self = serde_json::from_str(text).map_err(|e| ControlError::File {
            path: "<json>".into(),
            reason: e.to_string(),
        })?;
        g.validate()?;
        Ok(g)
    }

    /// The gains as pretty JSON (what [`SmcGains::load`] reads).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("gains serialise")
    }

    /// Reads a gains file, or a paper preset when `name_or_path` is a controller name.
    pub fn load(name_or_path: &str) -> Result<Self, ControlError> {
        if !name_or_path.ends_with(".json") {
            return Self::paper_by_name(name_or_path);
        }
        let text =
            quadsmc_env::file::read_text(std::path::Path::new(name_or_path)).map_err(|reason| {
                ControlError::File {
                    path: name_or_path.into(),
                    reason,
                }
            })?;
        Self::from_json(&text).map_err(|e| match e {
            ControlError::File { reason, .. } => ControlError::File {
                path: name_or_path.into(),
                reason,
            },
            other => other,
        })
    }

    /// Writes the gains as pretty JSON (creating parent directories).
    pub fn save(&self, path: &Path) -> Result<(), ControlError> {
        let io = |e: std::io::Error| ControlError::File {
            path: path.display().to_string(),
            reason: e.to_string(),
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        std::fs::write(path, self.to_json()).map_err(io)
    }
}

fn check_epsilon(eps: f64) -> Result<(), ControlError> {
    positive("epsilon", eps)?;
    if eps >= 1.0 {
        return Err(ControlError::invalid(
            "epsilon",
            format!("must be < 1, got {eps}"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_round_trip() {
        for g in SmcGains::paper_all() {
            let back = SmcGains::from_json(&g.to_json()).unwrap();
            assert_eq!(back, g);
        }
    }

    #[test]
    fn bad_gains_are_named() {
        let mut g = SmcGains::paper(LawKind::Sign);
        g.lambda[4] = -1.0;
        let e = g.validate().unwrap_err().to_string();
        assert!(e.contains("lambda[y]"), "{e}");
        g.lambda[4] = 1.0;
        g.k[0] = f64::NAN;
        let e = g.validate().unwrap_err().to_string();
        assert!(e.contains("k[phi]") && e.contains("finite"), "{e}");
        let e = SmcGains::paper_by_name("pid").unwrap_err().to_string();
        assert!(e.contains("pid"), "{e}");
        let e = SmcGains::from_json(
            r#"{"name":"x","law":"tanh","lambda":[1,1,1,1,1,1],"k":[0,0,0,0,0,0]}"#,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("tanh"), "{e}");
        let e = SmcGains::paper(LawKind::SmoothSign)
            .channels(1.5)
            .unwrap_err()
            .to_string();
        assert!(e.contains("epsilon"), "{e}");
    }

    #[test]
    fn json_accepts_controller_names_and_defaults() {
        let g = SmcGains::from_json(
            r#"{"name":"x","law":"msmc","lambda":[1,1,1,1,1,1],"k":[0,0,0,0,0,0]}"#,
        )
        .unwrap();
        assert_eq!(g.law, LawKind::ModifiedExponential);
        assert_eq!(g.mu, DEFAULT_MU);
        assert_eq!(g.boundary, SmoothSignBoundary::Eps);
        assert_eq!(SmcGains::vector_names(g.law).len(), 18);
    }
}
