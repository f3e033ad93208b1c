//! External disturbances (MODEL.md §2, eq. 29), composable per channel.
//!
//! Position channels give an acceleration D/m in m/s²; attitude channels give D in rad/s², added
//! to eq. (2) as is. Each channel is the sum of a list of [`DisturbanceTerm`]s.

use crate::maths;
use crate::validate;
use serde::{Deserialize, Serialize};

/// One additive disturbance term of one channel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum DisturbanceTerm {
    /// Contributes nothing. (A struct variant with no fields, not a unit variant: serde lets
    /// unknown keys through on unit variants of a tagged enum, and `{kind = "none", value = 3}`
    /// must be refused, not read as "none" with `value` dropped.)
    None {},
    /// A constant value.
    Constant {
        /// The value (m/s² or rad/s²).
        #[serde(deserialize_with = "validate::finite")]
        value: f64,
    },
    /// The paper's piecewise profile, eq. (29):
    /// `base` for t ≤ t1; `base + amplitude·cos(ω t)` for t1 < t ≤ t2;
    /// `−base − amplitude·sin(ω t)` for t > t2. Boundary instants belong to the earlier branch.
    Paper {
        /// Constant part (6 m/s² for positions, 0.5 rad/s² for attitudes in the paper).
        #[serde(deserialize_with = "validate::finite")]
        base: f64,
        /// Amplitude of the time-varying part (2 and 0.3 in the paper).
        #[serde(deserialize_with = "validate::finite")]
        amplitude: f64,
        /// Angular frequency ω in rad/s (1 and 0.5 in the paper).
        #[serde(deserialize_with = "validate::finite")]
        omega: f64,
        /// End of the constant branch, s.
        #[serde(default = "default_t1", deserialize_with = "validate::finite")]
        t1: f64,
        /// End of the cosine branch, s.
        #[serde(default = "default_t2", deserialize_with = "validate::finite")]
        t2: f64,
    },
    /// `offset + amplitude·sin(ω t + phase)`.
    Sinusoid {
        /// Amplitude.
        #[serde(deserialize_with = "validate::finite")]
        amplitude: f64,
        /// Angular frequency ω in rad/s.
        #[serde(deserialize_with = "validate::finite")]
        omega: f64,
        /// Phase in rad.
        #[serde(default, deserialize_with = "validate::finite")]
        phase: f64,
        /// Constant offset.
        #[serde(default, deserialize_with = "validate::finite")]
        offset: f64,
    },
}

fn default_t1() -> f64 {
    10.0
}
fn default_t2() -> f64 {
    20.0
}

impl DisturbanceTerm {
    /// The paper's position-channel profile (D/m in m/s²).
    pub const PAPER_POSITION: Self = Self::Paper {
        base: 6.0,
        amplitude: 2.0,
        omega: 1.0,
        t1: 10.0,
        t2: 20.0,
    };
    /// The paper's attitude-channel profile (rad/s²).
    pub const PAPER_ATTITUDE: Self = Self::Paper {
        base: 0.5,
        amplitude: 0.3,
        omega: 0.5,
        t1: 10.0,
        t2: 20.0,
    };

    /// The term with its value multiplied by `f` at every instant.
    pub fn scaled(&self, f: f64) -> Self {
        match *self {
            Self::None {} => Self::None {},
            Self::Constant { value } => Self::Constant { value: value * f },
            Self::Paper {
                base,
                amplitude,
                omega,
                t1,
                t2,
            } => Self::Paper {
                base: base * f,
                amplitude: amplitude * f,
                omega,
                t1,
                t2,
            },
            Self::Sinusoid {
                amplitude,
                omega,
                phase,
                offset,
            } => Self::Sinusoid {
                amplitude: amplitude * f,
                omega,
                phase,
                offset: offset * f,
            },
        }
    }

    /// The term's value at time `t`.
    #[inline]
    pub fn eval(&self, t: f64) -> f64 {
        match *self {
            Self::None {} => 0.0,
            Self::Constant { value } => value,
            Self::Paper {
                base,
                amplitude,
                omega,
                t1,
                t2,
            } => {
                if t <= t1 {
                    base
                } else if t <= t2 {
                    base + amplitude * maths::cos(omega * t)
                } else {
                    -base - amplitude * maths::sin(omega * t)
                }
            }
            Self::Sinusoid {
                amplitude,
                omega,
                phase,
                offset,
            } => offset + amplitude * maths::sin(omega * t + phase),
        }
    }
}

/// The disturbance of every channel, as the scenario file writes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Disturbance {
    /// x channel, D_x/m in m/s².
    pub x: Vec<DisturbanceTerm>,
    /// y channel, D_y/m in m/s².
    pub y: Vec<DisturbanceTerm>,
    /// z channel, D_z/m in m/s².
    pub z: Vec<DisturbanceTerm>,
    /// Roll channel D_φ in rad/s².
    pub phi: Vec<DisturbanceTerm>,
    /// Pitch channel D_θ in rad/s².
    pub theta: Vec<DisturbanceTerm>,
    /// Yaw channel D_ψ in rad/s².
    pub psi: Vec<DisturbanceTerm>,
}

impl Default for Disturbance {
    /// The paper's profile, eq. (29), on all six channels.
    fn default() -> Self {
        let pos = vec![DisturbanceTerm::PAPER_POSITION];
        let att = vec![DisturbanceTerm::PAPER_ATTITUDE];
        Self {
            x: pos.clone(),
            y: pos.clone(),
            z: pos,
            phi: att.clone(),
            theta: att.clone(),
            psi: att,
        }
    }
}

impl Disturbance {
    /// No disturbance on any channel.
    pub fn none() -> Self {
        Self {
            x: vec![],
            y: vec![],
            z: vec![],
            phi: vec![],
            theta: vec![],
            psi: vec![],
        }
    }

    /// Every term of every channel multiplied by `f` (the wind `f` times as strong). `f = 1`
    /// returns an equal description (`x · 1.0 = x` exactly).
    pub fn scaled(&self, f: f64) -> Self {
        let scale = |terms: &Vec<DisturbanceTerm>| -> Vec<DisturbanceTerm> {
            terms.iter().map(|t| t.scaled(f)).collect()
        };
        Self {
            x: scale(&self.x),
            y: scale(&self.y),
            z: scale(&self.z),
            phi: scale(&self.phi),
            theta: scale(&self.theta),
            psi: scale(&self.psi),
        }
    }

    /// The evaluable form.
    pub fn profile(&self) -> DisturbanceProfile {
        DisturbanceProfile::new(self)
    }
}

/// Disturbance values of the six channels at one instant: `[Dx/m, Dy/m, Dz/m, Dφ, Dθ, Dψ]`.
pub type DisturbanceSample = [f64; 6];

/// The compiled, evaluable disturbance of all six channels.
///
/// Channels whose term lists are equal are evaluated once (in the paper all three position
/// channels share one profile and all three attitude channels another), which halves the
/// transcendental calls on the integrator's hot path without changing any result.
#[derive(Debug, Clone, PartialEq)]
pub struct DisturbanceProfile {
    /// Distinct term lists.
    lists: Vec<Vec<DisturbanceTerm>>,
    /// For each channel, the index of its list in `lists`.
    channel_list: [usize; 6],
}

impl DisturbanceProfile {
    /// Compile a disturbance description.
    pub fn new(d: &Disturbance) -> Self {
        let mut lists: Vec<Vec<DisturbanceTerm>> = Vec::new();
        let mut channel_list = [0; 6];
        for (i, terms) in [&d.x, &d.y, &d.z, &d.phi, &d.theta, &d.psi]
            .into_iter()
            .enumerate()
        {
            let terms: Vec<DisturbanceTerm> = terms
                .iter()
                .copied()
                .filter(|t| *t != DisturbanceTerm::None {})
                .collect();
            channel_list[i] = match lists.iter().position(|l| *l == terms) {
                Some(j) => j,
                None => {
                    lists.push(terms);
                    lists.len() - 1
                }
            };
        }
        Self {
            lists,
            channel_list,
        }
    }

    /// The six channel values at time `t`.
    #[inline]
    pub fn eval(&self, t: f64) -> DisturbanceSample {
        let mut per_list = [0.0; 6];
        for (v, terms) in per_list.iter_mut().zip(&self.lists) {
            // Left fold from +0.0 keeps the sum order fixed (and hence the bits).
            *v = terms.iter().fold(0.0, |acc, term| acc + term.eval(t));
        }
        self.channel_list.map(|j| per_list[j])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_profile_matches_eq_29_including_boundaries() {
        let p = Disturbance::default().profile();
        assert_eq!(p.eval(0.0), [6.0, 6.0, 6.0, 0.5, 0.5, 0.5]);
        assert_eq!(p.eval(10.0)[0], 6.0, "t = 10 belongs to the first branch");
        let t = 15.0_f64;
        assert_eq!(p.eval(t)[1], 6.0 + 2.0 * maths::cos(t));
        assert_eq!(p.eval(t)[3], 0.5 + 0.3 * maths::cos(0.5 * t));
        assert_eq!(
            p.eval(20.0)[2],
            6.0 + 2.0 * maths::cos(20f64),
            "t = 20 is the second branch"
        );
        let t = 33.0_f64;
        assert_eq!(p.eval(t)[2], -6.0 - 2.0 * maths::sin(t));
        assert_eq!(p.eval(t)[5], -0.5 - 0.3 * maths::sin(0.5 * t));
    }

    #[test]
    fn terms_of_a_channel_add_up() {
        let mut d = Disturbance::none();
        d.y = vec![
            DisturbanceTerm::Constant { value: 1.5 },
            DisturbanceTerm::Sinusoid {
                amplitude: 2.0,
                omega: 3.0,
                phase: 0.25,
                offset: -0.5,
            },
        ];
        let t = 0.7_f64;
        let v = d.profile().eval(t);
        assert_eq!(v[1], 1.5 + (-0.5 + 2.0 * maths::sin(3.0 * t + 0.25)));
        assert_eq!([v[0], v[2], v[3], v[4], v[5]], [0.0; 5]);
    }

    #[test]
    fn scaling_multiplies_every_channel_at_every_instant() {
        let mut d = Disturbance::default();
        d.y.push(DisturbanceTerm::Sinusoid {
            amplitude: 0.5,
            omega: 2.0,
            phase: 0.1,
            offset: 0.25,
        });
        d.z = vec![DisturbanceTerm::Constant { value: -1.5 }];
        assert_eq!(d.scaled(1.0), d);
        let (p, q) = (d.profile(), d.scaled(1.7).profile());
        for t in [0.0, 5.0, 10.0, 12.3, 20.0, 33.3] {
            let (a, b) = (p.eval(t), q.eval(t));
            for i in 0..6 {
                assert!((b[i] - 1.7 * a[i]).abs() < 1e-12, "t = {t}, channel {i}");
            }
        }
    }

    #[test]
    fn scenario_syntax_rejects_unknown_fields_and_kinds() {
        #[derive(Deserialize, Serialize, Debug)]
        #[allow(dead_code)]
        struct W {
            d: Vec<DisturbanceTerm>,
        }
        let ok: W = toml::from_str(r#"d = [{ kind = "constant", value = 2 }]"#).unwrap();
        assert_eq!(ok.d, vec![DisturbanceTerm::Constant { value: 2.0 }]);
        assert!(toml::from_str::<W>(r#"d = [{ kind = "constant", valu = 2 }]"#).is_err());
        assert!(toml::from_str::<W>(r#"d = [{ kind = "gust", value = 2 }]"#).is_err());
        let none: W = toml::from_str(r#"d = [{ kind = "none" }]"#).unwrap();
        assert_eq!(none.d, vec![DisturbanceTerm::None {}]);
        let e = toml::from_str::<W>(r#"d = [{ kind = "none", value = 3 }]"#).unwrap_err();
        assert!(e.to_string().contains("value"), "{e}");
        // It still writes as `kind = "none"` alone.
        let text = toml::to_string(&none).unwrap();
        assert!(
            text.contains(r#"kind = "none""#) && !text.contains("value"),
            "{text}"
        );
    }
}
