//! Sines and cosines of the measured attitude, computed once per sample.
//!
//! The observer (realized ESO input, eq. 6) and the law (the thrust's `cφ cθ`) both need them
//! for the same measurement; [`crate::ControllerStack::sample`] computes them once and hands them
//! to both. `sin_cos` gives bit for bit the values of separate `sin` and `cos` calls, so sharing
//! never changes a result: each piece called on its own computes exactly the same numbers.

use amsim_plant::maths;
/// `sin` and `cos` of the Euler angles `[φ, θ, ψ]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AttitudeTrig {
    /// `[sin φ, sin θ, sin ψ]`.
    pub sin: [f64; 3],
    /// `[cos φ, cos θ, cos ψ]`.
    pub cos: [f64; 3],
}

impl AttitudeTrig {
    /// The sines and cosines of `angles = [φ, θ, ψ]`.
    #[inline]
    pub fn of(angles: [f64; 3]) -> Self {
        let [(s0, c0), (s1, c1), (s2, c2)] = angles.map(maths::sin_cos);
        Self {
            sin: [s0, s1, s2],
            cos: [c0, c1, c2],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_values_are_those_of_separate_calls() {
        let mut x = 0.123_f64;
        for _ in 0..10_000 {
            x = (x * 7.77 + 0.31) % 6.0 - 3.0;
            let t = AttitudeTrig::of([x, -x, 0.5 * x]);
            for (i, a) in [x, -x, 0.5 * x].into_iter().enumerate() {
                assert_eq!(t.sin[i].to_bits(), maths::sin(a).to_bits());
                assert_eq!(t.cos[i].to_bits(), maths::cos(a).to_bits());
            }
        }
    }
}
