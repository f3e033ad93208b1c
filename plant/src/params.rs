//! Physical parameters of the aerial manipulator (MODEL.md §1, Tables 1–2).

use crate::validate;
use serde::{Deserialize, Serialize};

/// Physical parameters of the plant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantParams {
    /// Mass m in kg.
    #[serde(deserialize_with = "validate::positive")]
    pub m: f64,
    /// Gravity g in m/s².
    #[serde(deserialize_with = "validate::finite")]
    pub g: f64,
    /// Moment of inertia about the body x axis, kg·m².
    #[serde(deserialize_with = "validate::positive")]
    pub ix: f64,
    /// Moment of inertia about the body y axis, kg·m².
    #[serde(deserialize_with = "validate::positive")]
    pub iy: f64,
    /// Moment of inertia about the body z axis, kg·m².
    #[serde(deserialize_with = "validate::positive")]
    pub iz: f64,
    /// Translational drag coefficient kt in N·s/m.
    #[serde(deserialize_with = "validate::finite")]
    pub kt: f64,
    /// Distance from the centre to a motor shaft, m.
    #[serde(deserialize_with = "validate::positive")]
    pub l: f64,
}

impl Default for PlantParams {
    /// The paper's values: m = 1.8 kg, g = 9.8, Ix = Iy = 0.1535, Iz = 0.3070, kt = 0.09, l = 0.25.
    fn default() -> Self {
        Self {
            m: 1.8,
            g: 9.8,
            ix: 0.1535,
            iy: 0.1535,
            iz: 0.3070,
            kt: 0.09,
            l: 0.25,
        }
    }
}

impl PlantParams {
    /// The gyroscopic (Euler-rate coupling) accelerations of eq. (2) for rates `[p, q, r]`.
    #[inline]
    pub fn gyroscopic(&self, rates: [f64; 3]) -> [f64; 3] {
        let [p, q, r] = rates;
        [
            (self.iy - self.iz) / self.ix * q * r,
            (self.iz - self.ix) / self.iy * p * r,
            (self.ix - self.iy) / self.iz * p * q,
        ]
    }
}
