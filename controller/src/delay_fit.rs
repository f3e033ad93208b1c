//! The estimation-delay fit of the streaming metrics ([`crate::metrics_stream`]): the delay
//! τ ∈ [0, max] (whole samples) minimising Σ (est(t) − truth(t − τ))² over the late stable
//! window, kept as one running sum per lag while the run is produced.
//!
//! Cost and layout. Per row in the window every lag's sum gets one term, so the work is
//! rows × lags (≈ 29 000 × 501 per channel on the paper run). The rows are taken in batches of
//! [`BATCH`] and handed to `amsim_kernels::lagged_square_sums`: for a block of consecutive
//! lags the sums stay in registers while the batch's rows are added one after another, each
//! row reading the truth history as one contiguous slice (no branch, no store per row and lag;
//! vectorised across the block, with the CPU's widest vector unit). Each lag's sum still
//! receives its terms one at a time in time order, starting from −0.0 like `Iterator::sum`, so
//! every sum — and the fitted delay — is bit for bit the one a row-by-row pass or a whole-run
//! sum per lag gives (tests below, and `controller/tests/metrics_stream.rs` against the
//! brute-force search).
//!
//! Memory is constant: the last `lags` truth values plus a batch, in a buffer of
//! `lags + max(lags, BATCH)` values that is shifted (one copy of `lags` values) only when it
//! fills, i.e. at most once per `lags` rows.

/// Rows accumulated before the sums are updated.
pub(crate) const BATCH: usize = 64;

/// The delay fit of one channel (one estimate against its truth).
#[derive(Debug, Clone)]
pub(crate) struct DelayFit {
    /// Start of the window, s.
    start: f64,
    /// Lags searched at most (`round(max / h)`).
    lags: usize,
    /// Truth values, oldest first: `hist[head..head + lags]` are those of the `lags` rows
    /// before the pending batch (zeros stand for rows before the run, which no searched lag
    /// reaches), `hist[head + lags..head + lags + pending]` those of the pending rows.
    hist: Vec<f64>,
    head: usize,
    /// Rows not yet added to the sums (or, before the window, not yet moved into the history).
    pending: usize,
    /// The estimates of the pending rows (in the window only).
    est: [f64; BATCH],
    /// Rows seen so far.
    rows: usize,
    /// Set at the window's first row: lags actually searched (`lags` or fewer if the window
    /// starts earlier in the run).
    max_shift: Option<usize>,
    /// `sse[m]` is the sum for the lag `lags − m` (reversed so that it runs along `hist`).
    sse: Vec<f64>,
}

impl DelayFit {
    /// A fit over the window from `start` on, searching lags 0..=`lags` samples.
    pub(crate) fn new(start: f64, lags: usize) -> Self {
        let room = lags.max(BATCH);
        Self {
            start,
            lags,
            hist: vec![0.0; lags + room],
            head: 0,
            pending: 0,
            est: [0.0; BATCH],
            rows: 0,
            max_shift: None,
            sse: vec![-0.0; lags + 1],
        }
    }

    /// Fold in the next row (rows in time order).
    #[inline]
    pub(crate) fn push(&mut self, t: f64, est: f64, truth: f64) {
        let index = self.rows;
        self.rows += 1;
        if t < self.start {
            self.hist[self.head + self.lags + self.pending] = truth;
            self.pending += 1;
            if self.pending == BATCH {
                self.retire();
            }
            return;
        }
        if self.max_shift.is_none() {
            // The window's first row: the rows before it are history only.
            self.retire();
            self.max_shift = Some(self.lags.min(index));
        }
        self.hist[self.head + self.lags + self.pending] = truth;
        self.est[self.pending] = est;
        self.pending += 1;
        if self.pending == BATCH {
            self.flush();
        }
    }

    /// Add the pending rows to the sums and make them history.
    fn flush(&mut self) {
        if let Some(max_shift) = self.max_shift {
            let from = self.lags - max_shift;
            amsim_kernels::lagged_square_sums(
                &mut self.sse[from..],
                &self.hist[self.head + from..],
                &self.est[..self.pending],
            );
        }
        self.retire();
    }

    /// Make the pending rows history (their truth values stay, the window moves past them).
    fn retire(&mut self) {
        self.head += self.pending;
        self.pending = 0;
        if self.head + self.lags + BATCH > self.hist.len() {
            self.hist.copy_within(self.head..self.head + self.lags, 0);
            self.head = 0;
        }
    }

    /// Whether a row lay in the window.
    pub(crate) fn reached(&self) -> bool {
        self.max_shift.is_some()
    }

    /// The sum for every lag 0..=max_shift (index = lag), the pending rows included; `None`
    /// if the window was never reached.
    fn sums(&self) -> Option<Vec<f64>> {
        let max_shift = self.max_shift?;
        let from = self.lags - max_shift;
        let mut sse = self.sse[from..].to_vec();
        amsim_kernels::lagged_square_sums(
            &mut sse,
            &self.hist[self.head + from..],
            &self.est[..self.pending],
        );
        sse.reverse();
        Some(sse)
    }

    /// The fitted delay, s: the first lag with the smallest sum, times `h` (0 if the window was
    /// never reached).
    pub(crate) fn delay(&self, h: f64) -> f64 {
        let Some(sse) = self.sums() else {
            return 0.0;
        };
        let mut best = (f64::INFINITY, 0usize);
        for (shift, &s) in sse.iter().enumerate() {
            if s < best.0 {
                best = (s, shift);
            }
        }
        best.1 as f64 * h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic pseudo-random values in [−1, 1) (a small LCG), with a few NaN if asked.
    fn values(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0
            })
            .collect()
    }

    /// The definition: per lag, the sum from −0.0 over the window's rows in time order.
    fn direct(ts: &[f64], est: &[f64], truth: &[f64], start: f64, lags: usize) -> Vec<f64> {
        let Some(first) = ts.iter().position(|&t| t >= start) else {
            return Vec::new();
        };
        (0..=lags.min(first))
            .map(|tau| {
                (first..ts.len())
                    .map(|i| {
                        let d = est[i] - truth[i - tau];
                        d * d
                    })
                    .sum::<f64>()
            })
            .collect()
    }

    #[test]
    fn every_lags_sum_is_the_sum_in_time_order_bit_for_bit() {
        // Window starts at row 0, mid-batch, after a full batch, after the lag count; lag
        // counts below, at and above the block and batch sizes; runs ending mid-batch.
        for (rows, first, lags) in [
            (1000, 0, 0),
            (1000, 37, 5),
            (1000, 64, 16),
            (1000, 100, 17),
            (777, 300, 63),
            (5000, 600, 501),
            (5000, 2000, 501),
            (130, 129, 200),
            (3, 3, 4),
        ] {
            let ts: Vec<f64> = (0..rows).map(|k| k as f64).collect();
            let est = values(rows, 7 + rows as u64);
            let truth = values(rows, 11 + lags as u64);
            let mut f = DelayFit::new(first as f64, lags);
            for i in 0..rows {
                f.push(ts[i], est[i], truth[i]);
            }
            let want = direct(&ts, &est, &truth, first as f64, lags);
            let got = f.sums().unwrap_or_default();
            assert_eq!(got.len(), want.len(), "{rows} {first} {lags}");
            for (tau, (g, w)) in got.iter().zip(&want).enumerate() {
                assert_eq!(g.to_bits(), w.to_bits(), "{rows} {first} {lags}: lag {tau}");
            }
        }
    }

    #[test]
    fn a_nan_reaches_only_the_lags_it_enters() {
        let rows = 400;
        let ts: Vec<f64> = (0..rows).map(|k| k as f64).collect();
        let est = values(rows, 3);
        let mut truth = values(rows, 5);
        truth[390] = f64::NAN;
        let mut f = DelayFit::new(100.0, 20);
        for i in 0..rows {
            f.push(ts[i], est[i], truth[i]);
        }
        let got = f.sums().expect("reached");
        // Row 390's truth enters lag τ at row 390 + τ (≤ 399 for τ ≤ 9).
        for (tau, s) in got.iter().enumerate() {
            assert_eq!(s.is_nan(), tau <= 9, "lag {tau}");
        }
    }

    #[test]
    fn the_delay_fit_is_limited_to_the_rows_before_the_window() {
        // The window starts at row 2: only lags 0..=2 exist; the truth is est shifted by 3,
        // so the best available lag is the largest one.
        let mut f = DelayFit::new(2.0, 10);
        for k in 0..40 {
            let t = k as f64;
            f.push(t, t - 3.0, t);
        }
        assert_eq!(f.max_shift, Some(2));
        assert_eq!(f.delay(1.0), 2.0);
    }

    #[test]
    fn a_known_lag_is_found_and_an_unreached_window_gives_zero() {
        let truth = values(3000, 9);
        let mut f = DelayFit::new(1000.0, 100);
        for (k, _) in truth.iter().enumerate() {
            let est = if k >= 42 { truth[k - 42] } else { 0.0 };
            f.push(k as f64, est, truth[k]);
        }
        assert_eq!(f.delay(0.5), 21.0);
        let mut g = DelayFit::new(1e9, 100);
        g.push(0.0, 1.0, 2.0);
        assert!(!g.reached());
        assert_eq!(g.delay(1.0), 0.0);
    }
}
