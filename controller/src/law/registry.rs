//! What derives from the list of laws ([`for_each_law!`](crate::for_each_law), in
//! `law/table.rs`) and needs the scenario: the [`ControllerKind`] enum, [`ControllerKind::ALL`],
//! names, labels, what each law compensates and whether it integrates, the per-sample dispatch
//! to its brackets, the law modules, the scenario's gain sections, the gain parameters and
//! every message or text that lists the laws ([`law_text!`](crate::law_text)).
//!
//! Adding a law (see `docs/architecture.md`): write `law/<name>.rs` with a type implementing
//! [`Law`] and a constructor taking its gains and options (and, if it has gains of its own, a
//! gains struct implementing [`Gains`]), add its entry to the table in `law/table.rs`, and add
//! its section to the embedded scenario files.

use super::bracket::{Compensation, Law};
use super::param::{GainParamError, Gains, ParamValue, ScenarioParam};
use crate::scenario::Scenario;

/// Generates [`ControllerKind`], its per-law facts and [`LawSet`] from the table.
macro_rules! define_laws {
    (()
     $($name:ident : $V:ident => $law:ty, $label:literal, $descr:literal,
       new($s:ident) $new:expr $(, gains $G:ty)?;)*) => {
        /// Which control law.
        ///
        /// Serialized as its [name](ControllerKind::name); parsed case-insensitively.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum ControllerKind {
            $(
                #[doc = concat!($label, ": ", $descr, ".")]
                $V,
            )*
        }

        impl ControllerKind {
            /// Every law, in the table's (the paper's) order.
            pub const ALL: [Self; [$(stringify!($name)),*].len()] = [$(Self::$V),*];

            /// Every law's name, in [`ControllerKind::ALL`] order.
            pub const NAMES: [&'static str; Self::ALL.len()] = [$(stringify!($name)),*];

            /// Lower-case name (CLI value, CSV file stem, scenario section of its gains).
            pub const fn name(self) -> &'static str {
                match self {
                    $(Self::$V => stringify!($name),)*
                }
            }

            /// Upper-case label as the paper writes it.
            pub const fn label(self) -> &'static str {
                match self {
                    $(Self::$V => $label,)*
                }
            }

            /// One line saying what the law is.
            pub const fn description(self) -> &'static str {
                match self {
                    $(Self::$V => $descr,)*
                }
            }

            /// What the law compensates its brackets with.
            pub const fn compensation(self) -> Compensation {
                match self {
                    $(Self::$V => <$law as Law>::COMPENSATION,)*
                }
            }

            /// Whether the law integrates its errors (advances [`super::LawState::integral`]).
            pub const fn integrates(self) -> bool {
                match self {
                    $(Self::$V => <$law as Law>::INTEGRATES,)*
                }
            }
        }

        /// Every law's brackets, one field each, built from the scenario.
        ///
        /// The laws' parameters live in separate fields, not in the variants of a data-carrying
        /// enum: with such an enum the optimiser may hoist one variant's arithmetic (e.g. a
        /// division of two of its fields) above the match and run it on another variant's
        /// bytes. Reinterpreted `u32` exponents are subnormal floats, and each such operation
        /// then costs a microcode assist of ~150 cycles: a layout change of the CNSM bracket
        /// once made every CNGFTSM step 40 ns slower that way (confirmed by the slowdown
        /// vanishing under denormals-are-zero). With separate fields any speculated arithmetic
        /// sees that law's own, normal parameters. No result depends on this.
        #[derive(Debug, Clone)]
        pub(crate) struct LawSet {
            $($name: $law,)*
        }

        impl LawSet {
            /// Every law's brackets for `scenario`.
            pub(crate) fn from_scenario(scenario: &Scenario) -> Self {
                Self {
                    $($name: {
                        let $s: &Scenario = scenario;
                        $new
                    },)*
                }
            }

            /// `(v, s)` of law `kind`'s position bracket.
            #[inline(always)]
            pub(crate) fn position(
                &self,
                kind: ControllerKind,
                e: f64,
                de: f64,
                integral: f64,
            ) -> (f64, f64) {
                match kind {
                    $(ControllerKind::$V => Law::position(&self.$name, e, de, integral),)*
                }
            }

            /// `(v, s)` of law `kind`'s attitude bracket.
            #[inline(always)]
            pub(crate) fn attitude(
                &self,
                kind: ControllerKind,
                e: f64,
                de: f64,
                integral: f64,
            ) -> (f64, f64) {
                match kind {
                    $(ControllerKind::$V => Law::attitude(&self.$name, e, de, integral),)*
                }
            }
        }

        /// How many gain parameters the laws declare in all.
        pub const GAIN_PARAM_COUNT: usize = 0 $($(+ <$G as Gains>::PARAMS.len())?)*;

        impl Scenario {
            /// Every law's gains as parameters, with their values in this scenario (laws in
            /// table order, each law's parameters in its own table's order).
            pub fn gain_params(&self) -> Vec<ScenarioParam> {
                let mut out = Vec::with_capacity(GAIN_PARAM_COUNT);
                $($(
                    out.extend(<$G as Gains>::PARAMS.iter().map(|p| p.with_value(&self.$name)));
                )?)*
                out
            }

            /// Set the gain parameter `key` (its full scenario key) to `value`, checking its
            /// type and bound.
            pub fn set_gain_param(
                &mut self,
                key: &str,
                value: ParamValue,
            ) -> Result<(), GainParamError> {
                $($(
                    if let Some(p) = <$G as Gains>::PARAMS.iter().find(|p| p.key == key) {
                        return p.set(&mut self.$name, value);
                    }
                )?)*
                Err(GainParamError::Unknown(key.to_string()))
            }
        }
    };
}

for_each_law!(define_laws);

impl ControllerKind {
    /// The paper's law (the default of every command).
    pub const PAPER: Self = Self::ALL[0];

    /// The law called `name`, case-insensitively.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(name))
    }

    /// Whether the law compensates the ESO estimates.
    pub const fn uses_observer(self) -> bool {
        match self.compensation() {
            Compensation::Estimates => true,
            Compensation::Gyroscopic | Compensation::Nothing => false,
        }
    }
}

impl Default for ControllerKind {
    fn default() -> Self {
        Self::PAPER
    }
}

impl std::fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not a law's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown controller {0:?} (one of {list})", list = law_text!(names, ", "))]
pub struct UnknownLaw(pub String);

impl std::str::FromStr for ControllerKind {
    type Err = UnknownLaw;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::from_name(s.trim()).ok_or_else(|| UnknownLaw(s.to_string()))
    }
}

impl serde::Serialize for ControllerKind {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for ControllerKind {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_labels_and_parsing_agree() {
        // The paper's law is its CNGFTSM (paper §3), whatever order the table lists.
        assert_eq!(ControllerKind::PAPER.label(), "CNGFTSM");
        for (i, k) in ControllerKind::ALL.into_iter().enumerate() {
            assert_eq!(ControllerKind::NAMES[i], k.name());
            assert_eq!(k.name().to_uppercase(), k.label());
            assert_eq!(k.name().parse::<ControllerKind>(), Ok(k));
            assert_eq!(k.label().parse::<ControllerKind>(), Ok(k));
            let json = serde_json::to_string(&k).unwrap();
            assert_eq!(json, format!("\"{}\"", k.name()));
            assert_eq!(serde_json::from_str::<ControllerKind>(&json).unwrap(), k);
        }
        let e = "lqr".parse::<ControllerKind>().unwrap_err().to_string();
        assert!(e.contains("\"lqr\""), "{e}");
        for k in ControllerKind::ALL {
            assert!(e.contains(k.name()), "{e}");
        }
        assert!(serde_json::from_str::<ControllerKind>("\"lqr\"").is_err());
    }

    #[test]
    fn law_texts_list_every_law_once() {
        let names: Vec<_> = ControllerKind::NAMES.to_vec();
        assert_eq!(crate::law_text!(names, ", "), names.join(", "));
        let labels: Vec<_> = ControllerKind::ALL.iter().map(|k| k.label()).collect();
        assert_eq!(crate::law_text!(labels, "|"), labels.join("|"));
        assert_eq!(crate::law_text!(paper_name), ControllerKind::PAPER.name());
        assert_eq!(crate::law_text!(paper_label), ControllerKind::PAPER.label());
        assert_eq!(crate::law_text!(other_names, " "), names[1..].join(" "));
        assert_eq!(crate::law_text!(other_labels, ", "), labels[1..].join(", "));
    }

    /// The paper's classification (MODEL.md §6): which laws use the ESO, which integrate.
    #[test]
    fn compensation_and_integrators_are_the_models() {
        use ControllerKind::*;
        for (kind, compensation, integrates) in [
            (Cngftsm, Compensation::Estimates, false),
            (Gftsm, Compensation::Nothing, false),
            (Cnsm, Compensation::Estimates, false),
            (Cpid, Compensation::Estimates, true),
            (Ibc, Compensation::Gyroscopic, true),
        ] {
            assert_eq!(kind.compensation(), compensation, "{kind}");
            assert_eq!(
                kind.uses_observer(),
                compensation == Compensation::Estimates
            );
            assert_eq!(kind.integrates(), integrates, "{kind}");
        }
    }
}
