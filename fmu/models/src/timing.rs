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

/// Whether the times `a` and `b` agree within the tolerance (a communication point off the
/// grid is the time the model reached, as the master computed it).
#[inline]
pub fn near(a: f64, b: f64, h: f64) -> bool {
    (a - b).abs() <= TOL * h
}

/// The index of the first sample at or after `end` on the grid of period `h` (a sample within
/// the tolerance of `end` counts as at it): a step ending at `end` runs the samples before it.
/// `None` if `end` is negative, not finite or beyond the counter's exact range.
pub fn first_sample_from(end: f64, h: f64) -> Option<u64> {
    let j = (end / h - TOL).ceil().max(0.0);
    (end.is_finite() && end >= 0.0 && j < 9.0e15).then_some(j as u64)
}

/// Where `t` lies on the grid of period `h`: `(k, offset)` with t = k·h + offset and
/// 0 ≤ offset < h; `offset` is exactly 0 on a grid point (within the tolerance).
pub fn position_of(t: f64, h: f64) -> Option<(u64, f64)> {
    if let Some(k) = index_of(t, h) {
        return Some((k, 0.0));
    }
    let k = (t / h).floor();
    if !(t.is_finite() && (0.0..9.0e15).contains(&k)) {
        return None;
    }
    let offset = t - k * h;
    (offset > 0.0 && offset < h).then_some((k as u64, offset))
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

    #[test]
    fn off_grid_positions_and_sample_counts() {
        // A step [t, t + Δ) runs the samples k with t ≤ k·h < t + Δ.
        assert_eq!(first_sample_from(0.1, 0.001), Some(100));
        assert_eq!(first_sample_from(0.1005, 0.001), Some(101));
        assert_eq!(first_sample_from(0.0, 0.001), Some(0));
        assert_eq!(first_sample_from(-1.0, 0.001), None);
        assert_eq!(first_sample_from(f64::INFINITY, 0.001), None);
        // 0.064 s steps accumulated by a master still land on the grid.
        let t: f64 = (0..5).map(|_| 0.064).sum();
        assert_eq!(first_sample_from(t, 0.001), Some(320));
        assert_eq!(position_of(t, 0.001), Some((320, 0.0)));
        let (k, off) = position_of(0.0125, 0.001).unwrap();
        assert_eq!(k, 12);
        assert!((off - 0.0005).abs() < 1e-15);
        assert_eq!(position_of(-0.5, 0.001), None);
        assert!(near(0.0125, 0.0125 + 1e-12, 0.001));
        assert!(!near(0.0125, 0.0126, 0.001));
    }
}
