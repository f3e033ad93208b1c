//! The metric settings of a scenario's `[metrics]` section (MODEL.md §8).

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
