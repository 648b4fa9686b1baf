//! Which gains the swarm searches and which stay fixed.

use serde::{Deserialize, Serialize};

use super::TuningError;
use crate::error::ControlError;
use crate::sliding_mode::presets::SmcGains;
use crate::sliding_mode::reaching::LawKind;

/// The search space of a tuning run: a base gain set and the entries of its flat vector
/// ([`SmcGains::to_vector`]: `[λ1..λ6, k1..k6]`, then `R1..R6` for MSMC, channels
/// `[φ, θ, ψ, x, y, z]`) that the swarm searches. The other entries, and μ, ε and the smooth
/// signum's boundary form, keep the base's values.
///
/// Entries are named as in [`SmcGains::vector_names`] (`lambda_phi`, `k_z`, `r_y`, ...);
/// a group name (`lambda`, `k`, `r`) stands for its six entries.
///
/// ```
/// use quadsmc_controllers::tuning::GainSpace;
/// use quadsmc_controllers::LawKind;
/// let space = GainSpace::paper(LawKind::ModifiedExponential);
/// assert_eq!(space.dims(), 18);
/// // Keep the paper's R, tune λ and k only:
/// let space = space.fix_at_base("r").unwrap();
/// assert_eq!(space.dims(), 12);
/// assert!(GainSpace::paper(LawKind::Sign).fix("mu", 1.0).is_err());
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "GainSpaceFields")]
pub struct GainSpace {
    /// Where the fixed entries (and law, μ, ε, boundary) come from.
    pub base: SmcGains,
    /// Indices of the searched entries in the flat vector, ascending.
    tuned: Vec<usize>,
}

/// A [`GainSpace`] as it reads from JSON, before its indices are checked: an index past the
/// law's vector (or a repeated one) from a front end must be an error, not a panic later.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GainSpaceFields {
    base: SmcGains,
    tuned: Vec<usize>,
}

impl TryFrom<GainSpaceFields> for GainSpace {
    type Error = TuningError;
    fn try_from(f: GainSpaceFields) -> Result<Self, TuningError> {
        let n = SmcGains::dims(f.base.law);
        if let Some(&i) = f.tuned.iter().find(|&&i| i >= n) {
            return Err(TuningError::invalid(
                "space.tuned",
                format!(
                    "index {i} is out of range: {} has {n} gains",
                    f.base.law.controller_name()
                ),
            ));
        }
        if f.tuned.windows(2).any(|w| w[0] >= w[1]) {
            return Err(TuningError::invalid(
                "space.tuned",
                format!("indices must be strictly ascending, got {:?}", f.tuned),
            ));
        }
        Ok(Self {
            base: f.base,
            tuned: f.tuned,
        })
    }
}

impl GainSpace {
    /// Every entry of `base`'s vector searched: 12 dimensions (λ, k), 18 for MSMC (λ, k, R).
    pub fn all(base: SmcGains) -> Self {
        let n = SmcGains::dims(base.law);
        Self {
            base,
            tuned: (0..n).collect(),
        }
    }

    /// The paper's search space for `law`: every λ and k (and R), the paper's μ, ε and
    /// boundary (from [`SmcGains::paper`]).
    pub fn paper(law: LawKind) -> Self {
        Self::all(SmcGains::paper(law))
    }

    /// The reaching law of the gains searched.
    pub fn law(&self) -> LawKind {
        self.base.law
    }

    /// Number of searched entries (the PSO's dimensions).
    pub fn dims(&self) -> usize {
        self.tuned.len()
    }

    /// Names of the searched entries, in the PSO's dimension order.
    pub fn names(&self) -> Vec<String> {
        let all = SmcGains::vector_names(self.law());
        self.tuned.iter().map(|&i| all[i].clone()).collect()
    }

    /// Indices in the flat vector of an entry or group name.
    fn resolve(&self, name: &str) -> Result<Vec<usize>, TuningError> {
        let all = SmcGains::vector_names(self.law());
        let n = name.trim().to_ascii_lowercase();
        let hits: Vec<usize> = all
            .iter()
            .enumerate()
            .filter(|(_, full)| **full == n || full.split('_').next() == Some(n.as_str()))
            .map(|(i, _)| i)
            .collect();
        if hits.is_empty() {
            return Err(TuningError::invalid(
                "gain",
                format!(
                    "unknown `{name}` for {} (expected lambda, k{}, or one of: {})",
                    self.law().controller_name(),
                    if self.law() == LawKind::ModifiedExponential {
                        ", r"
                    } else {
                        ""
                    },
                    all.join(", ")
                ),
            ));
        }
        Ok(hits)
    }

    /// The entry (or group) `name` fixed at `value` and no longer searched.
    pub fn fix(mut self, name: &str, value: f64) -> Result<Self, TuningError> {
        let idx = self.resolve(name)?;
        let mut v = self.base.to_vector();
        for &i in &idx {
            v[i] = value;
        }
        self.base = self
            .base
            .with_vector(&v)
            .map_err(|e| fixed_error(name, e))?;
        self.tuned.retain(|i| !idx.contains(i));
        Ok(self)
    }

    /// The entry (or group) `name` fixed at the base's value.
    pub fn fix_at_base(mut self, name: &str) -> Result<Self, TuningError> {
        let idx = self.resolve(name)?;
        self.tuned.retain(|i| !idx.contains(i));
        Ok(self)
    }

    /// Only the named entries (or groups) searched; every other entry fixed at the base's value.
    pub fn tune_only(mut self, names: &[&str]) -> Result<Self, TuningError> {
        let mut keep = Vec::new();
        for name in names {
            keep.extend(self.resolve(name)?);
        }
        self.tuned.retain(|i| keep.contains(i));
        Ok(self)
    }

    /// Position of the PSO dimension for an entry name (to set its bounds).
    pub fn dimension(&self, name: &str) -> Result<usize, TuningError> {
        if self.resolve(name)?.len() != 1 {
            return Err(TuningError::invalid(
                "gain",
                format!("`{name}` is a group, not one entry"),
            ));
        }
        Ok(self.dimensions(name)?[0])
    }

    /// Positions of the PSO dimensions of an entry or group name (its searched entries).
    pub fn dimensions(&self, name: &str) -> Result<Vec<usize>, TuningError> {
        let dims: Vec<usize> = self
            .resolve(name)?
            .iter()
            .filter_map(|i| self.tuned.iter().position(|t| t == i))
            .collect();
        if dims.is_empty() {
            return Err(TuningError::invalid(
                "gain",
                format!("`{name}` is fixed, not searched"),
            ));
        }
        Ok(dims)
    }

    /// The gain set at PSO position `x` (one value per searched entry), validated by
    /// [`SmcGains::with_vector`].
    pub fn gains(&self, x: &[f64]) -> Result<SmcGains, TuningError> {
        if x.len() != self.dims() {
            return Err(TuningError::invalid(
                "position",
                format!(
                    "has {} values, the gain space searches {}",
                    x.len(),
                    self.dims()
                ),
            ));
        }
        let mut v = self.base.to_vector();
        for (&i, &value) in self.tuned.iter().zip(x) {
            v[i] = value;
        }
        Ok(self.base.with_vector(&v)?)
    }

    /// The PSO position of a gain set of the same law (its searched entries), e.g. the paper's
    /// Table 2 as a warm start.
    pub fn position(&self, gains: &SmcGains) -> Result<Vec<f64>, TuningError> {
        if gains.law != self.law() {
            return Err(TuningError::invalid(
                "gains.law",
                format!(
                    "is {}, the gain space is {}",
                    gains.law.name(),
                    self.law().name()
                ),
            ));
        }
        let v = gains.to_vector();
        Ok(self.tuned.iter().map(|&i| v[i]).collect())
    }
}

fn fixed_error(name: &str, e: ControlError) -> TuningError {
    TuningError::invalid(format!("fixed gain `{name}`"), e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dims_and_names() {
        for law in LawKind::ALL {
            let s = GainSpace::paper(law);
            assert_eq!(s.dims(), SmcGains::dims(law));
            assert_eq!(s.names(), SmcGains::vector_names(law));
            // The paper's gains are their own position.
            let x = s.position(&SmcGains::paper(law)).unwrap();
            assert_eq!(s.gains(&x).unwrap(), SmcGains::paper(law));
        }
    }

    #[test]
    fn fixing_and_selecting() {
        let s = GainSpace::paper(LawKind::ModifiedExponential)
            .fix("r_y", 0.5)
            .unwrap();
        assert_eq!(s.dims(), 17);
        assert!(!s.names().contains(&"r_y".to_string()));
        let g = s.gains(&[1.0; 17]).unwrap();
        assert_eq!(g.r[4], 0.5);
        assert_eq!(g.lambda, [1.0; 6]);

        let s = GainSpace::paper(LawKind::Sign)
            .tune_only(&["lambda_z", "k_z"])
            .unwrap();
        assert_eq!(s.names(), vec!["lambda_z", "k_z"]);
        assert_eq!(s.dimension("k_z").unwrap(), 1);
        let g = s.gains(&[3.0, 0.2]).unwrap();
        let paper = SmcGains::paper(LawKind::Sign);
        assert_eq!(g.lambda[..5], paper.lambda[..5]);
        assert_eq!((g.lambda[5], g.k[5]), (3.0, 0.2));
        assert!(s
            .dimension("k_x")
            .unwrap_err()
            .to_string()
            .contains("fixed"));
        assert!(s.dimension("k").unwrap_err().to_string().contains("group"));
        assert_eq!(s.dimensions("lambda").unwrap(), vec![0]);
        let all = GainSpace::paper(LawKind::ModifiedExponential);
        assert_eq!(all.dimensions("r").unwrap(), (12..18).collect::<Vec<_>>());
    }

    #[test]
    fn bad_names_and_values_are_errors() {
        let s = GainSpace::paper(LawKind::Sign);
        let e = s.clone().fix("r", 1.0).unwrap_err().to_string();
        assert!(e.contains("`r`") && e.contains("lambda_phi"), "{e}");
        let e = s.clone().fix("lambda_x", -1.0).unwrap_err().to_string();
        assert!(e.contains("lambda_x") && e.contains("lambda[x]"), "{e}");
        let e = s.gains(&[1.0; 3]).unwrap_err().to_string();
        assert!(e.contains("position") && e.contains("12"), "{e}");
        // λ = 0, the box's edge, is not a sliding surface.
        let e = s.gains(&[0.0; 12]).unwrap_err().to_string();
        assert!(e.contains("lambda[phi]"), "{e}");
        let e = s
            .position(&SmcGains::paper(LawKind::ModifiedExponential))
            .unwrap_err();
        assert!(e.to_string().contains("gains.law"));
    }

    #[test]
    fn json_indices_are_checked() {
        let s = GainSpace::paper(LawKind::Sign).tune_only(&["k"]).unwrap();
        let text = serde_json::to_string(&s).unwrap();
        assert_eq!(serde_json::from_str::<GainSpace>(&text).unwrap(), s);
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        for (tuned, why) in [
            (serde_json::json!([0, 12]), "out of range"),
            (serde_json::json!([3, 3]), "ascending"),
        ] {
            v["tuned"] = tuned;
            let e = serde_json::from_value::<GainSpace>(v.clone())
                .unwrap_err()
                .to_string();
            assert!(e.contains("space.tuned") && e.contains(why), "{e}");
        }
        v["tuned"] = serde_json::json!([6, 7]);
        assert!(serde_json::from_value::<GainSpace>(v.clone()).is_ok());
        v["extra"] = serde_json::json!(1);
        let e = serde_json::from_value::<GainSpace>(v)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field"), "{e}");
    }
}
