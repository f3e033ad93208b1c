//! Pieces the sliding-mode brackets share (MODEL.md §5, §6).
//!
//! Every law closes a channel as `ë = −v + (disturbance − estimate)`; each law's module
//! computes `v` and the law's sliding variable for one channel, with these helpers.

use crate::options::Switching;
use amsim_plant::maths;

/// `|x|^a sgn(x)`.
#[inline]
pub fn sig(x: f64, a: f64) -> f64 {
    maths::powf(x.abs(), a).copysign(x)
}

/// The switching function: `sat(s/ε)` or `sgn(s/ε)` (with sgn 0 = 0).
#[inline]
pub fn switch(s: f64, epsilon: f64, kind: Switching) -> f64 {
    match kind {
        Switching::Sat => (s / epsilon).clamp(-1.0, 1.0),
        Switching::Sign => {
            if s > 0.0 {
                1.0
            } else if s < 0.0 {
                -1.0
            } else {
                0.0
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sig_and_switch_are_the_printed_functions() {
        assert_eq!(sig(-9.0, 0.5), -3.0);
        assert_eq!(sig(4.0, 0.5), 2.0);
        assert_eq!(sig(0.0, 0.5), 0.0);
        assert_eq!(switch(0.5, 2.0, Switching::Sat), 0.25);
        assert_eq!(switch(-5.0, 2.0, Switching::Sat), -1.0);
        assert_eq!(switch(-0.1, 2.0, Switching::Sign), -1.0);
        assert_eq!(switch(0.0, 2.0, Switching::Sign), 0.0);
    }
}
