//! Latency statistics: HDR histograms of ns values reduced to p50 / p99 / p99.9 / max in µs.

use hdrhistogram::Histogram;
use serde::{Deserialize, Serialize};

/// One latency distribution (recorded in ns, reported in µs).
pub struct Latency {
    hist: Histogram<u64>,
}

impl Default for Latency {
    fn default() -> Self {
        Self::new()
    }
}

impl Latency {
    /// Empty, 1 ns … 60 s at 3 significant digits.
    pub fn new() -> Self {
        Self {
            hist: Histogram::new_with_bounds(1, 60_000_000_000, 3)
                .expect("valid constant histogram bounds"),
        }
    }

    /// Record one value in ns (clamped into range).
    #[inline]
    pub fn record(&mut self, ns: u64) {
        self.hist.saturating_record(ns.max(1));
    }

    /// Record the difference `later - earlier` of two monotonic timestamps (0 if negative).
    #[inline]
    pub fn record_span(&mut self, earlier: u64, later: u64) {
        self.record(later.saturating_sub(earlier));
    }

    /// Count, p50, p99, p99.9 and max in ns (what the progress board carries).
    pub fn quantiles_ns(&self) -> [u64; 5] {
        if self.hist.is_empty() {
            return [0; 5];
        }
        [
            self.hist.len(),
            self.hist.value_at_quantile(0.5),
            self.hist.value_at_quantile(0.99),
            self.hist.value_at_quantile(0.999),
            self.hist.max(),
        ]
    }

    /// The percentiles.
    pub fn summary(&self) -> Summary {
        let us = |v: u64| v as f64 / 1000.0;
        Summary {
            count: self.hist.len(),
            p50_us: us(self.hist.value_at_quantile(0.5)),
            p99_us: us(self.hist.value_at_quantile(0.99)),
            p999_us: us(self.hist.value_at_quantile(0.999)),
            max_us: us(self.hist.max()),
            mean_us: self.hist.mean() / 1000.0,
        }
    }
}

/// Percentiles of one distribution, µs.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Summary {
    /// Number of values.
    pub count: u64,
    /// Median.
    pub p50_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
    /// 99.9th percentile.
    pub p999_us: f64,
    /// Largest value.
    pub max_us: f64,
    /// Mean.
    pub mean_us: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_follow_the_recorded_values() {
        let mut l = Latency::new();
        for i in 1..=1000u64 {
            l.record(i * 1000);
        }
        let s = l.summary();
        assert_eq!(s.count, 1000);
        assert!((s.p50_us - 500.0).abs() < 1.0, "{s:?}");
        assert!((s.p99_us - 990.0).abs() < 1.5, "{s:?}");
        assert!((s.max_us - 1000.0).abs() < 1.0, "{s:?}");
    }
}
