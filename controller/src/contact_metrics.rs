//! Contact metrics of a run against a real surface (MODEL.md §11.6): how well the measured
//! force F_meas, the true force F_contact and the paper's estimate F = m g tan θ hold F_d in
//! the regulation window, and how far the estimate is from the true force.

use crate::sample::Sample;
use amsim_plant::maths;
use serde::Serialize;

/// Contact metrics over the window `[start, end)` of `[metrics] contact_window`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactMetrics {
    /// The window, s.
    pub window: [f64; 2],
    /// First time the tool tip touched the surface (F_contact > 0), s.
    pub first_touch: Option<f64>,
    /// Largest true normal force of the run (impact peak), N.
    pub peak_contact: f64,
    /// max |F_meas − F_d| in the window, N.
    pub max_error_measured: f64,
    /// max |F_contact − F_d| in the window, N.
    pub max_error_true: f64,
    /// max |F − F_d| (the estimate) in the window, N.
    pub max_error_estimate: f64,
    /// RMS of F_meas − F_d in the window, N.
    pub rms_error_measured: f64,
    /// Mean of F − F_contact in the window (estimate bias), N.
    pub estimate_bias: f64,
    /// max |F − F_contact| in the window, N.
    pub max_estimate_vs_true: f64,
    /// max |F_meas − F_d| / |F_d| in the window (the ±5 % criterion on the sensor).
    pub max_relative_error_measured: f64,
    /// Samples in the window during which the tip was not in contact.
    pub samples_without_contact: u64,
}

/// The contact metrics of `rows`, or `None` if the run had no contact surface reading at all
/// (every F_meas and F_contact zero: the paper scenario).
pub fn compute(rows: &[Sample], window: [f64; 2]) -> Option<ContactMetrics> {
    if rows.iter().all(|r| r.F_contact == 0.0 && r.F_meas == 0.0) {
        return None;
    }
    let first_touch = rows.iter().find(|r| r.F_contact > 0.0).map(|r| r.t);
    let peak_contact = rows.iter().map(|r| r.F_contact).fold(0.0, f64::max);
    let win: Vec<&Sample> = rows
        .iter()
        .filter(|r| r.t >= window[0] && r.t < window[1])
        .collect();
    let max = |f: &dyn Fn(&Sample) -> f64| win.iter().map(|r| f(r)).fold(0.0, f64::max);
    let n = win.len().max(1) as f64;
    let mean = |f: &dyn Fn(&Sample) -> f64| win.iter().map(|r| f(r)).sum::<f64>() / n;
    Some(ContactMetrics {
        window,
        first_touch,
        peak_contact,
        max_error_measured: max(&|r| (r.F_meas - r.F_d).abs()),
        max_error_true: max(&|r| (r.F_contact - r.F_d).abs()),
        max_error_estimate: max(&|r| (r.F - r.F_d).abs()),
        rms_error_measured: mean(&|r| maths::powi(r.F_meas - r.F_d, 2)).sqrt(),
        estimate_bias: mean(&|r| r.F - r.F_contact),
        max_estimate_vs_true: max(&|r| (r.F - r.F_contact).abs()),
        max_relative_error_measured: max(&|r| {
            if r.F_d == 0.0 {
                0.0
            } else {
                ((r.F_meas - r.F_d) / r.F_d).abs()
            }
        }),
        samples_without_contact: win.iter().filter(|r| r.F_contact <= 0.0).count() as u64,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(t: f64, f: f64, fd: f64, fm: f64, fc: f64) -> Sample {
        Sample {
            t,
            F: f,
            F_d: fd,
            F_meas: fm,
            F_contact: fc,
            ..Sample::default()
        }
    }

    #[test]
    fn no_surface_no_metrics() {
        assert!(compute(&[row(0.0, 1.0, 1.0, 0.0, 0.0)], [0.0, 1.0]).is_none());
    }

    #[test]
    fn errors_are_taken_in_the_window_only() {
        let rows = [
            row(0.0, 0.0, 0.0, 0.0, 0.0),
            row(1.0, 5.0, 4.0, 9.0, 8.0), // before the window: impact
            row(2.0, 4.0, 4.0, 4.2, 3.9),
            row(3.0, 4.1, 4.0, 3.7, 4.0),
            row(4.0, 0.0, 0.0, 0.0, 0.0), // after the window
        ];
        let m = compute(&rows, [2.0, 4.0]).unwrap();
        assert_eq!(m.first_touch, Some(1.0));
        assert_eq!(m.peak_contact, 8.0);
        assert!((m.max_error_measured - 0.3).abs() < 1e-12);
        assert!((m.max_error_true - 0.1).abs() < 1e-12);
        assert!((m.max_error_estimate - 0.1).abs() < 1e-12);
        assert!((m.estimate_bias - 0.1).abs() < 1e-12);
        assert!((m.max_relative_error_measured - 0.075).abs() < 1e-12);
        assert!((m.rms_error_measured - ((0.04 + 0.09) / 2.0f64).sqrt()).abs() < 1e-12);
        assert_eq!(m.samples_without_contact, 0);
    }
}
