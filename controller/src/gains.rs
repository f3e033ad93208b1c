//! Gains of the extended state observers (Table 4). Each control law's gains live in its own
//! module under [`crate::law`].

use amsim_plant::validate;
use serde::{Deserialize, Serialize};

/// Extended-state-observer gains (Table 4). Negative gains multiply (estimate − measurement).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObserverGains {
    /// Position ESO η1.
    #[serde(deserialize_with = "validate::negative")]
    pub eta1: f64,
    /// Position ESO η2.
    #[serde(deserialize_with = "validate::negative")]
    pub eta2: f64,
    /// Attitude ESO η3.
    #[serde(deserialize_with = "validate::negative")]
    pub eta3: f64,
    /// Attitude ESO η4.
    #[serde(deserialize_with = "validate::negative")]
    pub eta4: f64,
}

impl Default for ObserverGains {
    fn default() -> Self {
        Self {
            eta1: -20.0,
            eta2: -400.0,
            eta3: -60.0,
            eta4: -900.0,
        }
    }
}
