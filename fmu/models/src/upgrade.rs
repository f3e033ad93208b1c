//! Helpers for reading FMU states of an earlier interface version: the settable values saved
//! under the earlier variable list, mapped by name onto today's table (a variable that is new
//! gets its start value).

use amsim_fmi2::snapshot::Value;
use amsim_fmi2::variable::Access;
use amsim_fmi2::{ModelError, VariableTable};

/// The start value of a settable variable (`None` for outputs and other read-only ones).
pub fn settable_start<M>(access: &Access<M>) -> Option<Value> {
    match access {
        Access::Real {
            set: Some(_),
            start,
            ..
        } => Some(Value::Real(*start)),
        Access::Integer {
            set: Some(_),
            start,
            ..
        } => Some(Value::Integer(*start)),
        Access::Boolean {
            set: Some(_),
            start,
            ..
        } => Some(Value::Boolean(*start)),
        Access::String {
            set: Some(_),
            start,
            ..
        } => Some(Value::String(start.to_string())),
        _ => None,
    }
}

/// Today's settable values of `M`, in table order, from `old` (the values saved under the
/// earlier interface whose settable variables were `old_names`, in that order): a variable of
/// both takes the saved value, a new one its start value. Fails if the counts differ or a
/// name of the earlier interface is no longer settable.
pub fn values_by_name<M: VariableTable>(
    old_names: &[&str],
    old: Vec<Value>,
) -> Result<Vec<Value>, ModelError> {
    if old.len() != old_names.len() {
        return Err(ModelError::State {
            reason: format!(
                "it holds {} variable values, the earlier interface had {} settable variables",
                old.len(),
                old_names.len()
            ),
        });
    }
    let mut saved: Vec<(&str, Option<Value>)> = old_names
        .iter()
        .copied()
        .zip(old.into_iter().map(Some))
        .collect();
    let mut out = Vec::new();
    for var in M::variables() {
        let Some(start) = settable_start(&var.access) else {
            continue;
        };
        let value = saved
            .iter_mut()
            .find(|(n, _)| *n == var.name)
            .and_then(|(_, v)| v.take())
            .unwrap_or(start);
        out.push(value);
    }
    if let Some((name, _)) = saved.iter().find(|(_, v)| v.is_some()) {
        return Err(ModelError::State {
            reason: format!("`{name}` of the earlier interface is no longer a settable variable"),
        });
    }
    Ok(out)
}
