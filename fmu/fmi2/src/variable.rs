//! The variable table: one static list per model from which the value references, the access
//! functions, `modelDescription.xml` and the documentation are all derived (one source of
//! truth). A variable's value reference is its index in the table; its 1-based
//! `ModelVariables` index is that plus one.

use crate::error::ModelError;

/// FMI 2.0 `causality`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// `parameter`: set before initialization, `initial="exact"`.
    Parameter,
    /// `calculatedParameter`.
    CalculatedParameter,
    /// `input`.
    Input,
    /// `output`.
    Output,
    /// `local`.
    Local,
}

impl Causality {
    /// The XML spelling.
    pub fn xml(self) -> &'static str {
        match self {
            Self::Parameter => "parameter",
            Self::CalculatedParameter => "calculatedParameter",
            Self::Input => "input",
            Self::Output => "output",
            Self::Local => "local",
        }
    }
}

/// FMI 2.0 `variability`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// `constant`.
    Constant,
    /// `fixed`: settable only before the end of initialization.
    Fixed,
    /// `tunable`.
    Tunable,
    /// `discrete`.
    Discrete,
    /// `continuous` (Real only).
    Continuous,
}

impl Variability {
    /// The XML spelling.
    pub fn xml(self) -> &'static str {
        match self {
            Self::Constant => "constant",
            Self::Fixed => "fixed",
            Self::Tunable => "tunable",
            Self::Discrete => "discrete",
            Self::Continuous => "continuous",
        }
    }
}

/// FMI 2.0 `initial`, derived from causality (parameters are `exact`, outputs and calculated
/// parameters `calculated`, inputs have none).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initial {
    /// `exact`.
    Exact,
    /// `calculated`.
    Calculated,
}

/// Type, start value and access functions of one variable over model data `M`.
pub enum Access<M> {
    /// A Real.
    Real {
        /// Unit (declared in `UnitDefinitions`), `None` for dimensionless.
        unit: Option<&'static str>,
        /// Start value (parameters and inputs).
        start: f64,
        /// Reader (given the value reference).
        get: fn(&mut M, u32) -> Result<f64, ModelError>,
        /// Writer (`None`: not settable).
        set: Option<fn(&mut M, u32, f64)>,
    },
    /// An Integer.
    Integer {
        /// Start value.
        start: i32,
        /// Reader (given the value reference).
        get: fn(&mut M, u32) -> Result<i32, ModelError>,
        /// Writer.
        set: Option<fn(&mut M, u32, i32)>,
    },
    /// A Boolean.
    Boolean {
        /// Start value.
        start: bool,
        /// Reader (given the value reference).
        get: fn(&mut M, u32) -> Result<bool, ModelError>,
        /// Writer.
        set: Option<fn(&mut M, u32, bool)>,
    },
    /// A String.
    String {
        /// Start value.
        start: &'static str,
        /// The allowed values (documented in the description; checked at initialization).
        choices: &'static [&'static str],
        /// Reader (given the value reference).
        get: fn(&mut M, u32) -> Result<String, ModelError>,
        /// Writer.
        set: Option<fn(&mut M, u32, &str)>,
    },
}

/// The FMI base type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    /// `Real`.
    Real,
    /// `Integer`.
    Integer,
    /// `Boolean`.
    Boolean,
    /// `String`.
    String,
}

impl VarType {
    /// The XML element name.
    pub fn xml(self) -> &'static str {
        match self {
            Self::Real => "Real",
            Self::Integer => "Integer",
            Self::Boolean => "Boolean",
            Self::String => "String",
        }
    }
}

/// Which inputs an output depends on directly (`ModelStructure/Outputs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dependencies {
    /// Depends on no input (only on the internal state): `dependencies=""`.
    None,
    /// Direct feedthrough from every input.
    AllInputs,
    /// Direct feedthrough from the inputs with these names.
    Inputs(&'static [&'static str]),
}

/// One scalar variable.
pub struct Variable<M> {
    /// Name (equal to the CSV column of MODEL.md §9 where the quantity is the same).
    pub name: &'static str,
    /// Description (shown by importers and in `documentation/index.html`).
    pub description: &'static str,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// Type, start and access.
    pub access: Access<M>,
    /// Direct dependencies on inputs (outputs only).
    pub dependencies: Dependencies,
}

impl<M> Variable<M> {
    /// The FMI base type.
    pub fn var_type(&self) -> VarType {
        match self.access {
            Access::Real { .. } => VarType::Real,
            Access::Integer { .. } => VarType::Integer,
            Access::Boolean { .. } => VarType::Boolean,
            Access::String { .. } => VarType::String,
        }
    }

    /// The `initial` attribute implied by the causality.
    pub fn initial(&self) -> Option<Initial> {
        match self.causality {
            Causality::Parameter => Some(Initial::Exact),
            Causality::CalculatedParameter | Causality::Output | Causality::Local => {
                Some(Initial::Calculated)
            }
            Causality::Input => None,
        }
    }

    /// Whether a `start` attribute is written (exact parameters and inputs).
    pub fn has_start(&self) -> bool {
        matches!(self.causality, Causality::Parameter | Causality::Input)
    }

    /// The unit of a Real.
    pub fn unit(&self) -> Option<&'static str> {
        match self.access {
            Access::Real { unit, .. } => unit,
            _ => None,
        }
    }

    /// The start value as text (as written in the XML).
    pub fn start_text(&self) -> String {
        match &self.access {
            Access::Real { start, .. } => format_real(*start),
            Access::Integer { start, .. } => start.to_string(),
            Access::Boolean { start, .. } => start.to_string(),
            Access::String { start, .. } => (*start).to_string(),
        }
    }
}

/// A Real in the shortest form that reads back to the same `f64`, with an exponent or point so
/// XML readers take it as a real.
pub fn format_real(v: f64) -> String {
    let s = format!("{v:?}");
    if s.contains(['.', 'e', 'E', 'N', 'i']) {
        s
    } else {
        format!("{s}.0")
    }
}

/// Static facts about a model: names, GUID and capabilities written to the XML.
#[derive(Debug, Clone, Copy)]
pub struct ModelInfo {
    /// `modelName`.
    pub model_name: &'static str,
    /// `modelIdentifier` (also the shared library's file stem).
    pub model_identifier: &'static str,
    /// The GUID (filesystem-safe; change it whenever the interface changes).
    pub guid: &'static str,
    /// `description`.
    pub description: &'static str,
    /// `version`.
    pub version: &'static str,
    /// `author`.
    pub author: &'static str,
    /// `license`.
    pub license: &'static str,
    /// `copyright`.
    pub copyright: &'static str,
    /// `DefaultExperiment` start, stop and step, s.
    pub default_experiment: (f64, f64, f64),
    /// Units used by the variables: `(name, [kg, m, s, A, K, mol, cd, rad] exponents)`.
    pub units: &'static [(&'static str, [i8; 8])],
}

/// The `min` and `max` attributes of a Real or Integer variable: the values it admits lie in
/// `min ..= max` (an Integer's bounds are whole numbers).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Bounds {
    /// Smallest admitted value.
    pub min: Option<f64>,
    /// Largest admitted value.
    pub max: Option<f64>,
}

impl Bounds {
    /// No bound.
    pub const NONE: Self = Self {
        min: None,
        max: None,
    };

    /// Whether `v` lies within the bounds.
    pub fn admits(&self, v: f64) -> bool {
        self.min.is_none_or(|m| v >= m) && self.max.is_none_or(|m| v <= m)
    }
}

/// A model's variable table with its lookups.
pub trait VariableTable: Sized + 'static {
    /// Every variable, value reference = index.
    fn variables() -> &'static [Variable<Self>];

    /// The declared bounds of variable `vr` (`min`/`max` in `modelDescription.xml`); none by
    /// default.
    fn bounds(vr: usize) -> Bounds {
        let _ = vr;
        Bounds::NONE
    }
}
