//! References and force-mode sequencing: the paper scenario's single switch to force mode
//! (MODEL.md §3), or an optional list of phases (MODEL.md §11.4) for the wall experiment —
//! take-off, approach, contact transition, force regulation, return.

use crate::signals::ReferenceSample;
use amsim_plant::validate;
use serde::{Deserialize, Serialize};

/// Whether a phase position-controls x or regulates the contact force along x.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PhaseMode {
    /// Position mode: x, y, z follow the phase's set-points.
    #[default]
    Position,
    /// Force mode: x is not position-controlled; the law regulates F_d (eq. 5).
    Force,
}

/// One phase of a phased reference (`[[reference.phases]]`).
///
/// A phase holds from its `start` to the next phase's start (the last one to the end of the
/// run). Positions move linearly from the previous phase's set-point to this one's over `ramp`
/// seconds (0: a step); in force mode F_d moves from the previous phase's force (0 after a
/// position phase) towards `force` at `force_rate` N/s (0: a step). A force phase's `x_d` is
/// not tracked; it is where the next phase's position ramp starts from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Phase {
    /// Start time, s.
    #[serde(deserialize_with = "validate::non_negative")]
    pub start: f64,
    /// Position or force mode.
    pub mode: PhaseMode,
    /// x_d in m.
    #[serde(deserialize_with = "validate::finite")]
    pub x_d: f64,
    /// y_d in m.
    #[serde(deserialize_with = "validate::finite")]
    pub y_d: f64,
    /// z_d in m.
    #[serde(deserialize_with = "validate::finite")]
    pub z_d: f64,
    /// Time to move from the previous set-point to this one, s (0: a step).
    #[serde(deserialize_with = "validate::non_negative")]
    pub ramp: f64,
    /// Target desired force (force mode), N.
    #[serde(deserialize_with = "validate::finite")]
    pub force: f64,
    /// Slope of the force ramp, N/s (0: a step).
    #[serde(deserialize_with = "validate::non_negative")]
    pub force_rate: f64,
}

impl Default for Phase {
    fn default() -> Self {
        Self {
            start: 0.0,
            mode: PhaseMode::Position,
            x_d: 0.0,
            y_d: 0.0,
            z_d: 0.0,
            ramp: 0.0,
            force: 0.0,
            force_rate: 0.0,
        }
    }
}

/// Position set-points and the force ramp.
///
/// Without `phases` (the paper): position references step at t = 0, and from `force_start` on
/// the x channel is in force mode with `F_d = min(force_rate (t − force_start), force_max)`.
/// With `phases`, those keys are ignored and the phases define the references.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    /// Optional phases (sorted by start time); empty: the single switch above.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub phases: Vec<Phase>,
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
            phases: Vec::new(),
        }
    }
}

impl ReferenceConfig {
    /// The references at time `t`.
    #[inline]
    pub fn at(&self, t: f64) -> ReferenceSample {
        if !self.phases.is_empty() {
            return self.phased(t);
        }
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

impl ReferenceConfig {
    /// Index of the phase in effect at `t` (the first one before its start).
    fn phase_index(&self, t: f64) -> usize {
        self.phases.iter().rposition(|p| p.start <= t).unwrap_or(0)
    }

    /// The desired force a phase starts from: the previous phase's target if that was a force
    /// phase, else 0.
    fn force_before(&self, i: usize) -> f64 {
        match i.checked_sub(1).map(|j| &self.phases[j]) {
            Some(p) if p.mode == PhaseMode::Force => p.force,
            _ => 0.0,
        }
    }

    #[cold]
    fn phased(&self, t: f64) -> ReferenceSample {
        let i = self.phase_index(t);
        let ph = &self.phases[i];
        let prev = if i == 0 { ph } else { &self.phases[i - 1] };
        let dt = (t - ph.start).max(0.0);
        let blend = if ph.ramp > 0.0 {
            (dt / ph.ramp).min(1.0)
        } else {
            1.0
        };
        let lerp = |a: f64, b: f64| a + (b - a) * blend;
        let pos = [
            lerp(prev.x_d, ph.x_d),
            lerp(prev.y_d, ph.y_d),
            lerp(prev.z_d, ph.z_d),
        ];
        let force_mode = ph.mode == PhaseMode::Force;
        let (force, force_rate) = if !force_mode {
            (0.0, 0.0)
        } else {
            let from = self.force_before(i);
            let gap = ph.force - from;
            let reach = if ph.force_rate > 0.0 {
                gap.abs() / ph.force_rate
            } else {
                0.0
            };
            if dt < reach {
                (
                    from + gap.signum() * ph.force_rate * dt,
                    gap.signum() * ph.force_rate,
                )
            } else {
                (ph.force, 0.0)
            }
        };
        ReferenceSample {
            pos,
            psi: self.psi_d,
            force,
            force_rate,
            force_mode,
        }
    }

    /// Whether the phases start in non-decreasing order (checked when a scenario is loaded).
    pub fn phases_sorted(&self) -> bool {
        self.phases.windows(2).all(|w| w[0].start <= w[1].start)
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

    #[test]
    fn phases_ramp_positions_and_forces_and_switch_modes() {
        let pos = |start, x_d, ramp| Phase {
            start,
            x_d,
            y_d: 0.0,
            z_d: 1.35,
            ramp,
            ..Phase::default()
        };
        let r = ReferenceConfig {
            phases: vec![
                Phase {
                    x_d: -0.5,
                    ..pos(0.0, -0.5, 0.0)
                },
                pos(5.0, -0.2, 2.0),
                Phase {
                    mode: PhaseMode::Force,
                    force: 4.0,
                    force_rate: 0.5,
                    ..pos(10.0, -0.2, 0.0)
                },
                Phase {
                    mode: PhaseMode::Force,
                    force: 2.0,
                    force_rate: 1.0,
                    ..pos(20.0, -0.2, 0.0)
                },
                pos(25.0, -0.5, 1.0),
            ],
            ..ReferenceConfig::default()
        };
        assert!(r.phases_sorted());
        assert_eq!(r.at(1.0).pos, [-0.5, 0.0, 1.35]);
        assert!(!r.at(1.0).force_mode);
        assert!((r.at(6.0).pos[0] - -0.35).abs() < 1e-15);
        assert_eq!(r.at(8.0).pos[0], -0.2);
        let a = r.at(12.0);
        assert!(a.force_mode);
        assert_eq!((a.force, a.force_rate), (1.0, 0.5));
        assert_eq!(r.at(19.0).force, 4.0);
        assert_eq!(r.at(19.0).force_rate, 0.0);
        assert_eq!((r.at(21.0).force, r.at(21.0).force_rate), (3.0, -1.0));
        assert_eq!(r.at(23.0).force, 2.0);
        let back = r.at(25.5);
        assert!(!back.force_mode);
        assert_eq!(back.force, 0.0);
        assert!((back.pos[0] - -0.35).abs() < 1e-15);
        assert_eq!(r.at(40.0).pos, [-0.5, 0.0, 1.35]);
    }

    #[test]
    fn no_phases_is_the_paper_reference() {
        let r = ReferenceConfig::default();
        assert!(r.phases.is_empty());
        assert_eq!(r.at(12.0).force, 1.0);
    }
}
