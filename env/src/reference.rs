//! Reference trajectories: one closed-form [`Signal`] per tracked channel (x, y, z, ψ).

use serde::{Deserialize, Serialize};

use crate::error::{finite, positive, ConfigError};

/// A scalar reference with its first and second time derivatives in closed form.
///
/// In a file (JSON or TOML) a signal is a table with a `type`:
/// ```
/// use quadsmc_env::Signal;
/// let s: Signal = serde_json::from_str(r#"{"type": "sine", "offset": 1, "amplitude": 2, "period": 6.28}"#).unwrap();
/// let (v, _, _) = s.eval(0.0);
/// assert_eq!(v, 1.0);
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Signal {
    /// `value` for all t.
    Constant {
        /// The value (m or rad).
        value: f64,
    },
    /// `from` before `time`, `to` from `time` on (derivatives zero: the step's impulse is not
    /// fed forward).
    Step {
        /// Time of the step, s.
        #[serde(default)]
        time: f64,
        /// Value before it (m or rad).
        #[serde(default)]
        from: f64,
        /// Value from it on.
        to: f64,
    },
    /// `offset + amplitude sin(2π t / period + phase)`.
    Sine {
        /// Mean value (m or rad).
        #[serde(default)]
        offset: f64,
        /// Amplitude, in the value's unit.
        amplitude: f64,
        /// Period, s.
        period: f64,
        /// Phase, rad.
        #[serde(default)]
        phase: f64,
    },
    /// Linear between `points` `[t, value]` (times increasing), constant outside; the
    /// derivative at a corner is the slope of the segment that starts there.
    PiecewiseLinear {
        /// `[t, value]` pairs, t in s, increasing.
        points: Vec<[f64; 2]>,
    },
}

impl Signal {
    /// `(value, first derivative, second derivative)` at time `t`.
    #[inline]
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        match self {
            Signal::Constant { value } => (*value, 0.0, 0.0),
            Signal::Step { time, from, to } => (if t < *time { *from } else { *to }, 0.0, 0.0),
            Signal::Sine {
                offset,
                amplitude,
                period,
                phase,
            } => {
                let w = std::f64::consts::TAU / period;
                let (s, c) = (w * t + phase).sin_cos();
                (
                    offset + amplitude * s,
                    amplitude * w * c,
                    -amplitude * w * w * s,
                )
            }
            Signal::PiecewiseLinear { points } => {
                let first = points[0];
                let last = points[points.len() - 1];
                if t < first[0] {
                    return (first[1], 0.0, 0.0);
                }
                if t >= last[0] {
                    return (last[1], 0.0, 0.0);
                }
                // Few points: a linear scan beats a binary search here.
                let i = points.windows(2).position(|w| t < w[1][0]).unwrap_or(0);
                let (a, b) = (points[i], points[i + 1]);
                let slope = (b[1] - a[1]) / (b[0] - a[0]);
                (a[1] + slope * (t - a[0]), slope, 0.0)
            }
        }
    }

    /// Checks finiteness, positive periods and increasing, non-empty point lists.
    pub fn validate(&self, field: &str) -> Result<(), ConfigError> {
        match self {
            Signal::Constant { value } => Ok(finite(&format!("{field}.value"), *value)?),
            Signal::Step { time, from, to } => {
                finite(&format!("{field}.time"), *time)?;
                finite(&format!("{field}.from"), *from)?;
                Ok(finite(&format!("{field}.to"), *to)?)
            }
            Signal::Sine {
                offset,
                amplitude,
                period,
                phase,
            } => {
                finite(&format!("{field}.offset"), *offset)?;
                finite(&format!("{field}.amplitude"), *amplitude)?;
                positive(&format!("{field}.period"), *period)?;
                finite(&format!("{field}.phase"), *phase)?;
                finite(
                    &format!("{field}.offset + amplitude"),
                    offset.abs() + amplitude.abs(),
                )?;
                // The closed-form derivatives scale with ω = 2π/T: a tiny period makes them
                // (and then the observation) overflow.
                let w = std::f64::consts::TAU / period;
                let accel = amplitude.abs() * w * w;
                if !w.is_finite()
                    || accel.is_nan()
                    || accel > crate::limits::MAX_REFERENCE_ACCELERATION
                {
                    return Err(ConfigError::invalid(
                        format!("{field}.period"),
                        format!(
                            "{period:e} s is too short for amplitude {amplitude:e}: the reference's acceleration A (2π/T)² = {accel:e} is above {:e}",
                            crate::limits::MAX_REFERENCE_ACCELERATION
                        ),
                    ));
                }
                Ok(())
            }
            Signal::PiecewiseLinear { points } => {
                if points.is_empty() {
                    return Err(ConfigError::invalid(
                        format!("{field}.points"),
                        "empty: a piecewise-linear reference needs at least one point",
                    ));
                }
                for (i, p) in points.iter().enumerate() {
                    finite(&format!("{field}.points[{i}][0]"), p[0])?;
                    finite(&format!("{field}.points[{i}][1]"), p[1])?;
                    if i > 0 && p[0] <= points[i - 1][0] {
                        return Err(ConfigError::invalid(
                            format!("{field}.points[{i}]"),
                            "times must be strictly increasing",
                        ));
                    }
                    if i > 0 && !((p[1] - points[i - 1][1]) / (p[0] - points[i - 1][0])).is_finite()
                    {
                        return Err(ConfigError::invalid(
                            format!("{field}.points[{i}]"),
                            "the slope from the previous point is not finite (times too close)",
                        ));
                    }
                }
                Ok(())
            }
        }
    }
}

/// The reference at one instant: position, velocity and acceleration (inertial), yaw and its
/// derivatives.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RefPoint {
    /// Position `[x, y, z]`, m.
    pub position: [f64; 3],
    /// Velocity, m/s.
    pub velocity: [f64; 3],
    /// Acceleration, m/s².
    pub acceleration: [f64; 3],
    /// `[ψd, ψd', ψd'']`.
    pub yaw: [f64; 3],
}

impl RefPoint {
    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.position
            .iter()
            .chain(&self.velocity)
            .chain(&self.acceleration)
            .chain(&self.yaw)
            .all(|v| v.is_finite())
    }
}

/// The four tracked references of a flight: x, y, z and yaw ψ.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// x, m.
    pub x: Signal,
    /// y, m.
    pub y: Signal,
    /// z (up), m.
    pub z: Signal,
    /// Yaw ψ, rad.
    pub yaw: Signal,
}

impl Reference {
    /// A constant set-point (the paper's hover is `hold(1, 2, 2, 5)`).
    pub fn hold(x: f64, y: f64, z: f64, yaw: f64) -> Self {
        let c = |value| Signal::Constant { value };
        Self {
            x: c(x),
            y: c(y),
            z: c(z),
            yaw: c(yaw),
        }
    }

    /// The reference at time `t`, s.
    #[inline]
    pub fn sample(&self, t: f64) -> RefPoint {
        let (x, vx, ax) = self.x.eval(t);
        let (y, vy, ay) = self.y.eval(t);
        let (z, vz, az) = self.z.eval(t);
        let (p, vp, ap) = self.yaw.eval(t);
        RefPoint {
            position: [x, y, z],
            velocity: [vx, vy, vz],
            acceleration: [ax, ay, az],
            yaw: [p, vp, ap],
        }
    }

    /// Checks the four signals (fields named `reference.*`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.x.validate("reference.x")?;
        self.y.validate("reference.y")?;
        self.z.validate("reference.z")?;
        self.yaw.validate("reference.yaw")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn piecewise_linear_matches_ramp() {
        let z = Signal::PiecewiseLinear {
            points: vec![[0.0, 0.0], [4.0, 2.5], [16.0, 2.5], [20.0, 0.0]],
        };
        assert_eq!(z.eval(2.0), (1.25, 0.625, 0.0));
        assert_eq!(z.eval(10.0), (2.5, 0.0, 0.0));
        let (v, d, _) = z.eval(18.0);
        assert!((v - 0.625 * 2.0).abs() < 1e-12 && (d + 0.625).abs() < 1e-12);
        assert_eq!(z.eval(25.0), (0.0, 0.0, 0.0));
    }

    #[test]
    fn empty_points_named() {
        let z = Signal::PiecewiseLinear { points: vec![] };
        let e = z.validate("reference.z").unwrap_err().to_string();
        assert!(e.contains("reference.z.points"), "{e}");
    }
}
