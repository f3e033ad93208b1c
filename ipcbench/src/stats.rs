//! Latency histograms (HDR, 3 significant digits, 1 ns … 60 s) and their percentile summary.

use hdrhistogram::Histogram;
use serde::Serialize;

/// Largest value a histogram holds, ns (larger samples are clamped to it).
pub const MAX_NS: u64 = 60_000_000_000;

/// A fresh latency histogram.
pub fn histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, MAX_NS, 3).expect("static histogram bounds are valid")
}

/// Record `ns` (clamped to 1 ns … [`MAX_NS`]).
#[inline]
pub fn record(h: &mut Histogram<u64>, ns: u64) {
    h.saturating_record(ns.clamp(1, MAX_NS));
}

/// The percentiles the suite reports.
pub const QUANTILES: [(&str, f64); 5] = [
    ("p50", 0.50),
    ("p90", 0.90),
    ("p99", 0.99),
    ("p99.9", 0.999),
    ("p99.99", 0.9999),
];

/// Summary of one histogram, ns.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Summary {
    /// Samples.
    pub count: u64,
    /// Smallest sample.
    pub min: u64,
    /// Percentiles p50, p90, p99, p99.9, p99.99 (see [`QUANTILES`]).
    pub p: [u64; 5],
    /// Largest sample.
    pub max: u64,
    /// Mean.
    pub mean: f64,
}

impl Summary {
    /// Summarize `h` (all zeros if it is empty).
    pub fn of(h: &Histogram<u64>) -> Self {
        if h.is_empty() {
            return Self::default();
        }
        let mut p = [0; 5];
        for (o, (_, q)) in p.iter_mut().zip(QUANTILES) {
            *o = h.value_at_quantile(q);
        }
        Self {
            count: h.len(),
            min: h.min(),
            p,
            max: h.max(),
            mean: h.mean(),
        }
    }

    /// p50.
    pub fn p50(&self) -> u64 {
        self.p[0]
    }

    /// p99.
    pub fn p99(&self) -> u64 {
        self.p[2]
    }

    /// Whether every value is positive and min ≤ p50 ≤ … ≤ p99.99 ≤ max.
    pub fn is_ordered(&self) -> bool {
        self.min > 0
            && self.min <= self.p[0]
            && self.p.windows(2).all(|w| w[0] <= w[1])
            && self.p[4] <= self.max
    }
}

/// Points of the empirical CDF of `h`: (latency ns, fraction ≤ it), one per recorded bucket.
pub fn cdf(h: &Histogram<u64>) -> Vec<(f64, f64)> {
    let n = h.len().max(1) as f64;
    h.iter_recorded()
        .map(|v| {
            (
                h.highest_equivalent(v.value_iterated_to()) as f64,
                v.quantile_iterated_to(),
            )
        })
        .map(|(x, q)| (x.max(1.0), q.min(1.0)))
        .chain(std::iter::once((h.max().max(1) as f64, h.len() as f64 / n)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_is_ordered_and_close_to_the_samples() {
        let mut h = histogram();
        for v in 1..=10_000u64 {
            record(&mut h, v * 100);
        }
        let s = Summary::of(&h);
        assert_eq!(s.count, 10_000);
        assert!(s.is_ordered());
        let rel = |a: u64, b: u64| (a as f64 - b as f64).abs() / b as f64;
        assert!(rel(s.p50(), 500_000) < 2e-3, "{}", s.p50());
        assert!(rel(s.p99(), 990_000) < 2e-3, "{}", s.p99());
        assert!(rel(s.max, 1_000_000) < 2e-3);
        let c = cdf(&h);
        assert!(c.windows(2).all(|w| w[0].0 <= w[1].0 && w[0].1 <= w[1].1));
        assert!((c.last().unwrap().1 - 1.0).abs() < 1e-9);
    }

    #[test]
    fn zero_and_huge_samples_are_clamped() {
        let mut h = histogram();
        record(&mut h, 0);
        record(&mut h, u64::MAX);
        let s = Summary::of(&h);
        assert_eq!(s.min, 1);
        assert!(s.max >= MAX_NS);
    }
}
