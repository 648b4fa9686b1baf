//! Measurement noise and disturbances (the paper's scenarios 2–6).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::error::{finite, non_negative, positive, ConfigError};

/// Band-limited white noise as Simulink makes it: a Gaussian of variance `power / sample_time`,
/// drawn every `sample_time` seconds and held in between, independently on each of the six
/// measured outputs `[φ, θ, ψ, x, y, z]` (scenario 5: power 0.01, 0.3 s, seed 23341).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// Noise power (the height of the power spectral density), in the output's unit² · s.
    pub power: f64,
    /// Hold time of each sample, s (at least the physics step).
    pub sample_time: f64,
    /// Fixed seed of the noise stream (the paper's 23341); `None` draws it from the episode seed.
    #[serde(default)]
    pub seed: Option<u64>,
}

impl NoiseSpec {
    /// The paper's scenario 5 noise.
    pub fn paper() -> Self {
        Self {
            power: 0.01,
            sample_time: 0.3,
            seed: Some(23341),
        }
    }

    /// Standard deviation of each held sample.
    pub fn std_dev(&self) -> f64 {
        (self.power / self.sample_time).sqrt()
    }

    /// Checks `power >= 0`, `sample_time > 0` and a sample standard deviation of at most
    /// [`MAX_NOISE_STD`](crate::limits::MAX_NOISE_STD) (fields named `noise.*`), so that every
    /// noisy measurement is finite.
    pub fn validate(&self) -> Result<(), ConfigError> {
        non_negative("noise.power", self.power)?;
        positive("noise.sample_time", self.sample_time)?;
        let std = self.std_dev();
        if std.is_nan() || std > crate::limits::MAX_NOISE_STD {
            return Err(ConfigError::invalid(
                "noise.power",
                format!(
                    "a power of {:e} held for {:e} s gives samples of standard deviation {std:e}, more than {:e}",
                    self.power,
                    self.sample_time,
                    crate::limits::MAX_NOISE_STD
                ),
            ));
        }
        Ok(())
    }
}

/// A running noise stream: the held sample and the time its hold ends.
#[derive(Clone, Debug)]
pub struct NoiseStream {
    spec: NoiseSpec,
    rng: ChaCha8Rng,
    held: [f64; 6],
    /// Index of the hold interval the current sample belongs to.
    interval: Option<u64>,
}

impl NoiseStream {
    /// A stream of `spec`, seeded by `spec.seed` or else by `seed`.
    pub fn new(spec: NoiseSpec, seed: u64) -> Self {
        Self {
            spec,
            rng: ChaCha8Rng::seed_from_u64(spec.seed.unwrap_or(seed)),
            held: [0.0; 6],
            interval: None,
        }
    }

    /// The noise on `[φ, θ, ψ, x, y, z]` at time `t` (times must not decrease).
    pub fn sample(&mut self, t: f64) -> [f64; 6] {
        // A small tolerance so that t = k·Ts computed by summing steps starts interval k.
        let k = ((t / self.spec.sample_time) + 1e-9).floor().max(0.0) as u64;
        while self.interval.is_none_or(|i| i < k) {
            let sd = self.spec.std_dev();
            for h in &mut self.held {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                *h = sd * z;
            }
            self.interval = Some(self.interval.map_or(0, |i| i + 1));
        }
        self.held
    }
}

/// A disturbance `d_i(t) = amplitude_i sin(frequency t + phase) + bias_i` added to the six
/// channels of `X'' = [φ'', θ'', ψ'', x'', y'', z'']` (eq 28). The paper's is `sin(0.5 t)` on
/// all six.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Disturbance {
    /// Per channel `[φ, θ, ψ, x, y, z]`: rad/s² and m/s².
    pub amplitude: [f64; 6],
    /// rad/s.
    pub frequency: f64,
    /// Phase, rad.
    #[serde(default)]
    pub phase: f64,
    /// Constant offset per channel, rad/s² and m/s².
    #[serde(default)]
    pub bias: [f64; 6],
}

impl Disturbance {
    /// `sin(0.5 t)` on all six channels.
    pub fn paper() -> Self {
        Self {
            amplitude: [1.0; 6],
            frequency: 0.5,
            phase: 0.0,
            bias: [0.0; 6],
        }
    }

    /// The disturbance on `[φ, θ, ψ, x, y, z]` at time `t`, s (rad/s², m/s²).
    #[inline]
    pub fn at(&self, t: f64) -> [f64; 6] {
        let s = (self.frequency * t + self.phase).sin();
        std::array::from_fn(|i| self.amplitude[i] * s + self.bias[i])
    }

    /// Checks finiteness and `frequency >= 0` (fields named `disturbance.*`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        for i in 0..6 {
            finite(&format!("disturbance.amplitude[{i}]"), self.amplitude[i])?;
            finite(&format!("disturbance.bias[{i}]"), self.bias[i])?;
        }
        non_negative("disturbance.frequency", self.frequency)?;
        Ok(finite("disturbance.phase", self.phase)?)
    }
}
