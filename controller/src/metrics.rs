//! Per-run metrics (MODEL.md §8): settle times, position accuracy ρ, force accuracy,
//! Figure 10's three indices on y, and observer accuracy and delay.

use crate::maths;
use crate::sample::Sample;
use amsim_plant::validate;
use serde::{Deserialize, Serialize};

/// Metric settings (stage windows, bands, tolerances).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MetricsConfig {
    /// Effective arm length L beyond the body, m (ρ = ‖error‖ / L).
    #[serde(deserialize_with = "validate::positive")]
    pub arm_length: f64,
    /// Settle bands, m (each finite and > 0).
    #[serde(deserialize_with = "validate::positive_list")]
    pub settle_bands: Vec<f64>,
    /// Relative force tolerance (0.05 = ±5 %).
    #[serde(deserialize_with = "validate::positive")]
    pub force_tolerance: f64,
    /// Start of the approach window (after the initial transient), s.
    #[serde(deserialize_with = "validate::non_negative")]
    pub approach_start: f64,
    /// Start of the tracking stage = end of the approach stage, s.
    #[serde(deserialize_with = "validate::non_negative")]
    pub tracking_start: f64,
    /// Start of the stable stage, s.
    #[serde(deserialize_with = "validate::non_negative")]
    pub stable_start: f64,
    /// Start of the late stable window (after the disturbance jump settles), s.
    #[serde(deserialize_with = "validate::non_negative")]
    pub stable_late_start: f64,
    /// Longest estimation delay searched, s.
    #[serde(deserialize_with = "validate::non_negative")]
    pub max_delay: f64,
    /// Force-regulation window `[start, end)` of the contact metrics (runs with a contact
    /// surface only), s.
    pub contact_window: [f64; 2],
}

impl Default for MetricsConfig {
    fn default() -> Self {
        Self {
            arm_length: 0.2,
            settle_bands: vec![0.02, 0.05],
            force_tolerance: 0.05,
            approach_start: 3.0,
            tracking_start: 10.0,
            stable_start: 20.0,
            stable_late_start: 21.0,
            max_delay: 0.5,
            contact_window: [20.0, 50.0],
        }
    }
}

/// Settle times for one band (None: never settled before the approach stage ended).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SettleTimes {
    /// Band, m.
    pub band: f64,
    /// x channel, s.
    pub x: Option<f64>,
    /// y channel, s.
    pub y: Option<f64>,
    /// z channel, s.
    pub z: Option<f64>,
    /// 3-D error norm, s.
    pub xyz: Option<f64>,
}

/// A value per stage window; `None` (`null` in `metrics.json`, "—" in tables) for a window
/// that the run never reached (a short run, or one that diverged before it).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct PerStage {
    /// Approach window (approach_start … tracking_start).
    pub approach: Option<f64>,
    /// Tracking stage.
    pub tracking: Option<f64>,
    /// Stable stage.
    pub stable: Option<f64>,
    /// Late stable window.
    pub stable_late: Option<f64>,
}

/// Force-regulation metrics (window maxima `None` for a window never reached).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ForceMetrics {
    /// First t ≥ tracking_start after which |F − F_d| ≤ tol·|F_d| to the end.
    pub settle_time: Option<f64>,
    /// max |F − F_d| in the tracking stage, N.
    pub max_error_tracking: Option<f64>,
    /// max |F − F_d| in the stable stage, N.
    pub max_error_stable: Option<f64>,
    /// max |F − F_d| in the late stable window, N.
    pub max_error_stable_late: Option<f64>,
}

/// Figure 10's indices on y (each `None` unless the run reached every window it averages).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Figure10 {
    /// Convergence: settle time of y in the first band, s.
    pub convergence: Option<f64>,
    /// Anti-interference: mean over approach/tracking/stable of max |e_y|, m.
    pub anti_interference: Option<f64>,
    /// The same with the late stable window.
    pub anti_interference_late: Option<f64>,
    /// Stability: mean over the stages of half the peak-to-peak of y, m.
    pub stability: Option<f64>,
    /// The same with the late stable window.
    pub stability_late: Option<f64>,
}

/// Observer accuracy (each `None` for a window never reached).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObserverMetrics {
    /// max |D̂/m − D/m| per position channel in the stable stage, m/s².
    pub max_error_d_stable: Option<[f64; 3]>,
    /// The same in the late stable window.
    pub max_error_d_stable_late: Option<[f64; 3]>,
    /// max |L̂ − L| per attitude channel in the stable stage, rad/s².
    pub max_error_l_stable: Option<[f64; 3]>,
    /// The same in the late stable window.
    pub max_error_l_stable_late: Option<[f64; 3]>,
    /// Best-fit delay of D̂/m behind D/m (late stable window), s.
    pub delay_d: Option<[f64; 3]>,
    /// Best-fit delay of L̂ behind L (late stable window), s.
    pub delay_l: Option<[f64; 3]>,
}

/// Every metric of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// Settle times, one entry per band.
    pub settle: Vec<SettleTimes>,
    /// max ρ per stage (3-D before tracking_start, y–z after).
    pub rho_max: PerStage,
    /// Force regulation.
    pub force: ForceMetrics,
    /// Figure 10 on y.
    pub figure10_y: Figure10,
    /// Observers.
    pub observer: ObserverMetrics,
    /// Force against a real surface (`None` without a contact surface).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact: Option<crate::contact_metrics::ContactMetrics>,
}

struct Windows {
    approach: (f64, f64),
    tracking: (f64, f64),
    stable: (f64, f64),
    stable_late: (f64, f64),
}

fn in_window(t: f64, w: (f64, f64)) -> bool {
    t >= w.0 && t < w.1
}

/// Whether any row lies in `w` (a window the run reached).
fn reached(rows: &[Sample], w: (f64, f64)) -> bool {
    rows.iter().any(|r| in_window(r.t, w))
}

/// The maximum of `f` over the rows in `w`; `None` if no row is in `w`.
fn max_over<F: Fn(&Sample) -> f64>(rows: &[Sample], w: (f64, f64), f: F) -> Option<f64> {
    reached(rows, w).then(|| {
        rows.iter()
            .filter(|r| in_window(r.t, w))
            .map(f)
            .fold(0.0, f64::max)
    })
}

/// Half the peak-to-peak of `f` over the rows in `w`; `None` if no row is in `w`.
fn half_peak_to_peak<F: Fn(&Sample) -> f64>(rows: &[Sample], w: (f64, f64), f: F) -> Option<f64> {
    let (lo, hi) = rows
        .iter()
        .filter(|r| in_window(r.t, w))
        .map(f)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !reached(rows, w) {
        None
    } else if lo.is_finite() && hi.is_finite() {
        Some(0.5 * (hi - lo))
    } else {
        Some(0.0)
    }
}

/// The mean of three window values; `None` unless all three windows were reached.
fn mean3(a: Option<f64>, b: Option<f64>, c: Option<f64>) -> Option<f64> {
    Some((a? + b? + c?) / 3.0)
}

/// A per-channel value over a window, `None` if the window was never reached.
fn per_channel(
    rows: &[Sample],
    w: (f64, f64),
    f: impl Fn(usize) -> f64 + Copy,
) -> Option<[f64; 3]> {
    reached(rows, w).then(|| [0, 1, 2].map(f))
}

/// Whether `err` is outside `band` (NaN counts as outside).
fn out_of_band(err: f64, band: f64) -> bool {
    err.is_nan() || err > band
}

/// First time after which `err ≤ band` holds for every sample with t < `end`.
fn settle_time<F: Fn(&Sample) -> f64>(rows: &[Sample], end: f64, band: f64, err: F) -> Option<f64> {
    let within: Vec<&Sample> = rows.iter().filter(|r| r.t < end).collect();
    first_after_last(&within, |r| out_of_band(err(r), band))
}

/// The time of the first row after the last row where `bad` holds (the first row if it never
/// holds; `None` if it holds at the last row).
fn first_after_last(rows: &[&Sample], bad: impl Fn(&Sample) -> bool) -> Option<f64> {
    match rows.iter().rposition(|r| bad(r)) {
        None => rows.first().map(|r| r.t),
        Some(i) => rows.get(i + 1).map(|r| r.t),
    }
}

/// Delay τ in [0, max] (whole samples) minimising the RMS of est(t) − truth(t − τ) over `w`.
fn best_delay(
    rows: &[Sample],
    w: (f64, f64),
    h: f64,
    max: f64,
    est: impl Fn(&Sample) -> f64,
    truth: impl Fn(&Sample) -> f64,
) -> f64 {
    let Some(first) = rows.iter().position(|r| in_window(r.t, w)) else {
        return 0.0;
    };
    let last = rows
        .iter()
        .rposition(|r| in_window(r.t, w))
        .unwrap_or(first);
    let max_shift = ((max / h).round() as usize).min(first);
    let e: Vec<f64> = rows[first..=last].iter().map(est).collect();
    let tr: Vec<f64> = rows[first - max_shift..=last].iter().map(truth).collect();
    let mut best = (f64::INFINITY, 0usize);
    for shift in 0..=max_shift {
        // truth(t_i − shift·h) for i in the window is tr[i − first + max_shift − shift].
        let t = &tr[max_shift - shift..max_shift - shift + e.len()];
        let sse: f64 = e.iter().zip(t).map(|(a, b)| (a - b) * (a - b)).sum();
        if sse < best.0 {
            best = (sse, shift);
        }
    }
    best.1 as f64 * h
}

/// Compute every metric of `rows` (one run) with the references `ref_pos` = (x_d, y_d, z_d).
pub fn compute(rows: &[Sample], cfg: &MetricsConfig, ref_pos: [f64; 3], h: f64) -> Metrics {
    let end = rows.last().map_or(0.0, |r| r.t) + h;
    let win = Windows {
        approach: (cfg.approach_start, cfg.tracking_start),
        tracking: (cfg.tracking_start, cfg.stable_start),
        stable: (cfg.stable_start, end),
        stable_late: (cfg.stable_late_start, end),
    };
    let [xd, yd, zd] = ref_pos;
    let ex = |r: &Sample| (r.x - xd).abs();
    let ey = |r: &Sample| (r.y - yd).abs();
    let ez = |r: &Sample| (r.z - zd).abs();
    let e3 = |r: &Sample| {
        (maths::powi(r.x - xd, 2) + maths::powi(r.y - yd, 2) + maths::powi(r.z - zd, 2)).sqrt()
    };
    let eyz = |r: &Sample| (maths::powi(r.y - yd, 2) + maths::powi(r.z - zd, 2)).sqrt();
    let settle = cfg
        .settle_bands
        .iter()
        .map(|&band| SettleTimes {
            band,
            x: settle_time(rows, cfg.tracking_start, band, ex),
            y: settle_time(rows, cfg.tracking_start, band, ey),
            z: settle_time(rows, cfg.tracking_start, band, ez),
            xyz: settle_time(rows, cfg.tracking_start, band, e3),
        })
        .collect::<Vec<_>>();
    let l = cfg.arm_length;
    let rho_max = PerStage {
        approach: max_over(rows, win.approach, e3).map(|v| v / l),
        tracking: max_over(rows, win.tracking, eyz).map(|v| v / l),
        stable: max_over(rows, win.stable, eyz).map(|v| v / l),
        stable_late: max_over(rows, win.stable_late, eyz).map(|v| v / l),
    };

    let ferr = |r: &Sample| (r.F - r.F_d).abs();
    let force_rows: Vec<&Sample> = rows.iter().filter(|r| r.t >= cfg.tracking_start).collect();
    let force_settle = first_after_last(&force_rows, |r| {
        out_of_band(ferr(r), cfg.force_tolerance * r.F_d.abs())
    });
    let force = ForceMetrics {
        settle_time: force_settle,
        max_error_tracking: max_over(rows, win.tracking, ferr),
        max_error_stable: max_over(rows, win.stable, ferr),
        max_error_stable_late: max_over(rows, win.stable_late, ferr),
    };

    let y = |r: &Sample| r.y;
    let aa = max_over(rows, win.approach, ey);
    let at = max_over(rows, win.tracking, ey);
    let figure10_y = Figure10 {
        convergence: settle.first().and_then(|s| s.y),
        anti_interference: mean3(aa, at, max_over(rows, win.stable, ey)),
        anti_interference_late: mean3(aa, at, max_over(rows, win.stable_late, ey)),
        stability: mean3(
            half_peak_to_peak(rows, win.approach, y),
            half_peak_to_peak(rows, win.tracking, y),
            half_peak_to_peak(rows, win.stable, y),
        ),
        stability_late: mean3(
            half_peak_to_peak(rows, win.approach, y),
            half_peak_to_peak(rows, win.tracking, y),
            half_peak_to_peak(rows, win.stable_late, y),
        ),
    };

    type Pick = fn(&Sample) -> f64;
    let d_pairs: [(Pick, Pick); 3] = [
        (|r| r.Dhat_x_m, |r| r.Dx_m),
        (|r| r.Dhat_y_m, |r| r.Dy_m),
        (|r| r.Dhat_z_m, |r| r.Dz_m),
    ];
    let l_pairs: [(Pick, Pick); 3] = [
        (|r| r.Lhat_phi, |r| r.L_phi),
        (|r| r.Lhat_theta, |r| r.L_theta),
        (|r| r.Lhat_psi, |r| r.L_psi),
    ];
    let max_err = |pairs: &[(Pick, Pick); 3], w| {
        per_channel(rows, w, |i| {
            let (e, t) = pairs[i];
            max_over(rows, w, |r| (e(r) - t(r)).abs()).unwrap_or(0.0)
        })
    };
    let delay = |pairs: &[(Pick, Pick); 3]| {
        per_channel(rows, win.stable_late, |i| {
            let (e, t) = pairs[i];
            best_delay(rows, win.stable_late, h, cfg.max_delay, e, t)
        })
    };
    let observer = ObserverMetrics {
        max_error_d_stable: max_err(&d_pairs, win.stable),
        max_error_d_stable_late: max_err(&d_pairs, win.stable_late),
        max_error_l_stable: max_err(&l_pairs, win.stable),
        max_error_l_stable_late: max_err(&l_pairs, win.stable_late),
        delay_d: delay(&d_pairs),
        delay_l: delay(&l_pairs),
    };

    Metrics {
        settle,
        rho_max,
        force,
        figure10_y,
        observer,
        contact: crate::contact_metrics::compute(rows, cfg.contact_window),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows_from(f: impl Fn(f64) -> Sample, n: usize, h: f64) -> Vec<Sample> {
        (0..n).map(|k| f(k as f64 * h)).collect()
    }

    #[test]
    fn settle_time_is_the_first_instant_after_the_last_excursion() {
        let h = 0.01;
        // y error = e^{-t}: within 0.05 from t = ln 20 ≈ 2.9957 on.
        let rows = rows_from(
            |t| Sample {
                t,
                y: 1.0 + maths::exp(-t),
                z: 1.0,
                ..Default::default()
            },
            1500,
            h,
        );
        let m = compute(&rows, &MetricsConfig::default(), [0.0, 1.0, 1.0], h);
        let s = m.settle[1].y.unwrap();
        assert!((s - 3.0).abs() < 1e-9, "{s}");
        assert_eq!(m.settle[1].z, Some(0.0));
        assert_eq!(m.settle[1].x, Some(0.0));
    }

    #[test]
    fn best_delay_recovers_a_known_lag() {
        let h = 0.001;
        let lag = 0.137;
        let rows = rows_from(
            |t| Sample {
                t,
                Dz_m: maths::sin(t),
                Dhat_z_m: maths::sin(t - lag),
                ..Default::default()
            },
            30_000,
            h,
        );
        let m = compute(&rows, &MetricsConfig::default(), [0.0; 3], h);
        let delay = m.observer.delay_d.expect("window reached")[2];
        assert!((delay - lag).abs() < 1.5e-3, "{delay}");
    }

    #[test]
    fn force_settle_requires_the_band_until_the_end() {
        let h = 0.01;
        let rows = rows_from(
            |t| {
                let fd = if t >= 10.0 { 0.5 * (t - 10.0) } else { 0.0 };
                let f = if t < 12.0 { fd + 0.2 } else { fd * 1.01 };
                Sample {
                    t,
                    F: f,
                    F_d: fd,
                    ..Default::default()
                }
            },
            3000,
            h,
        );
        let m = compute(&rows, &MetricsConfig::default(), [0.0; 3], h);
        assert!((m.force.settle_time.unwrap() - 12.0).abs() < 1e-9);
    }

    #[test]
    fn windows_the_run_never_reached_are_none_not_zero() {
        // 5 s of rows: the approach window (3-10 s) is reached, tracking (10-20 s) and the
        // stable stages (from 20 s) are not.
        let h = 0.01;
        let rows = rows_from(
            |t| Sample {
                t,
                y: 1.3,
                z: 1.0,
                ..Default::default()
            },
            500,
            h,
        );
        let m = compute(&rows, &MetricsConfig::default(), [0.0, 1.0, 1.0], h);
        let rho = m.rho_max.approach.expect("approach reached");
        assert!((rho - 0.3 / 0.2).abs() < 1e-12, "{rho}");
        assert_eq!(m.rho_max.tracking, None);
        assert_eq!(m.rho_max.stable, None);
        assert_eq!(m.rho_max.stable_late, None);
        assert_eq!(m.force.max_error_tracking, None);
        assert_eq!(m.force.max_error_stable_late, None);
        assert_eq!(m.figure10_y.anti_interference, None);
        assert_eq!(m.figure10_y.stability_late, None);
        assert_eq!(m.observer.max_error_d_stable_late, None);
        assert_eq!(m.observer.delay_l, None);
        let json = serde_json::to_value(&m).unwrap();
        assert!(json["rho_max"]["stable"].is_null(), "{json}");
        assert!(json["observer"]["delay_d"].is_null(), "{json}");
    }

    #[test]
    fn settle_bands_must_be_finite_and_positive() {
        for bad in ["[nan]", "[0.0]", "[-0.02]", "[0.02, inf]"] {
            let text = format!("settle_bands = {bad}");
            let e = toml::from_str::<MetricsConfig>(&text).unwrap_err();
            assert!(e.to_string().contains("settle_bands"), "{bad}: {e}");
        }
        let ok: MetricsConfig = toml::from_str("settle_bands = [0.01, 0.1]").unwrap();
        assert_eq!(ok.settle_bands, vec![0.01, 0.1]);
    }
}
