//! Communication points → sample indices. Time is always t_k = k·h from an integer counter
//! (never accumulated); a communication point or step size is accepted if it is within a
//! millionth of a sample of the grid.

/// Relative tolerance, in sample periods.
const TOL: f64 = 1e-6;

/// Whether `t` is sample `k` of the grid of period `h` (exact fast path, then the tolerance).
#[inline]
pub fn is_sample(t: f64, h: f64, k: u64) -> bool {
    t == k as f64 * h || index_of(t, h) == Some(k)
}

/// Whether `step` is exactly one period `h` (exact fast path, then the tolerance).
#[inline]
pub fn is_one_period(step: f64, h: f64) -> bool {
    step == h || periods_of(step, h) == Some(1)
}

/// The sample index of time `t` on the grid of period `h`, if `t` is on it.
pub fn index_of(t: f64, h: f64) -> Option<u64> {
    let k = (t / h).round();
    if k >= 0.0 && (t - k * h).abs() <= TOL * h && k < 9.0e15 {
        Some(k as u64)
    } else {
        None
    }
}

/// How many whole periods `h` the step `step` spans, if it is a whole number ≥ 1.
pub fn periods_of(step: f64, h: f64) -> Option<u64> {
    let n = (step / h).round();
    if n >= 1.0 && (step - n * h).abs() <= TOL * h * n.max(1.0) && n < 9.0e15 {
        Some(n as u64)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_points_and_steps() {
        assert_eq!(index_of(15.0, 0.001), Some(15_000));
        assert_eq!(index_of(0.0, 0.001), Some(0));
        assert_eq!(index_of(0.0015, 0.001), None);
        assert_eq!(index_of(-0.001, 0.001), None);
        // An accumulated 0.001 + 0.001 + ... is still recognised.
        let t: f64 = (0..1000).map(|_| 0.001).sum();
        assert_eq!(index_of(t, 0.001), Some(1000));
        assert_eq!(periods_of(0.001, 0.001), Some(1));
        assert_eq!(periods_of(0.01, 0.001), Some(10));
        assert_eq!(periods_of(0.0005, 0.001), None);
        assert_eq!(periods_of(0.0015, 0.001), None);
    }
}
