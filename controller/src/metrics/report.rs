//! The metrics of one run (MODEL.md §8), as computed by [`crate::metrics_stream`].

use crate::contact_metrics::ContactMetrics;
use serde::Serialize;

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
    pub contact: Option<ContactMetrics>,
}
