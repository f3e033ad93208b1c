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

/// Rows buffered before their extremes are merged into the bucket's (a bucket of a long run is
/// taken in pieces of this many, so that a new extreme costs an index, not a row copy).
const PIECE: usize = 64;

/// Streaming decimation of one run's rows for the plots.
///
/// The rows of a bucket are taken in pieces of at most [`PIECE`]: a piece is buffered, its
/// extremes tracked as indices, and at its end only the rows that beat the bucket's extremes
/// so far are copied. The first occurrence of an extreme wins in the piece and in the bucket
/// (strict comparisons), so the kept rows are those of a row-by-row search.
#[derive(Debug, Clone)]
pub struct Decimator {
    bucket: u64,
    in_bucket: u64,
    first: Option<Sample>,
    last: Sample,
    lo: [(f64, Sample); N],
    hi: [(f64, Sample); N],
    /// The current piece of the bucket and, per quantity, its extremes (value, index).
    piece: Vec<Sample>,
    piece_lo: [(f64, usize); N],
    piece_hi: [(f64, usize); N],
    /// The previous row and whether all its plotted values were finite.
    prev: Option<(Sample, bool)>,
    kept: Vec<Sample>,
}

/// Whether `t` and every plotted value of `s` are finite (x · 0 is ±0 for a finite x and NaN
/// for an infinite or NaN one, so the sum is 0 exactly when all are finite; no branch per
/// value).
fn all_finite(s: &Sample) -> bool {
    let mut z = s.t * 0.0;
    for f in PLOTTED {
        z += f(s) * 0.0;
    }
    z == 0.0
}

const NO_PIECE_LO: [(f64, usize); N] = [(f64::INFINITY, 0); N];
const NO_PIECE_HI: [(f64, usize); N] = [(f64::NEG_INFINITY, 0); N];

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
            piece: Vec::with_capacity(PIECE),
            piece_lo: NO_PIECE_LO,
            piece_hi: NO_PIECE_HI,
            prev: None,
            kept: Vec::new(),
        }
    }

    /// Fold in the next row.
    #[inline]
    pub fn push(&mut self, s: &Sample) {
        let finite = all_finite(s);
        if let Some((p, p_finite)) = self.prev {
            // Keep both sides of a force-mode switch and of a break in the lines.
            let switched = (p.F_d == 0.0) != (s.F_d == 0.0);
            if switched || p_finite != finite {
                self.flush();
                self.kept.push(p);
                self.kept.push(*s);
                self.prev = Some((*s, finite));
                return;
            }
        }
        self.prev = Some((*s, finite));
        let k = self.piece.len();
        for (i, f) in PLOTTED.iter().enumerate() {
            let v = f(s);
            if v < self.piece_lo[i].0 {
                self.piece_lo[i] = (v, k);
            }
            if v > self.piece_hi[i].0 {
                self.piece_hi[i] = (v, k);
            }
        }
        self.piece.push(*s);
        self.in_bucket += 1;
        if self.in_bucket == self.bucket {
            self.flush();
        } else if self.piece.len() == PIECE {
            self.merge_piece();
        }
    }

    /// Merge the current piece's first, last and extremes into the bucket's.
    fn merge_piece(&mut self) {
        let Some(&last) = self.piece.last() else {
            return;
        };
        if self.first.is_none() {
            self.first = Some(self.piece[0]);
        }
        self.last = last;
        for i in 0..N {
            let (v, k) = self.piece_lo[i];
            if v < self.lo[i].0 {
                self.lo[i] = (v, self.piece[k]);
            }
            let (v, k) = self.piece_hi[i];
            if v > self.hi[i].0 {
                self.hi[i] = (v, self.piece[k]);
            }
        }
        self.piece.clear();
        self.piece_lo = NO_PIECE_LO;
        self.piece_hi = NO_PIECE_HI;
    }

    /// Emit the current bucket's rows in time order (one row per time: the first listed of
    /// first, last, minima and maxima).
    fn flush(&mut self) {
        self.merge_piece();
        let Some(first) = self.first.take() else {
            return;
        };
        let mut rows: Vec<&Sample> = Vec::with_capacity(2 * N + 2);
        rows.push(&first);
        rows.push(&self.last);
        for i in 0..N {
            if self.lo[i].0.is_finite() {
                rows.push(&self.lo[i].1);
            }
            if self.hi[i].0.is_finite() {
                rows.push(&self.hi[i].1);
            }
        }
        rows.sort_by(|a, b| a.t.total_cmp(&b.t));
        rows.dedup_by(|a, b| a.t.to_bits() == b.t.to_bits());
        self.kept.extend(rows.into_iter().copied());
        self.in_bucket = 0;
        for i in 0..N {
            self.lo[i].0 = f64::INFINITY;
            self.hi[i].0 = f64::NEG_INFINITY;
        }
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

    /// The decimator before pieces (every new extreme copied its row at once): the kept rows
    /// must be the same.
    struct RowByRow {
        bucket: u64,
        in_bucket: u64,
        first: Option<Sample>,
        last: Sample,
        lo: [(f64, Sample); N],
        hi: [(f64, Sample); N],
        prev: Option<Sample>,
        kept: Vec<Sample>,
    }

    fn finite_each(s: &Sample) -> bool {
        s.t.is_finite() && PLOTTED.iter().all(|f| f(s).is_finite())
    }

    impl RowByRow {
        fn new(rows: u64) -> Self {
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
        fn push(&mut self, s: &Sample) {
            if let Some(p) = self.prev {
                let switched = (p.F_d == 0.0) != (s.F_d == 0.0);
                if switched || finite_each(&p) != finite_each(s) {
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
        fn flush(&mut self) {
            let Some(first) = self.first.take() else {
                return;
            };
            let mut rows = vec![first, self.last];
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
        fn finish(mut self) -> Vec<Sample> {
            self.flush();
            self.kept.dedup_by(|a, b| a.t.to_bits() == b.t.to_bits());
            self.kept
        }
    }

    fn same_rows(rows: &[Sample]) {
        let mut old = RowByRow::new(rows.len() as u64);
        for r in rows {
            old.push(r);
        }
        let (want, got) = (old.finish(), decimate(rows));
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(&want) {
            let bits = |s: &Sample| s.values().map(f64::to_bits);
            assert_eq!(bits(g), bits(w), "row at t = {}", w.t);
        }
    }

    #[test]
    fn the_kept_rows_are_those_of_a_row_by_row_search() {
        // The paper run (buckets of 26 rows), and a long noisy run whose buckets span several
        // pieces, with repeated values (ties), force-mode switches and non-finite stretches.
        let sc = amsim_controller::Scenario::paper();
        let mut cl =
            amsim_controller::ClosedLoop::new(&sc, amsim_controller::ControllerKind::Cngftsm);
        let mut paper = Vec::new();
        while let Some((r, _)) = cl.step_logged() {
            paper.push(r);
        }
        same_rows(&paper);
        let mut seed = 1u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 40) as f64 / (1u64 << 24) as f64
        };
        let long: Vec<Sample> = (0..400_000u64)
            .map(|k| {
                let mut s = Sample {
                    t: k as f64 * 1e-3,
                    F_d: if (k / 90_001) % 2 == 1 { 5.0 } else { 0.0 },
                    ..Sample::default()
                };
                s.x = (next() * 8.0).floor();
                s.y = next();
                s.F = next() - 0.5;
                s.F_contact = if k % 1000 == 7 { 40.0 } else { 0.0 };
                if (250_000..250_100).contains(&k) {
                    s.z = f64::NAN;
                }
                s
            })
            .collect();
        same_rows(&long);
    }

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
