//! The metrics of MODEL.md §8 computed while a run is produced: [`MetricsStream`] takes one
//! row at a time and holds only running maxima, sums and a bounded history, so memory does not
//! grow with the run and the cost per row is constant.
//!
//! Every quantity is folded in the same order as the whole-run definitions of
//! [`crate::metrics`] (running `max`, sequential sums from −0.0 like `Iterator::sum`), so the
//! result is bit for bit the one a pass over the stored rows gives; the test
//! `controller/tests/metrics_stream.rs` checks this against the brute-force definitions on
//! the paper and wall runs of every controller.
//!
//! The estimation delay (`best_delay`) is a bounded-lag least-squares fit
//! ([`crate::delay_fit`]): for each whole-sample lag τ ≤ `max_delay` it keeps the running sum of
//! (est(t) − truth(t − τ))² over the late stable window, with the last `max_delay / h` truth
//! values; rows are added in batches, a block of lags at a time held in registers. The
//! brute-force search it replaces summed every lag over the whole window afterwards, one
//! dependent addition at a time, and needed the whole run in memory.

use crate::contact_metrics::ContactMetrics;
use crate::delay_fit::DelayFit;
use crate::metrics::config::MetricsConfig;
use crate::metrics::report::{
    Figure10, ForceMetrics, Metrics, ObserverMetrics, PerStage, SettleTimes,
};
use crate::sample::Sample;
use amsim_plant::maths;

/// A half-open time window `[start, end)`.
#[derive(Debug, Clone, Copy)]
struct Window(f64, f64);

impl Window {
    fn contains(self, t: f64) -> bool {
        t >= self.0 && t < self.1
    }
}

/// max of a value over a window, from 0 (`fold(0.0, f64::max)`).
#[derive(Debug, Clone, Copy)]
struct MaxIn {
    w: Window,
    v: f64,
    /// Whether a row lay in the window (a window the run never reached has no value).
    reached: bool,
}

impl MaxIn {
    fn new(w: Window) -> Self {
        Self {
            w,
            v: 0.0,
            reached: false,
        }
    }
    #[inline]
    fn push(&mut self, t: f64, v: f64) {
        if self.w.contains(t) {
            self.v = self.v.max(v);
            self.reached = true;
        }
    }
    /// The maximum, `None` if no row lay in the window.
    fn get(&self) -> Option<f64> {
        self.reached.then_some(self.v)
    }
}

/// Running minimum and maximum over a window (half their difference is the "stability").
#[derive(Debug, Clone, Copy)]
struct RangeIn {
    w: Window,
    lo: f64,
    hi: f64,
    reached: bool,
}

impl RangeIn {
    fn new(w: Window) -> Self {
        Self {
            w,
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
            reached: false,
        }
    }
    #[inline]
    fn push(&mut self, t: f64, v: f64) {
        if self.w.contains(t) {
            self.lo = self.lo.min(v);
            self.hi = self.hi.max(v);
            self.reached = true;
        }
    }
    /// Half the peak-to-peak, `None` if no row lay in the window (0 if a value was NaN).
    fn half_peak_to_peak(&self) -> Option<f64> {
        if !self.reached {
            None
        } else if self.lo.is_finite() && self.hi.is_finite() {
            Some(0.5 * (self.hi - self.lo))
        } else {
            Some(0.0)
        }
    }
}

/// The time of the first row after the last "bad" row (the first row if none was bad; `None`
/// if the last row was bad or there was no row).
#[derive(Debug, Clone, Copy, Default)]
struct FirstAfterLast {
    first: Option<f64>,
    any_bad: bool,
    after: Option<f64>,
}

impl FirstAfterLast {
    #[inline]
    fn push(&mut self, t: f64, bad: bool) {
        if self.first.is_none() {
            self.first = Some(t);
        }
        if bad {
            self.any_bad = true;
            self.after = None;
        } else if self.any_bad && self.after.is_none() {
            self.after = Some(t);
        }
    }
    fn result(&self) -> Option<f64> {
        if self.any_bad {
            self.after
        } else {
            self.first
        }
    }
}

/// Whether `err` is outside `band` (NaN counts as outside).
fn out_of_band(err: f64, band: f64) -> bool {
    err.is_nan() || err > band
}

/// The contact metrics' running parts ([`crate::contact_metrics::compute`]).
#[derive(Debug, Clone)]
struct ContactStream {
    window: Window,
    any_reading: bool,
    first_touch: Option<f64>,
    peak_contact: f64,
    max_error_measured: f64,
    max_error_true: f64,
    max_error_estimate: f64,
    sum_sq_error_measured: f64,
    sum_bias: f64,
    max_estimate_vs_true: f64,
    max_relative_error_measured: f64,
    in_window: u64,
    samples_without_contact: u64,
}

impl ContactStream {
    fn new([a, b]: [f64; 2]) -> Self {
        Self {
            window: Window(a, b),
            any_reading: false,
            first_touch: None,
            peak_contact: 0.0,
            max_error_measured: 0.0,
            max_error_true: 0.0,
            max_error_estimate: 0.0,
            sum_sq_error_measured: -0.0,
            sum_bias: -0.0,
            max_estimate_vs_true: 0.0,
            max_relative_error_measured: 0.0,
            in_window: 0,
            samples_without_contact: 0,
        }
    }

    #[inline]
    fn push(&mut self, r: &Sample) {
        if !(r.F_contact == 0.0 && r.F_meas == 0.0) {
            self.any_reading = true;
        }
        if self.first_touch.is_none() && r.F_contact > 0.0 {
            self.first_touch = Some(r.t);
        }
        self.peak_contact = self.peak_contact.max(r.F_contact);
        if !self.window.contains(r.t) {
            return;
        }
        self.in_window += 1;
        self.max_error_measured = self.max_error_measured.max((r.F_meas - r.F_d).abs());
        self.max_error_true = self.max_error_true.max((r.F_contact - r.F_d).abs());
        self.max_error_estimate = self.max_error_estimate.max((r.F - r.F_d).abs());
        self.sum_sq_error_measured += maths::powi(r.F_meas - r.F_d, 2);
        self.sum_bias += r.F - r.F_contact;
        self.max_estimate_vs_true = self.max_estimate_vs_true.max((r.F - r.F_contact).abs());
        let rel = if r.F_d == 0.0 {
            0.0
        } else {
            ((r.F_meas - r.F_d) / r.F_d).abs()
        };
        self.max_relative_error_measured = self.max_relative_error_measured.max(rel);
        if r.F_contact <= 0.0 {
            self.samples_without_contact += 1;
        }
    }

    fn finish(&self) -> Option<ContactMetrics> {
        if !self.any_reading {
            return None;
        }
        let n = self.in_window.max(1) as f64;
        Some(ContactMetrics {
            window: [self.window.0, self.window.1],
            first_touch: self.first_touch,
            peak_contact: self.peak_contact,
            max_error_measured: self.max_error_measured,
            max_error_true: self.max_error_true,
            max_error_estimate: self.max_error_estimate,
            rms_error_measured: (self.sum_sq_error_measured / n).sqrt(),
            estimate_bias: self.sum_bias / n,
            max_estimate_vs_true: self.max_estimate_vs_true,
            max_relative_error_measured: self.max_relative_error_measured,
            samples_without_contact: self.samples_without_contact,
        })
    }
}

/// Settle accumulators of one band: x, y, z and the 3-D norm.
#[derive(Debug, Clone, Copy)]
struct SettleStream {
    band: f64,
    channels: [FirstAfterLast; 4],
}

/// A window's maxima (stage windows: approach, tracking, stable, late stable).
#[derive(Debug, Clone, Copy)]
struct Stages {
    approach: MaxIn,
    tracking: MaxIn,
    stable: MaxIn,
    stable_late: MaxIn,
}

impl Stages {
    fn new(cfg: &MetricsConfig) -> Self {
        Self {
            approach: MaxIn::new(Window(cfg.approach_start, cfg.tracking_start)),
            tracking: MaxIn::new(Window(cfg.tracking_start, cfg.stable_start)),
            stable: MaxIn::new(Window(cfg.stable_start, f64::INFINITY)),
            stable_late: MaxIn::new(Window(cfg.stable_late_start, f64::INFINITY)),
        }
    }
    #[inline]
    fn push(&mut self, t: f64, v: f64) {
        self.approach.push(t, v);
        self.tracking.push(t, v);
        self.stable.push(t, v);
        self.stable_late.push(t, v);
    }
}

/// The metrics of one run, accumulated row by row ([`Self::push`]) and read at the end
/// ([`Self::finish`]). Equal bit for bit to [`crate::metrics::compute`] over the same rows.
///
/// The stable windows end at the run's end (last row + h), which every row is before; memory
/// is constant: for each of the six delay fits, `max_delay / h + 1` sums and a truth history
/// of twice that (at least `max_delay / h` + 64 values).
#[derive(Debug, Clone)]
pub struct MetricsStream {
    cfg: MetricsConfig,
    ref_pos: [f64; 3],
    h: f64,
    last_t: Option<f64>,
    settle: Vec<SettleStream>,
    rho_3d_approach: MaxIn,
    rho_yz: Stages,
    force_settle: FirstAfterLast,
    force_err: Stages,
    ey: Stages,
    y_range: [RangeIn; 4],
    d_err: [Stages; 3],
    l_err: [Stages; 3],
    delay_d: [DelayFit; 3],
    delay_l: [DelayFit; 3],
    contact: ContactStream,
}

impl MetricsStream {
    /// An empty accumulator for a run with sample period `h` and position references
    /// `ref_pos` = (x_d, y_d, z_d).
    pub fn new(cfg: &MetricsConfig, ref_pos: [f64; 3], h: f64) -> Self {
        // A lag count that fits in memory whatever the (validated, finite) settings: at most
        // the whole run would be searched anyway, and 10⁶ lags is 24 MB per channel.
        let lags_f = (cfg.max_delay / h).round();
        let lags = if lags_f.is_finite() && lags_f > 0.0 {
            lags_f.min(1e6) as usize
        } else {
            0
        };
        let fit = || DelayFit::new(cfg.stable_late_start, lags);
        let stages = Stages::new(cfg);
        Self {
            cfg: cfg.clone(),
            ref_pos,
            h,
            last_t: None,
            settle: cfg
                .settle_bands
                .iter()
                .map(|&band| SettleStream {
                    band,
                    channels: [FirstAfterLast::default(); 4],
                })
                .collect(),
            rho_3d_approach: stages.approach,
            rho_yz: stages,
            force_settle: FirstAfterLast::default(),
            force_err: stages,
            ey: stages,
            y_range: [
                RangeIn::new(Window(cfg.approach_start, cfg.tracking_start)),
                RangeIn::new(Window(cfg.tracking_start, cfg.stable_start)),
                RangeIn::new(Window(cfg.stable_start, f64::INFINITY)),
                RangeIn::new(Window(cfg.stable_late_start, f64::INFINITY)),
            ],
            d_err: [stages; 3],
            l_err: [stages; 3],
            delay_d: [fit(), fit(), fit()],
            delay_l: [fit(), fit(), fit()],
            contact: ContactStream::new(cfg.contact_window),
        }
    }

    /// Fold in the next row (rows in time order).
    #[inline]
    pub fn push(&mut self, r: &Sample) {
        let t = r.t;
        self.last_t = Some(t);
        let [xd, yd, zd] = self.ref_pos;
        let e3 =
            (maths::powi(r.x - xd, 2) + maths::powi(r.y - yd, 2) + maths::powi(r.z - zd, 2)).sqrt();
        let eyz = (maths::powi(r.y - yd, 2) + maths::powi(r.z - zd, 2)).sqrt();
        let ey = (r.y - yd).abs();
        if t < self.cfg.tracking_start {
            let errs = [(r.x - xd).abs(), ey, (r.z - zd).abs(), e3];
            for s in &mut self.settle {
                for (c, e) in s.channels.iter_mut().zip(errs) {
                    c.push(t, out_of_band(e, s.band));
                }
            }
        }
        self.rho_3d_approach.push(t, e3);
        self.rho_yz.push(t, eyz);

        let ferr = (r.F - r.F_d).abs();
        if t >= self.cfg.tracking_start {
            self.force_settle
                .push(t, out_of_band(ferr, self.cfg.force_tolerance * r.F_d.abs()));
        }
        self.force_err.push(t, ferr);
        self.ey.push(t, ey);
        for y in &mut self.y_range {
            y.push(t, r.y);
        }

        let d = [
            (r.Dhat_x_m, r.Dx_m),
            (r.Dhat_y_m, r.Dy_m),
            (r.Dhat_z_m, r.Dz_m),
        ];
        let l = [
            (r.Lhat_phi, r.L_phi),
            (r.Lhat_theta, r.L_theta),
            (r.Lhat_psi, r.L_psi),
        ];
        for (i, (e, tr)) in d.into_iter().enumerate() {
            self.d_err[i].push(t, (e - tr).abs());
            self.delay_d[i].push(t, e, tr);
        }
        for (i, (e, tr)) in l.into_iter().enumerate() {
            self.l_err[i].push(t, (e - tr).abs());
            self.delay_l[i].push(t, e, tr);
        }
        self.contact.push(r);
    }

    /// The metrics of the rows pushed so far.
    pub fn finish(&self) -> Metrics {
        let l = self.cfg.arm_length;
        let settle: Vec<SettleTimes> = self
            .settle
            .iter()
            .map(|s| SettleTimes {
                band: s.band,
                x: s.channels[0].result(),
                y: s.channels[1].result(),
                z: s.channels[2].result(),
                xyz: s.channels[3].result(),
            })
            .collect();
        let rho_max = PerStage {
            approach: self.rho_3d_approach.get().map(|v| v / l),
            tracking: self.rho_yz.tracking.get().map(|v| v / l),
            stable: self.rho_yz.stable.get().map(|v| v / l),
            stable_late: self.rho_yz.stable_late.get().map(|v| v / l),
        };
        let force = ForceMetrics {
            settle_time: self.force_settle.result(),
            max_error_tracking: self.force_err.tracking.get(),
            max_error_stable: self.force_err.stable.get(),
            max_error_stable_late: self.force_err.stable_late.get(),
        };
        // The mean of three window values; `None` unless all three windows were reached.
        let mean3 = |a: Option<f64>, b: Option<f64>, c: Option<f64>| Some((a? + b? + c?) / 3.0);
        let (aa, at) = (self.ey.approach.get(), self.ey.tracking.get());
        let [ya, yt, ys, ysl] = self.y_range.map(|r| r.half_peak_to_peak());
        let figure10_y = Figure10 {
            convergence: settle.first().and_then(|s| s.y),
            anti_interference: mean3(aa, at, self.ey.stable.get()),
            anti_interference_late: mean3(aa, at, self.ey.stable_late.get()),
            stability: mean3(ya, yt, ys),
            stability_late: mean3(ya, yt, ysl),
        };
        let h = self.h;
        // Per-channel values over one window (all channels share it): `None` if never reached.
        let channels = |s: &[Stages; 3], pick: fn(&Stages) -> MaxIn| {
            pick(&s[0]).reached.then(|| s.map(|c| pick(&c).v))
        };
        let fitted = |f: &[DelayFit; 3]| {
            f[0].reached()
                .then(|| std::array::from_fn(|i| f[i].delay(h)))
        };
        let observer = ObserverMetrics {
            max_error_d_stable: channels(&self.d_err, |s| s.stable),
            max_error_d_stable_late: channels(&self.d_err, |s| s.stable_late),
            max_error_l_stable: channels(&self.l_err, |s| s.stable),
            max_error_l_stable_late: channels(&self.l_err, |s| s.stable_late),
            delay_d: fitted(&self.delay_d),
            delay_l: fitted(&self.delay_l),
        };
        Metrics {
            settle,
            rho_max,
            force,
            figure10_y,
            observer,
            contact: self.contact.finish(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_after_last_matches_its_definition() {
        let run = |bad: &[bool]| {
            let mut f = FirstAfterLast::default();
            for (i, &b) in bad.iter().enumerate() {
                f.push(i as f64, b);
            }
            f.result()
        };
        assert_eq!(run(&[]), None);
        assert_eq!(run(&[false, false]), Some(0.0));
        assert_eq!(run(&[true, false, true, false, false]), Some(3.0));
        assert_eq!(run(&[false, true]), None);
    }
}
