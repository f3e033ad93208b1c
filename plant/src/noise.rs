//! Seeded, stateless random numbers for sensor noise and Monte-Carlo draws.
//!
//! Every value is a pure function of `(seed, stream, index)`: a counter-based generator (the
//! SplitMix64 finaliser applied to a mix of the three keys). There is no generator state to
//! save, restore, serialize or keep in step between processes, so a run is reproduced bit for
//! bit by any runtime that knows the seed — in-process, FMU (state restore included) or IPC —
//! and sample `k` of one channel never depends on how many draws another channel made.

use crate::maths;
/// The SplitMix64 finaliser: a bijective 64-bit mix with full avalanche.
#[inline]
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Random bits for key `(seed, stream, index)`.
#[inline]
pub fn bits(seed: u64, stream: u64, index: u64) -> u64 {
    const GOLDEN: u64 = 0x9e37_79b9_7f4a_7c15;
    let a = mix64(seed.wrapping_add(GOLDEN));
    let b = mix64(
        a ^ stream
            .wrapping_mul(GOLDEN)
            .wrapping_add(0x632b_e59b_d9b4_e019),
    );
    mix64(b ^ index.wrapping_mul(0xd6e8_feb8_6659_fd93))
}

/// A uniform number in the open interval (0, 1) for key `(seed, stream, index)`.
#[inline]
pub fn uniform(seed: u64, stream: u64, index: u64) -> f64 {
    // 53 random bits, offset by half a step so that neither 0 nor 1 occurs.
    ((bits(seed, stream, index) >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// A standard normal number (mean 0, variance 1) for key `(seed, stream, index)`
/// (Box–Muller on two independent uniforms drawn from the stream's even/odd sub-streams).
#[inline]
pub fn normal(seed: u64, stream: u64, index: u64) -> f64 {
    let u1 = uniform(seed, stream.wrapping_mul(2), index);
    let u2 = uniform(seed, stream.wrapping_mul(2).wrapping_add(1), index);
    (-2.0 * maths::ln(u1)).sqrt() * maths::cos(std::f64::consts::TAU * u2)
}

/// A uniform number in `[-1, 1)` for key `(seed, stream, index)` (bounded noise, e.g. the
/// paper's ±0.03 rad attitude error).
#[inline]
pub fn symmetric(seed: u64, stream: u64, index: u64) -> f64 {
    2.0 * uniform(seed, stream, index) - 1.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_key_gives_the_same_value_and_keys_are_independent() {
        assert_eq!(normal(7, 3, 1000).to_bits(), normal(7, 3, 1000).to_bits());
        assert_ne!(normal(7, 3, 1000), normal(8, 3, 1000));
        assert_ne!(normal(7, 3, 1000), normal(7, 4, 1000));
        assert_ne!(normal(7, 3, 1000), normal(7, 3, 1001));
    }

    #[test]
    fn uniform_is_in_the_open_unit_interval_with_the_right_moments() {
        let n = 200_000;
        let (mut s, mut s2) = (0.0, 0.0);
        for i in 0..n {
            let u = uniform(1, 0, i);
            assert!(u > 0.0 && u < 1.0);
            s += u;
            s2 += u * u;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        // Standard errors: 1/sqrt(12 n) ≈ 6.5e-4 for the mean; the bounds are 5 of them.
        assert!((mean - 0.5).abs() < 3.3e-3, "{mean}");
        assert!((var - 1.0 / 12.0).abs() < 2e-3, "{var}");
    }

    #[test]
    fn normal_has_zero_mean_unit_variance_and_gaussian_tails() {
        let n = 200_000;
        let (mut s, mut s2, mut beyond2) = (0.0, 0.0, 0u32);
        for i in 0..n {
            let x = normal(42, 5, i);
            s += x;
            s2 += x * x;
            if x.abs() > 2.0 {
                beyond2 += 1;
            }
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        assert!(mean.abs() < 0.012, "{mean}");
        assert!((var - 1.0).abs() < 0.02, "{var}");
        // P(|X| > 2) = 0.0455 for a standard normal.
        let frac = f64::from(beyond2) / n as f64;
        assert!((frac - 0.0455).abs() < 0.003, "{frac}");
    }

    #[test]
    fn consecutive_indices_are_uncorrelated() {
        let n = 100_000;
        let mut c = 0.0;
        for i in 0..n {
            c += normal(9, 1, i) * normal(9, 1, i + 1);
        }
        assert!((c / n as f64).abs() < 0.015, "{}", c / n as f64);
    }
}
