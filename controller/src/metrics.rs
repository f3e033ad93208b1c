//! Per-run metrics (MODEL.md §8): settle times, position accuracy ρ, force accuracy,
//! Figure 10's three indices on y, and observer accuracy and delay.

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

/// Compute every metric of `rows` (one run) with the references `ref_pos` = (x_d, y_d, z_d).
///
/// One pass with [`crate::metrics_stream::MetricsStream`] (which a streaming run feeds row by
/// row instead): O(rows × max_delay / h) time, memory independent of the run's length.
pub fn compute(rows: &[Sample], cfg: &MetricsConfig, ref_pos: [f64; 3], h: f64) -> Metrics {
    let mut m = crate::metrics_stream::MetricsStream::new(cfg, ref_pos, h);
    for r in rows {
        m.push(r);
    }
    m.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use amsim_plant::maths;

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
