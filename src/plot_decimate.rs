//! Plot decimation while a run is produced: [`Decimator`] keeps, per bucket of rows, the first
//! and last row and the rows where each plotted quantity ([`PLOTTED`]) takes its minimum and
//! maximum, plus the rows where the desired force switches between zero and non-zero and where
//! a value stops or starts being finite. The kept rows (a few per bucket, [`BUCKETS`]
//! buckets whatever the run's length) are what [`crate::plots`] draws: every peak and the
//! chattering envelope survive, memory does not grow with the duration.

use amsim_controller::Sample;

/// Buckets per run (more than a plot's pixel columns).
pub const BUCKETS: u64 = 2000;

/// A plotted quantity.
pub type Field = fn(&Sample) -> f64;

/// Every quantity a figure of [`crate::plots`] draws against time.
pub const PLOTTED: [Field; 20] = [
    |s| s.x,
    |s| s.y,
    |s| s.z,
    |s| s.phi,
    |s| s.theta,
    |s| s.psi,
    |s| s.phi_d,
    |s| s.theta_d,
    |s| s.F,
    |s| s.F_d,
    |s| s.U1,
    |s| s.F - s.F_d,
    |s| s.F_meas,
    |s| s.F_contact,
    |s| s.F - s.F_contact,
    |s| s.Dz_m,
    |s| s.Dhat_z_m,
    |s| s.L_phi,
    |s| s.Lhat_phi,
    |s| s.Fx_thrust,
];

const N: usize = PLOTTED.len();

/// Streaming decimation of one run's rows for the plots.
#[derive(Debug, Clone)]
pub struct Decimator {
    bucket: u64,
    in_bucket: u64,
    first: Option<Sample>,
    last: Sample,
    lo: [(f64, Sample); N],
    hi: [(f64, Sample); N],
    prev: Option<Sample>,
    kept: Vec<Sample>,
}

fn all_finite(s: &Sample) -> bool {
    s.t.is_finite() && PLOTTED.iter().all(|f| f(s).is_finite())
}

impl Decimator {
    /// A decimator for a run of (at most) `rows` rows.
    pub fn new(rows: u64) -> Self {
        Self {
            bucket: rows.div_ceil(BUCKETS).max(1),
            in_bucket: 0,
            first: None,
            last: Sample::default(),
            lo: [(f64::INFINITY, Sample::default()); N],
            hi: [(f64::NEG_INFINITY, Sample::default()); N],
            prev: None,
            kept: Vec::new(),
        }
    }

    /// Fold in the next row.
    #[inline]
    pub fn push(&mut self, s: &Sample) {
        if let Some(p) = self.prev {
            // Keep both sides of a force-mode switch and of a break in the lines.
            let switched = (p.F_d == 0.0) != (s.F_d == 0.0);
            if switched || all_finite(&p) != all_finite(s) {
                self.flush();
                self.kept.push(p);
                self.kept.push(*s);
                self.prev = Some(*s);
                return;
            }
        }
        self.prev = Some(*s);
        if self.first.is_none() {
            self.first = Some(*s);
        }
        self.last = *s;
        for (i, f) in PLOTTED.iter().enumerate() {
            let v = f(s);
            if v < self.lo[i].0 {
                self.lo[i] = (v, *s);
            }
            if v > self.hi[i].0 {
                self.hi[i] = (v, *s);
            }
        }
        self.in_bucket += 1;
        if self.in_bucket == self.bucket {
            self.flush();
        }
    }

    /// Emit the current bucket's rows in time order.
    fn flush(&mut self) {
        let Some(first) = self.first.take() else {
            return;
        };
        let mut rows: Vec<Sample> = Vec::with_capacity(2 * N + 2);
        rows.push(first);
        rows.push(self.last);
        for i in 0..N {
            if self.lo[i].0.is_finite() {
                rows.push(self.lo[i].1);
            }
            if self.hi[i].0.is_finite() {
                rows.push(self.hi[i].1);
            }
        }
        rows.sort_by(|a, b| a.t.total_cmp(&b.t));
        rows.dedup_by(|a, b| a.t.to_bits() == b.t.to_bits());
        self.kept.extend(rows);
        self.in_bucket = 0;
        self.lo = [(f64::INFINITY, Sample::default()); N];
        self.hi = [(f64::NEG_INFINITY, Sample::default()); N];
    }

    /// The kept rows, in time order.
    pub fn finish(mut self) -> Vec<Sample> {
        self.flush();
        self.kept.dedup_by(|a, b| a.t.to_bits() == b.t.to_bits());
        self.kept
    }
}

/// All of `rows` through a [`Decimator`].
pub fn decimate(rows: &[Sample]) -> Vec<Sample> {
    let mut d = Decimator::new(rows.len() as u64);
    for r in rows {
        d.push(r);
    }
    d.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peaks_switches_and_ends_survive_and_the_count_is_bounded() {
        let n = 1_000_000u64;
        let rows: Vec<Sample> = (0..n)
            .map(|k| {
                let t = k as f64 * 1e-3;
                Sample {
                    t,
                    F_contact: if k == 777_777 { 43.0 } else { 0.0 },
                    F_d: if k >= 500_123 { 5.0 } else { 0.0 },
                    x: t,
                    ..Sample::default()
                }
            })
            .collect();
        let kept = decimate(&rows);
        assert!(kept.len() < 40 * BUCKETS as usize, "{}", kept.len());
        assert!(kept.windows(2).all(|w| w[0].t < w[1].t));
        assert_eq!(kept.first().unwrap().t, 0.0);
        assert_eq!(kept.last().unwrap().t, rows.last().unwrap().t);
        assert!(kept.iter().any(|s| s.F_contact == 43.0));
        // The last position-mode row and the first force-mode row.
        assert!(kept.iter().any(|s| s.t == rows[500_122].t));
        assert!(kept.iter().any(|s| s.t == rows[500_123].t));
    }

    #[test]
    fn a_non_finite_tail_is_kept_to_break_the_line() {
        let mut rows: Vec<Sample> = (0..10_000)
            .map(|k| Sample {
                t: k as f64,
                y: 1.0,
                ..Sample::default()
            })
            .collect();
        rows.last_mut().unwrap().y = f64::NAN;
        let kept = decimate(&rows);
        assert!(kept.last().unwrap().y.is_nan());
        assert_eq!(kept[kept.len() - 2].t, 9998.0);
    }
}
