//! The log-scaled box the cold-start methods search: a gain `g` in `[lo, hi]` searched as
//! `ln g` in `[ln max(lo, 10⁻⁵), ln max(hi, 10⁻⁵)]`, since good gains span six decades (Table 2:
//! 0.00001 to 171) and a uniform draw in `[0, 500]` almost never lands in the lower ones.

/// Smallest gain of the log-scaled box: Table 2's smallest entry (0.00001), which the paper's
/// swarm reached on the box's lower wall.
pub const LOG_FLOOR: f64 = 1e-5;

/// The log-scaled box: per dimension `[ln max(lo, 10⁻⁵), ln max(hi, 10⁻⁵)]`.
pub(super) struct LogBox {
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl LogBox {
    pub(super) fn new(bounds: &[[f64; 2]]) -> Self {
        let ln = |v: f64| v.max(LOG_FLOOR).ln();
        Self {
            lo: bounds.iter().map(|b| ln(b[0])).collect(),
            hi: bounds.iter().map(|b| ln(b[1])).collect(),
        }
    }

    pub(super) fn bounds(&self) -> Vec<[f64; 2]> {
        self.lo
            .iter()
            .zip(&self.hi)
            .map(|(l, h)| [*l, *h])
            .collect()
    }

    /// Gains from log coordinates.
    pub(super) fn gains_at_log(&self, y: &[f64]) -> Vec<f64> {
        y.iter().map(|v| v.exp()).collect()
    }

    /// The unit box's coordinates of `gains` (clamped into the box).
    pub(super) fn unit_at_gains(&self, gains: &[f64]) -> Vec<f64> {
        gains
            .iter()
            .enumerate()
            .map(|(d, g)| {
                let span = self.hi[d] - self.lo[d];
                if span > 0.0 {
                    ((g.max(LOG_FLOOR).ln() - self.lo[d]) / span).clamp(0.0, 1.0)
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// Gains from the unit box's coordinates.
    pub(super) fn gains_at_unit(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .enumerate()
            .map(|(d, v)| (self.lo[d] + v * (self.hi[d] - self.lo[d])).exp())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_box_maps_the_floor_and_the_top() {
        let b = LogBox::new(&[[0.0, 500.0]]);
        let g = b.gains_at_unit(&[0.0]);
        assert!((g[0] - LOG_FLOOR).abs() < 1e-18);
        assert!((b.gains_at_unit(&[1.0])[0] - 500.0).abs() < 1e-9);
    }
}
