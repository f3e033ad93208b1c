//! Per-run metrics (MODEL.md §8): settle times, position accuracy ρ, force accuracy,
//! Figure 10's three indices on y, and observer accuracy and delay.

//!
//! The settings are in [`config`], the results in [`report`] (both re-exported here), and the
//! computation in [`crate::metrics_stream`], which reads only those two: no module cycle.

pub mod config;
pub mod report;

pub use config::MetricsConfig;
pub use report::{Figure10, ForceMetrics, Metrics, ObserverMetrics, PerStage, SettleTimes};

use crate::sample::Sample;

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
