//! A parameter store: parameter values kept by value reference, initialised from the variable
//! table's start values, with generic accessors a table can point at. Models whose parameters
//! are turned into a configuration only at initialization (as amsim's are) need no field per
//! parameter.

use crate::error::ModelError;
use crate::snapshot::Value;
use crate::variable::{Access, Causality, VariableTable};

/// Parameter values by value reference (non-parameters hold `None`).
#[derive(Debug, Clone, PartialEq)]
pub struct ParamStore {
    values: Vec<Option<Value>>,
    changed: bool,
}

/// A model that keeps its parameters in a [`ParamStore`].
pub trait HasParams: VariableTable {
    /// The store.
    fn params(&self) -> &ParamStore;
    /// The store, mutably (setting a value marks it changed).
    fn params_mut(&mut self) -> &mut ParamStore;
}

impl ParamStore {
    /// Every parameter of `M` at its start value.
    pub fn new<M: VariableTable>() -> Self {
        let values = M::variables()
            .iter()
            .map(|v| {
                if v.causality != Causality::Parameter {
                    return None;
                }
                Some(match &v.access {
                    Access::Real { start, .. } => Value::Real(*start),
                    Access::Integer { start, .. } => Value::Integer(*start),
                    Access::Boolean { start, .. } => Value::Boolean(*start),
                    Access::String { start, .. } => Value::String((*start).to_string()),
                })
            })
            .collect();
        Self {
            values,
            changed: true,
        }
    }

    /// The value of parameter `vr`.
    pub fn get(&self, vr: u32) -> Option<&Value> {
        self.values.get(vr as usize).and_then(Option::as_ref)
    }

    /// Set parameter `vr` (ignored for non-parameters).
    pub fn set(&mut self, vr: u32, value: Value) {
        if let Some(Some(slot)) = self.values.get_mut(vr as usize) {
            *slot = value;
            self.changed = true;
        }
    }

    /// Whether a value was set since [`ParamStore::mark_applied`].
    pub fn changed(&self) -> bool {
        self.changed
    }

    /// Record that the current values have been applied.
    pub fn mark_applied(&mut self) {
        self.changed = false;
    }

    /// Mark the values as needing to be applied again.
    pub fn mark_changed(&mut self) {
        self.changed = true;
    }

    /// `(value reference, value)` of every parameter.
    pub fn iter(&self) -> impl Iterator<Item = (u32, &Value)> {
        self.values
            .iter()
            .enumerate()
            .filter_map(|(i, v)| v.as_ref().map(|v| (i as u32, v)))
    }
}

fn missing(vr: u32) -> ModelError {
    ModelError::NotAParameter { vr }
}

/// Table accessor: a Real parameter.
pub fn get_real<M: HasParams>(m: &mut M, vr: u32) -> Result<f64, ModelError> {
    match m.params().get(vr) {
        Some(Value::Real(v)) => Ok(*v),
        _ => Err(missing(vr)),
    }
}
/// Table accessor: set a Real parameter.
pub fn set_real<M: HasParams>(m: &mut M, vr: u32, v: f64) {
    m.params_mut().set(vr, Value::Real(v));
}
/// Table accessor: an Integer parameter.
pub fn get_integer<M: HasParams>(m: &mut M, vr: u32) -> Result<i32, ModelError> {
    match m.params().get(vr) {
        Some(Value::Integer(v)) => Ok(*v),
        _ => Err(missing(vr)),
    }
}
/// Table accessor: set an Integer parameter.
pub fn set_integer<M: HasParams>(m: &mut M, vr: u32, v: i32) {
    m.params_mut().set(vr, Value::Integer(v));
}
/// Table accessor: a Boolean parameter.
pub fn get_boolean<M: HasParams>(m: &mut M, vr: u32) -> Result<bool, ModelError> {
    match m.params().get(vr) {
        Some(Value::Boolean(v)) => Ok(*v),
        _ => Err(missing(vr)),
    }
}
/// Table accessor: set a Boolean parameter.
pub fn set_boolean<M: HasParams>(m: &mut M, vr: u32, v: bool) {
    m.params_mut().set(vr, Value::Boolean(v));
}
/// Table accessor: a String parameter.
pub fn get_string<M: HasParams>(m: &mut M, vr: u32) -> Result<String, ModelError> {
    match m.params().get(vr) {
        Some(Value::String(v)) => Ok(v.clone()),
        _ => Err(missing(vr)),
    }
}
/// Table accessor: set a String parameter.
pub fn set_string<M: HasParams>(m: &mut M, vr: u32, v: &str) {
    m.params_mut().set(vr, Value::String(v.to_string()));
}

/// Declare a fixed (settable-before-initialization) parameter kept in the model's
/// [`ParamStore`]: `param!(Real "name", unit, start, "description")`, `param!(Integer "name",
/// start, "description")`, `param!(Boolean ...)`, `param!(String "name", start, [choices],
/// "description")`; `param!(tunable Real ...)` declares a Real that may also be set between
/// steps (`variability="tunable"`; the model applies it at its next sample).
#[macro_export]
macro_rules! param {
    (tunable Real $name:literal, $unit:expr, $start:expr, $descr:expr) => {
        $crate::Variable {
            variability: $crate::Variability::Tunable,
            ..$crate::param!(Real $name, $unit, $start, $descr)
        }
    };
    (Real $name:literal, $unit:expr, $start:expr, $descr:expr) => {
        $crate::Variable {
            name: $name,
            description: $descr,
            causality: $crate::Causality::Parameter,
            variability: $crate::Variability::Fixed,
            access: $crate::Access::Real {
                unit: $unit,
                start: $start,
                get: $crate::store::get_real,
                set: Some($crate::store::set_real),
            },
            dependencies: $crate::Dependencies::None,
        }
    };
    (Integer $name:literal, $start:expr, $descr:expr) => {
        $crate::Variable {
            name: $name,
            description: $descr,
            causality: $crate::Causality::Parameter,
            variability: $crate::Variability::Fixed,
            access: $crate::Access::Integer {
                start: $start,
                get: $crate::store::get_integer,
                set: Some($crate::store::set_integer),
            },
            dependencies: $crate::Dependencies::None,
        }
    };
    (Boolean $name:literal, $start:expr, $descr:expr) => {
        $crate::Variable {
            name: $name,
            description: $descr,
            causality: $crate::Causality::Parameter,
            variability: $crate::Variability::Fixed,
            access: $crate::Access::Boolean {
                start: $start,
                get: $crate::store::get_boolean,
                set: Some($crate::store::set_boolean),
            },
            dependencies: $crate::Dependencies::None,
        }
    };
    (String $name:literal, $start:expr, $choices:expr, $descr:expr) => {
        $crate::Variable {
            name: $name,
            description: $descr,
            causality: $crate::Causality::Parameter,
            variability: $crate::Variability::Fixed,
            access: $crate::Access::String {
                start: $start,
                choices: $choices,
                get: $crate::store::get_string,
                set: Some($crate::store::set_string),
            },
            dependencies: $crate::Dependencies::None,
        }
    };
}
