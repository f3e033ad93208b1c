//! Model mismatch: how the true plant differs from the nominal `[plant]` parameters that the
//! controllers use as their model (an extension; every factor 1 in the paper scenario).

use crate::params::PlantParams;
use crate::validate;
use serde::{Deserialize, Serialize};

/// Factors on the true plant (scenario section `[mismatch]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Mismatch {
    /// True mass = `mass` × nominal m.
    #[serde(deserialize_with = "validate::positive")]
    pub mass: f64,
    /// True inertias = `inertia` × nominal Ix, Iy, Iz.
    #[serde(deserialize_with = "validate::positive")]
    pub inertia: f64,
    /// True disturbance = `disturbance` × every term of `[disturbance]` (the wind is stronger
    /// or weaker than the scenario's profile).
    #[serde(deserialize_with = "validate::finite")]
    pub disturbance: f64,
}

impl Default for Mismatch {
    /// No mismatch: every factor 1.
    fn default() -> Self {
        Self {
            mass: 1.0,
            inertia: 1.0,
            disturbance: 1.0,
        }
    }
}

impl Mismatch {
    /// The true plant's parameters for the nominal `nominal` (a factor of 1 keeps the bits:
    /// `x · 1.0 = x` exactly).
    pub fn apply(&self, nominal: &PlantParams) -> PlantParams {
        PlantParams {
            m: nominal.m * self.mass,
            ix: nominal.ix * self.inertia,
            iy: nominal.iy * self.inertia,
            iz: nominal.iz * self.inertia,
            ..*nominal
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factors_scale_mass_and_inertias_and_one_keeps_the_bits() {
        let p = PlantParams::default();
        assert_eq!(Mismatch::default().apply(&p), p);
        let q = Mismatch {
            mass: 1.2,
            inertia: 0.8,
            disturbance: 1.0,
        }
        .apply(&p);
        assert_eq!(q.m, 1.8 * 1.2);
        assert_eq!(
            [q.ix, q.iy, q.iz],
            [0.1535 * 0.8, 0.1535 * 0.8, 0.307 * 0.8]
        );
        assert_eq!((q.g, q.kt, q.l), (p.g, p.kt, p.l));
    }
}
