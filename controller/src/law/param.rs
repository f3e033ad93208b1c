//! Gains as parameters: each law's gains describe themselves in a small table next to the
//! gains struct (key, unit, description, type, bound, accessors), so whatever lists the gains
//! as parameters (the controller FMU's variables) is generated from the laws' own tables.

/// The values a gain admits (the same checks the scenario file applies).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bound {
    /// A finite real ≥ 0.
    NonNegative,
    /// A finite real > 0.
    Positive,
    /// A finite real < 0.
    Negative,
    /// A positive odd integer.
    OddPositive,
}

impl Bound {
    /// How a message names the bound (as the scenario file's errors do).
    pub fn text(self) -> &'static str {
        match self {
            Self::NonNegative => "a finite number >= 0",
            Self::Positive => "a finite number > 0",
            Self::Negative => "a finite number < 0",
            Self::OddPositive => "a positive odd integer",
        }
    }

    /// Whether `v` is within the bound.
    pub fn admits(self, v: ParamValue) -> bool {
        match (self, v) {
            (Self::NonNegative, ParamValue::Real(x)) => x.is_finite() && x >= 0.0,
            (Self::Positive, ParamValue::Real(x)) => x.is_finite() && x > 0.0,
            (Self::Negative, ParamValue::Real(x)) => x.is_finite() && x < 0.0,
            (Self::OddPositive, ParamValue::Integer(i)) => i % 2 == 1,
            (Self::NonNegative | Self::Positive | Self::Negative, ParamValue::Integer(_))
            | (Self::OddPositive, ParamValue::Real(_)) => false,
        }
    }
}

/// The value of one gain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamValue {
    /// A real gain.
    Real(f64),
    /// An integer gain (the exponents).
    Integer(u32),
}

/// How a gain is read from and written to its gains struct `G`.
#[derive(Debug)]
pub enum Access<G> {
    /// A real field.
    Real {
        /// Reader.
        get: fn(&G) -> f64,
        /// Writer.
        set: fn(&mut G, f64),
    },
    /// An integer field.
    Integer {
        /// Reader.
        get: fn(&G) -> u32,
        /// Writer.
        set: fn(&mut G, u32),
    },
}

/// One gain of gains struct `G`, described as a parameter.
#[derive(Debug)]
pub struct GainParam<G> {
    /// Full dotted scenario key, e.g. `"cpid.position.kp"`.
    pub key: &'static str,
    /// Unit (as the FMU's unit definitions name it), `None` for dimensionless or mixed.
    pub unit: Option<&'static str>,
    /// What the gain is.
    pub description: &'static str,
    /// Admitted values.
    pub bound: Bound,
    /// Reader and writer.
    pub access: Access<G>,
}

/// A gain parameter that could not be set.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GainParamError {
    /// No law has a gain of that key.
    #[error("`{0}` is not a gain parameter")]
    Unknown(String),
    /// The value is of the other type.
    #[error("{key}: expected {expected}, got {value:?}")]
    Type {
        /// The key.
        key: &'static str,
        /// `"a real"` or `"an integer"`.
        expected: &'static str,
        /// The value given.
        value: ParamValue,
    },
    /// The value is outside the bound.
    #[error("{key}: must be {bound}, got {value:?}", bound = .bound.text())]
    Bound {
        /// The key.
        key: &'static str,
        /// The bound.
        bound: Bound,
        /// The value given.
        value: ParamValue,
    },
}

impl<G> GainParam<G> {
    /// A real gain.
    pub const fn real(
        key: &'static str,
        unit: Option<&'static str>,
        bound: Bound,
        get: fn(&G) -> f64,
        set: fn(&mut G, f64),
        description: &'static str,
    ) -> Self {
        Self {
            key,
            unit,
            description,
            bound,
            access: Access::Real { get, set },
        }
    }

    /// An integer gain (bound [`Bound::OddPositive`]: the exponents).
    pub const fn odd(
        key: &'static str,
        get: fn(&G) -> u32,
        set: fn(&mut G, u32),
        description: &'static str,
    ) -> Self {
        Self {
            key,
            unit: None,
            description,
            bound: Bound::OddPositive,
            access: Access::Integer { get, set },
        }
    }

    /// Its value in `gains`.
    pub fn get(&self, gains: &G) -> ParamValue {
        match self.access {
            Access::Real { get, .. } => ParamValue::Real(get(gains)),
            Access::Integer { get, .. } => ParamValue::Integer(get(gains)),
        }
    }

    /// Set it in `gains`, if `value` has its type and is within its bound.
    pub fn set(&self, gains: &mut G, value: ParamValue) -> Result<(), GainParamError> {
        let admitted = self.bound.admits(value);
        match (&self.access, value) {
            (Access::Real { set, .. }, ParamValue::Real(x)) if admitted => set(gains, x),
            (Access::Integer { set, .. }, ParamValue::Integer(i)) if admitted => set(gains, i),
            (Access::Real { .. }, ParamValue::Real(_))
            | (Access::Integer { .. }, ParamValue::Integer(_)) => {
                return Err(GainParamError::Bound {
                    key: self.key,
                    bound: self.bound,
                    value,
                })
            }
            (Access::Real { .. }, ParamValue::Integer(_)) => {
                return Err(GainParamError::Type {
                    key: self.key,
                    expected: "a real",
                    value,
                })
            }
            (Access::Integer { .. }, ParamValue::Real(_)) => {
                return Err(GainParamError::Type {
                    key: self.key,
                    expected: "an integer",
                    value,
                })
            }
        }
        Ok(())
    }

    /// The description with its value in `gains`.
    pub fn with_value(&self, gains: &G) -> ScenarioParam {
        ScenarioParam {
            key: self.key,
            unit: self.unit,
            description: self.description,
            bound: self.bound,
            value: self.get(gains),
        }
    }
}

/// A gains struct: the section of one law in the scenario, with its parameter table.
pub trait Gains: Sized + 'static {
    /// Every gain of the struct, once.
    const PARAMS: &'static [GainParam<Self>];
}

/// A gain parameter with its value in some scenario ([`crate::Scenario::gain_params`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScenarioParam {
    /// Full dotted scenario key.
    pub key: &'static str,
    /// Unit, `None` for dimensionless or mixed.
    pub unit: Option<&'static str>,
    /// What the gain is.
    pub description: &'static str,
    /// Admitted values.
    pub bound: Bound,
    /// Its value.
    pub value: ParamValue,
}
