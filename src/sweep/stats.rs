//! What a sweep keeps of one run: the MODEL.md §8 requirement metrics, accumulated sample by
//! sample while the run goes (no log is kept), and the success verdict; plus percentiles.
//!
//! Success (documented in MODEL.md §12 and docs/sweep.md): the run did not
//! diverge, ρ = ‖r_ref − r‖ / L ≤ 0.1 throughout each of the three windows of the paper's
//! table (approach 3–10 s with the 3-D error, tracking 10–20 s and late stable 21 s–end with
//! the y–z error), and |F − F_d| ≤ 5 % of |F_d| at every sample of the late stable window.

use amsim_controller::metrics::MetricsConfig;
use amsim_controller::Sample;

/// Requirement metrics of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunStats {
    /// Time of divergence, if the run diverged, s.
    pub diverged_at: Option<f64>,
    /// max ρ in the approach window (3-D error).
    pub rho_approach: f64,
    /// max ρ in the tracking stage (y–z error).
    pub rho_tracking: f64,
    /// max ρ in the late stable window (y–z error).
    pub rho_stable: f64,
    /// max ‖(e_y, e_z)‖ in the late stable window, m (the sweep's position error).
    pub position_error: f64,
    /// max |F − F_d| in the late stable window, N (the sweep's force error).
    pub force_error: f64,
    /// Whether |F − F_d| ≤ tol·|F_d| held at every sample of the late stable window.
    pub force_in_band: bool,
}

impl RunStats {
    /// Whether the run meets every requirement (see the module documentation).
    pub fn success(&self) -> bool {
        self.position_ok() && self.force_in_band
    }

    /// The position half of the verdict: no divergence and ρ ≤ 0.1 in all three windows.
    pub fn position_ok(&self) -> bool {
        self.diverged_at.is_none()
            && [self.rho_approach, self.rho_tracking, self.rho_stable]
                .iter()
                .all(|&r| r <= 0.1)
    }
}

/// Accumulates [`RunStats`] from the rows of a run, one at a time.
#[derive(Debug, Clone)]
pub struct Accumulator {
    cfg: MetricsConfig,
    reference: [f64; 3],
    stats: RunStats,
}

impl Accumulator {
    /// For metric settings `cfg` and the position set-point `reference`.
    pub fn new(cfg: &MetricsConfig, reference: [f64; 3]) -> Self {
        Self {
            cfg: cfg.clone(),
            reference,
            stats: RunStats {
                diverged_at: None,
                rho_approach: 0.0,
                rho_tracking: 0.0,
                rho_stable: 0.0,
                position_error: 0.0,
                force_error: 0.0,
                force_in_band: true,
            },
        }
    }

    /// Take one row into account. A non-finite error counts as divergence.
    pub fn push(&mut self, r: &Sample) {
        let c = &self.cfg;
        let [xd, yd, zd] = self.reference;
        let (ex, ey, ez) = (r.x - xd, r.y - yd, r.z - zd);
        let s = &mut self.stats;
        if r.t >= c.approach_start && r.t < c.tracking_start {
            let rho = (ex * ex + ey * ey + ez * ez).sqrt() / c.arm_length;
            s.rho_approach = nan_max(s.rho_approach, rho);
        }
        let yz = (ey * ey + ez * ez).sqrt();
        if r.t >= c.tracking_start && r.t < c.stable_start {
            s.rho_tracking = nan_max(s.rho_tracking, yz / c.arm_length);
        }
        if r.t >= c.stable_late_start {
            s.rho_stable = nan_max(s.rho_stable, yz / c.arm_length);
            s.position_error = nan_max(s.position_error, yz);
            let fe = (r.F - r.F_d).abs();
            s.force_error = nan_max(s.force_error, fe);
            // NaN fails the band.
            if fe.is_nan() || fe > c.force_tolerance * r.F_d.abs() {
                s.force_in_band = false;
            }
        }
    }

    /// Mark the run as diverged at `t`.
    pub fn diverged(&mut self, t: f64) {
        self.stats.diverged_at = Some(t);
    }

    /// The metrics. A diverged run's errors are +∞ (it never met its requirements).
    pub fn finish(self) -> RunStats {
        let mut s = self.stats;
        let bad = |v: f64| if v.is_finite() { v } else { f64::INFINITY };
        if s.diverged_at.is_some() {
            s.position_error = f64::INFINITY;
            s.force_error = f64::INFINITY;
            s.force_in_band = false;
        }
        s.rho_approach = bad(s.rho_approach);
        s.rho_tracking = bad(s.rho_tracking);
        s.rho_stable = bad(s.rho_stable);
        s.position_error = bad(s.position_error);
        s.force_error = bad(s.force_error);
        s
    }
}

/// max that lets NaN win (a NaN error is reported, not hidden).
fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// The nearest-rank percentile `p` (0 < p ≤ 1) of `values` (NaN sorts last); `None` if empty.
pub fn percentile(values: &[f64], p: f64) -> Option<f64> {
    percentiles(values, [p]).map(|[v]| v)
}

/// The nearest-rank percentiles `ps` of `values` (one sort for all of them); `None` if empty.
pub fn percentiles<const N: usize>(values: &[f64], ps: [f64; N]) -> Option<[f64; N]> {
    if values.is_empty() {
        return None;
    }
    let mut v = values.to_vec();
    // Elements that compare equal under total_cmp have the same bits: unstable is exact.
    v.sort_unstable_by(f64::total_cmp);
    Some(ps.map(|p| {
        let rank = (p * v.len() as f64).ceil().max(1.0) as usize;
        v[rank.min(v.len()) - 1]
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles() {
        let v: Vec<f64> = (1..=10).rev().map(f64::from).collect();
        assert_eq!(percentile(&v, 0.5), Some(5.0));
        assert_eq!(percentile(&v, 0.9), Some(9.0));
        assert_eq!(percentile(&v, 1.0), Some(10.0));
        assert_eq!(percentile(&[3.0], 0.5), Some(3.0));
        assert_eq!(percentile(&[1.0, f64::INFINITY], 0.9), Some(f64::INFINITY));
        assert_eq!(percentile(&[], 0.5), None);
        assert_eq!(percentiles(&v, [0.5, 0.9, 1.0]), Some([5.0, 9.0, 10.0]));
    }

    fn row(t: f64, y: f64, f: f64, fd: f64) -> Sample {
        Sample {
            t,
            y,
            z: 1.0,
            F: f,
            F_d: fd,
            ..Sample::default()
        }
    }

    #[test]
    fn success_needs_every_window_in_its_band_and_no_divergence() {
        let cfg = MetricsConfig::default();
        let reference = [0.0, 1.0, 1.0];
        let run = |rows: &[Sample]| {
            let mut a = Accumulator::new(&cfg, reference);
            rows.iter().for_each(|r| a.push(r));
            a.finish()
        };
        let good = run(&[row(5.0, 1.01, 0.0, 0.0), row(25.0, 1.0, 5.1, 5.0)]);
        assert!(good.success(), "{good:?}");
        assert!((good.force_error - 0.1).abs() < 1e-12);
        // 2.5 cm off in the approach window: ρ = 0.125 > 0.1.
        let far = run(&[row(5.0, 1.025, 0.0, 0.0), row(25.0, 1.0, 5.0, 5.0)]);
        assert!(!far.success() && (far.rho_approach - 0.125).abs() < 1e-12);
        // Off before 3 s does not count.
        assert!(run(&[row(1.0, 3.0, 0.0, 0.0)]).success());
        // Force 6 % off in the late stable window.
        let force = run(&[row(30.0, 1.0, 5.3, 5.0)]);
        assert!(!force.success() && !force.force_in_band);
        // A NaN force fails.
        assert!(!run(&[row(30.0, 1.0, f64::NAN, 5.0)]).success());
        let mut a = Accumulator::new(&cfg, reference);
        a.push(&row(5.0, 1.0, 0.0, 0.0));
        a.diverged(6.0);
        let d = a.finish();
        assert!(!d.success() && d.position_error.is_infinite());
    }
}
