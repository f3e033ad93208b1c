//! Parameters → an `amsim_controller::Scenario`. A parameter whose name is a scenario key
//! (`cngftsm.position.lambda`, `plant.m`, …) is set on the paper scenario at that key as a
//! typed value ([`Scenario::with_values`]: a Real is the same `f64`, bit for bit, never text),
//! so the scenario's own validation (ranges, odd exponents, enum names) checks it and its
//! error names the parameter.

use amsim_controller::limits::{MAX_H, MAX_INTERVALS, MAX_SUBSTEPS, MIN_H};
use amsim_controller::scenario::ScenarioError;
use amsim_controller::Scenario;
use amsim_fmi2::snapshot::Value;
use amsim_fmi2::store::HasParams;
use amsim_fmi2::variable::{format_real, Access, Causality};
use amsim_fmi2::{Bounds, ModelError, VariableTable};

/// The value as a TOML value of the same type (a Real keeps its bits).
pub fn toml_value(v: &Value) -> toml::Value {
    match v {
        Value::Real(x) => toml::Value::Float(*x),
        Value::Integer(i) => toml::Value::Integer(i64::from(*i)),
        Value::Boolean(b) => toml::Value::Boolean(*b),
        Value::String(s) => toml::Value::String(s.clone()),
    }
}

/// A TOML value as a parameter error shows it (`1.8`, `true`, `"sat"`).
fn literal(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(x) => format_real(*x),
        other => other.to_string(),
    }
}

/// Whether `v` equals the variable's start value.
fn is_start<M>(access: &Access<M>, v: &Value) -> bool {
    match (access, v) {
        (Access::Real { start, .. }, Value::Real(x)) => start.to_bits() == x.to_bits(),
        (Access::Integer { start, .. }, Value::Integer(x)) => start == x,
        (Access::Boolean { start, .. }, Value::Boolean(x)) => start == x,
        (Access::String { start, .. }, Value::String(x)) => start == x,
        _ => false,
    }
}

/// The scenario-key parameters of `m` as `(key, value)` (all of them with `all`, otherwise
/// only those that differ from their start values), in value-reference order.
pub fn scenario_values<M: HasParams>(
    m: &M,
    is_key: impl Fn(&str) -> bool,
    all: bool,
) -> Vec<(&'static str, toml::Value)> {
    let vars = M::variables();
    m.params()
        .iter()
        .filter_map(|(vr, v)| {
            let var = &vars[vr as usize];
            (var.causality == Causality::Parameter
                && is_key(var.name)
                && (all || !is_start(&var.access, v)))
            .then(|| (var.name, toml_value(v)))
        })
        .collect()
}

/// The scenario the parameters of `m` describe. FMUs have no duration of their own (the
/// importer's stop time decides), so `simulation.duration` is set to one period to keep the
/// scenario's whole-periods check out of the way.
pub fn scenario<M: HasParams>(
    m: &M,
    source: &str,
    is_key: impl Fn(&str) -> bool,
    all: bool,
) -> Result<Scenario, ModelError> {
    let mut values = scenario_values(m, &is_key, all);
    let h = values.iter().find(|(k, _)| *k == "simulation.h").map_or(
        toml::Value::Float(Scenario::paper().simulation.h),
        |(_, v)| v.clone(),
    );
    values.push(("simulation.duration", h));
    Scenario::with_values("", source, values.iter().map(|(k, v)| (*k, v.clone()))).map_err(|e| {
        match e {
            ScenarioError::Value { key, message } => {
                // Named as `key=value`, cut as the scenario cuts what it echoes.
                let shown = values.iter().find(|(k, _)| *k == key).map(|(k, v)| {
                    amsim_controller::echo::cut(&format!("{k}={}", literal(v))).into_owned()
                });
                ModelError::Parameter {
                    name: shown.unwrap_or(key),
                    reason: message,
                }
            }
            other => ModelError::Configuration {
                source: Box::new(other),
            },
        }
    })
}

/// Value of the String parameter called `name`.
pub fn string_param<M: HasParams>(m: &M, name: &str) -> String {
    find(m, name)
        .and_then(|v| match v {
            Value::String(s) => Some(s.clone()),
            _ => None,
        })
        .unwrap_or_default()
}

/// Value of the Boolean parameter called `name`.
pub fn bool_param<M: HasParams>(m: &M, name: &str) -> bool {
    matches!(find(m, name), Some(Value::Boolean(true)))
}

/// Value of the Real parameter called `name`.
pub fn real_param<M: HasParams>(m: &M, name: &str) -> f64 {
    match find(m, name) {
        Some(Value::Real(x)) => *x,
        _ => f64::NAN,
    }
}

/// Value of the Integer parameter called `name`.
pub fn int_param<M: HasParams>(m: &M, name: &str) -> Option<i32> {
    match find(m, name) {
        Some(Value::Integer(i)) => Some(*i),
        _ => None,
    }
}

/// The name of the bound on the samples one `fmi2DoStep` may run (both FMUs).
pub const MAX_SAMPLES: &str = "fmu.max_samples_per_step";

/// The default of [`MAX_SAMPLES`]: 10⁶ samples (1000 s at the paper's 1 ms; a few seconds of
/// computing) per call.
pub const MAX_SAMPLES_DEFAULT: i32 = 1_000_000;

/// Fails, naming the bound, if a step of `step` s would run `count` samples, more than
/// [`MAX_SAMPLES`] allows (a huge step returns `fmi2Error` instead of blocking the master).
pub fn check_max_samples<M: HasParams>(m: &M, count: u64, step: f64) -> Result<(), ModelError> {
    let max = int_param(m, MAX_SAMPLES).unwrap_or(MAX_SAMPLES_DEFAULT);
    if count > u64::try_from(max).unwrap_or(0) {
        return Err(ModelError::StepSize {
            got: step,
            rule: format!(
                "would run {count} samples in one call, more than {MAX_SAMPLES} = {max}: take smaller steps or raise the parameter"
            ),
        });
    }
    Ok(())
}

/// Fails, naming it, if [`MAX_SAMPLES`] is not in 1 ..= [`MAX_INTERVALS`] (checked when the
/// model is built): one call costs at most what the longest run may cost.
pub fn validate_max_samples<M: HasParams>(m: &M) -> Result<(), ModelError> {
    match int_param(m, MAX_SAMPLES) {
        Some(v) if v < 1 || v as u64 > MAX_INTERVALS => Err(ModelError::Parameter {
            name: MAX_SAMPLES.to_string(),
            reason: format!(
                "must be in 1 ..= {MAX_INTERVALS} (MAX_INTERVALS, docs/scenarios.md), got {v}"
            ),
        }),
        _ => Ok(()),
    }
}

fn find<'a, M: HasParams>(m: &'a M, name: &str) -> Option<&'a Value> {
    let vr = M::variables().iter().position(|v| v.name == name)?;
    m.params().get(vr as u32)
}

/// The bounds (`min`/`max`) of variable `vr` of `M`: for a Real or Integer parameter that is a
/// scenario key (`is_key`), what the scenario validator admits on its own, found by asking
/// the validator itself ([`scenario_bounds`]), so the model description and the validation
/// cannot disagree; for [`MAX_SAMPLES`] the range [`validate_max_samples`] checks; none for
/// anything else.
pub fn parameter_bounds<M: VariableTable>(vr: usize, is_key: impl Fn(&str) -> bool) -> Bounds {
    let Some(v) = M::variables().get(vr) else {
        return Bounds::NONE;
    };
    if v.causality != Causality::Parameter {
        return Bounds::NONE;
    }
    if v.name == MAX_SAMPLES {
        return Bounds {
            min: Some(1.0),
            max: Some(MAX_INTERVALS as f64),
        };
    }
    match v.access {
        Access::Real { .. } if is_key(v.name) => scenario_bounds(v.name, false),
        Access::Integer { .. } if is_key(v.name) => scenario_bounds(v.name, true),
        _ => Bounds::NONE,
    }
}

/// The bounds the scenario validator puts on the scenario key `name` (an integer key if
/// `integer`), asked of the validator: the key alone is set (on the paper scenario) to the
/// smallest negative, zero and the smallest positive value of its type (−5e−324, 0, 5e−324
/// for a real; −1, 0, 1 for an integer), and the values its own check refuses tell the bound:
/// `≥ 0` (min 0), `> 0` (min the smallest positive value, so `min ..` is exactly `> 0`), `< 0`
/// (max the largest negative value) or none. Cross-field checks are not bounds of one key and
/// are left to initialization, except the documented limits of `simulation.h` and
/// `simulation.substeps` (docs/scenarios.md, Limits), which are single-key ranges.
pub fn scenario_bounds(name: &str, integer: bool) -> Bounds {
    match name {
        "simulation.h" => {
            return Bounds {
                min: Some(MIN_H),
                max: Some(MAX_H),
            }
        }
        "simulation.substeps" => {
            return Bounds {
                min: Some(1.0),
                max: Some(f64::from(MAX_SUBSTEPS)),
            }
        }
        _ => {}
    }
    let tiny = if integer { 1.0 } else { f64::from_bits(1) };
    let admits = |v: f64| {
        let value = if integer {
            toml::Value::Integer(v as i64)
        } else {
            toml::Value::Float(v)
        };
        !matches!(
            Scenario::with_values("", "bounds", [(name, value)]),
            Err(ScenarioError::Value { .. })
        )
    };
    match (admits(-tiny), admits(0.0), admits(tiny)) {
        (false, true, _) => Bounds {
            min: Some(0.0),
            max: None,
        },
        (false, false, true) => Bounds {
            min: Some(tiny),
            max: None,
        },
        (true, false, false) => Bounds {
            min: None,
            max: Some(-tiny),
        },
        (true, true, false) => Bounds {
            min: None,
            max: Some(0.0),
        },
        _ => Bounds::NONE,
    }
}
