//! Sensor noise: what the flight computer measures instead of the true state (an extension; off
//! in the paper scenario).
//!
//! The measured state at sample `k` is the true state plus noise drawn from
//! [`crate::noise`] with key `(seed, channel stream, k)`, so it is a pure function of the seed,
//! the channel and the sample index: every runtime (in-process, FMU, IPC) measures the same
//! bits, a restored FMU state needs no generator state, and the channels are independent.
//!
//! - Attitude (φ, θ, ψ — an IMU's attitude estimate): bounded uniform in `±attitude_bound`
//!   (the paper's IMU accuracy is ±0.03 rad) or Gaussian with `attitude_sigma`.
//! - Position (x, y, z), velocity and Euler-angle rates: Gaussian with their σ.
//!
//! A channel whose amplitude is 0 is passed through untouched (no `+ 0.0`), so with every
//! amplitude 0 the measurement is the true state bit for bit.

use crate::noise;
use crate::state::State;
use crate::validate;
use serde::{Deserialize, Serialize};

/// Distribution of the attitude noise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AttitudeNoise {
    /// No attitude noise.
    #[default]
    None,
    /// Uniform in `[−attitude_bound, attitude_bound)`.
    Uniform,
    /// Normal with standard deviation `attitude_sigma`.
    Gaussian,
}

/// Sensor-noise settings (scenario section `[sensors]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorNoise {
    /// Seed of every noise channel.
    pub seed: u64,
    /// Attitude-noise distribution.
    pub attitude: AttitudeNoise,
    /// Bound a of the uniform attitude noise, rad.
    #[serde(deserialize_with = "validate::non_negative")]
    pub attitude_bound: f64,
    /// σ of the Gaussian attitude noise, rad.
    #[serde(deserialize_with = "validate::non_negative")]
    pub attitude_sigma: f64,
    /// σ of the position noise, m.
    #[serde(deserialize_with = "validate::non_negative")]
    pub position_sigma: f64,
    /// σ of the velocity noise, m/s.
    #[serde(deserialize_with = "validate::non_negative")]
    pub velocity_sigma: f64,
    /// σ of the Euler-angle-rate noise, rad/s.
    #[serde(deserialize_with = "validate::non_negative")]
    pub rate_sigma: f64,
}

impl Default for SensorNoise {
    /// Off (the paper); `attitude_bound` is preset to the paper's ±0.03 rad for `uniform`.
    fn default() -> Self {
        Self {
            seed: 0,
            attitude: AttitudeNoise::None,
            attitude_bound: 0.03,
            attitude_sigma: 0.01,
            position_sigma: 0.0,
            velocity_sigma: 0.0,
            rate_sigma: 0.0,
        }
    }
}

/// The noise stream of state component `i` (0…11, the order of [`crate::STATE_NAMES`]).
/// Streams below 2¹⁶ are reserved for sensor channels; Monte-Carlo draws use others.
pub const fn stream(i: usize) -> u64 {
    0x5e_0000 + i as u64
}

impl SensorNoise {
    /// Amplitude and kind of each of the 12 channels: `(amplitude, uniform?)`.
    fn channels(&self) -> [(f64, bool); 12] {
        let (att, uniform) = match self.attitude {
            AttitudeNoise::None => (0.0, false),
            AttitudeNoise::Uniform => (self.attitude_bound, true),
            AttitudeNoise::Gaussian => (self.attitude_sigma, false),
        };
        let (p, v, w) = (self.position_sigma, self.velocity_sigma, self.rate_sigma);
        [
            (p, false),
            (p, false),
            (p, false),
            (att, uniform),
            (att, uniform),
            (att, uniform),
            (v, false),
            (v, false),
            (v, false),
            (w, false),
            (w, false),
            (w, false),
        ]
    }

    /// Whether every channel is noise-free.
    pub fn is_off(&self) -> bool {
        self.channels().iter().all(|(a, _)| *a == 0.0)
    }

    /// The noise added to component `i` at sample `k`.
    #[inline]
    pub fn sample(&self, i: usize, k: u64) -> f64 {
        let (a, uniform) = self.channels()[i];
        if a == 0.0 {
            0.0
        } else if uniform {
            a * noise::symmetric(self.seed, stream(i), k)
        } else {
            a * noise::normal(self.seed, stream(i), k)
        }
    }

    /// The measurement of the true state `s` at sample `k`.
    #[inline]
    pub fn measure(&self, s: &State, k: u64) -> State {
        let mut out = *s;
        for (i, (a, uniform)) in self.channels().into_iter().enumerate() {
            if a != 0.0 {
                let n = if uniform {
                    noise::symmetric(self.seed, stream(i), k)
                } else {
                    noise::normal(self.seed, stream(i), k)
                };
                out.0[i] += a * n;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::maths;

    #[test]
    fn off_is_the_true_state_bit_for_bit() {
        let s = State([
            0.1, -2.0, 3.0, 0.01, -0.02, 0.3, 1.0, 2.0, -3.0, 0.5, 0.6, -0.7,
        ]);
        let n = SensorNoise::default();
        assert!(n.is_off());
        assert_eq!(n.measure(&s, 123), s);
    }

    #[test]
    fn uniform_attitude_noise_has_the_configured_bound_and_variance() {
        let n = SensorNoise {
            seed: 11,
            attitude: AttitudeNoise::Uniform,
            attitude_bound: 0.03,
            ..SensorNoise::default()
        };
        let s = State::default();
        let count = 100_000u64;
        let mut sum2 = [0.0; 3];
        let mut max = [0.0f64; 3];
        for k in 0..count {
            let m = n.measure(&s, k);
            for j in 0..3 {
                let e = m.0[3 + j];
                assert!(e.abs() <= 0.03, "{e}");
                sum2[j] += e * e;
                max[j] = max[j].max(e.abs());
            }
            // Positions and rates untouched.
            assert_eq!(&m.0[..3], &[0.0; 3]);
            assert_eq!(&m.0[6..], &[0.0; 6]);
        }
        for j in 0..3 {
            // Var of U(−a, a) = a²/3; the bound is nearly reached.
            let var = sum2[j] / count as f64;
            assert!(
                (var / (maths::powi(0.03f64, 2) / 3.0) - 1.0).abs() < 0.02,
                "{var}"
            );
            assert!(max[j] > 0.0299, "{}", max[j]);
        }
    }

    #[test]
    fn gaussian_channels_have_their_sigma_and_are_independent() {
        let n = SensorNoise {
            seed: 5,
            attitude: AttitudeNoise::Gaussian,
            attitude_sigma: 0.02,
            position_sigma: 0.05,
            ..SensorNoise::default()
        };
        let s = State::default();
        let count = 100_000u64;
        let (mut sx, mut sphi, mut cross) = (0.0, 0.0, 0.0);
        for k in 0..count {
            let m = n.measure(&s, k);
            sx += m.0[0] * m.0[0];
            sphi += m.0[3] * m.0[3];
            cross += m.0[0] * m.0[1];
        }
        let c = count as f64;
        assert!(((sx / c).sqrt() / 0.05 - 1.0).abs() < 0.01);
        assert!(((sphi / c).sqrt() / 0.02 - 1.0).abs() < 0.01);
        // Correlation of x and y noise ≈ 0 (standard error 1/√n ≈ 0.003).
        assert!((cross / c / (0.05 * 0.05)).abs() < 0.015);
    }

    #[test]
    fn same_seed_same_noise_other_seed_other_noise() {
        let a = SensorNoise {
            seed: 1,
            position_sigma: 0.01,
            ..SensorNoise::default()
        };
        let b = SensorNoise { seed: 2, ..a };
        let s = State::default();
        assert_eq!(a.measure(&s, 77), a.measure(&s, 77));
        assert_ne!(a.measure(&s, 77), b.measure(&s, 77));
        assert_eq!(a.sample(0, 77), a.measure(&s, 77).0[0]);
    }
}
