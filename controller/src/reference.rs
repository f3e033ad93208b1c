//! References and force-mode sequencing of the paper scenario (MODEL.md §3).

use crate::signals::ReferenceSample;
use amsim_plant::validate;
use serde::{Deserialize, Serialize};

/// Position set-points and the force ramp.
///
/// Position references step at t = 0. From `force_start` on, the x channel is in force mode
/// with `F_d = min(force_rate (t − force_start), force_max)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReferenceConfig {
    /// x_d in m (position mode only).
    #[serde(deserialize_with = "validate::finite")]
    pub x_d: f64,
    /// y_d in m.
    #[serde(deserialize_with = "validate::finite")]
    pub y_d: f64,
    /// z_d in m.
    #[serde(deserialize_with = "validate::finite")]
    pub z_d: f64,
    /// ψ_d in rad.
    #[serde(deserialize_with = "validate::finite")]
    pub psi_d: f64,
    /// Start of force mode in s (set it past the end of the run to stay in position mode).
    #[serde(deserialize_with = "validate::non_negative")]
    pub force_start: f64,
    /// Slope of the force ramp in N/s.
    #[serde(deserialize_with = "validate::finite")]
    pub force_rate: f64,
    /// Final desired force in N.
    #[serde(deserialize_with = "validate::finite")]
    pub force_max: f64,
}

impl Default for ReferenceConfig {
    /// The paper: (0, 1, 1), ψ_d = 0, force mode from 10 s with 0.5 N/s up to 5 N.
    fn default() -> Self {
        Self {
            x_d: 0.0,
            y_d: 1.0,
            z_d: 1.0,
            psi_d: 0.0,
            force_start: 10.0,
            force_rate: 0.5,
            force_max: 5.0,
        }
    }
}

impl ReferenceConfig {
    /// The references at time `t`.
    #[inline]
    pub fn at(&self, t: f64) -> ReferenceSample {
        let force_mode = t >= self.force_start;
        let (force, force_rate) = if force_mode {
            let ramp = self.force_rate * (t - self.force_start);
            if ramp < self.force_max {
                (ramp, self.force_rate)
            } else {
                (self.force_max, 0.0)
            }
        } else {
            (0.0, 0.0)
        };
        ReferenceSample {
            pos: [self.x_d, self.y_d, self.z_d],
            psi: self.psi_d,
            force,
            force_rate,
            force_mode,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_force_ramp() {
        let r = ReferenceConfig::default();
        assert!(!r.at(9.999).force_mode);
        assert_eq!(r.at(9.999).force, 0.0);
        let a = r.at(10.0);
        assert!(a.force_mode);
        assert_eq!(a.force, 0.0);
        assert_eq!(r.at(14.0).force, 2.0);
        assert_eq!(r.at(14.0).force_rate, 0.5);
        assert_eq!(r.at(20.0).force, 5.0);
        assert_eq!(r.at(35.0).force, 5.0);
        assert_eq!(r.at(35.0).force_rate, 0.0);
        assert_eq!(r.at(35.0).pos, [0.0, 1.0, 1.0]);
    }
}
