//! Typed values given as text (`--fmu-param NAME=VALUE`, a scenario's value) and setting them.

use crate::description::VarType;
use crate::error::ImportError;
use crate::instance::Instance;

/// A value of one of the FMI 2.0 types.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// Real.
    Real(f64),
    /// Integer (or Enumeration).
    Integer(i32),
    /// Boolean.
    Boolean(bool),
    /// String.
    String(String),
}

impl Value {
    /// `text` read as a value of type `ty` (`true`/`false`/`1`/`0` for Boolean; a String is taken
    /// as written, without surrounding double quotes if it has them), or `None`.
    pub fn parse(ty: VarType, text: &str) -> Option<Self> {
        let t = text.trim();
        match ty {
            VarType::Real => t.parse::<f64>().ok().map(Self::Real),
            VarType::Integer => t.parse::<i32>().ok().map(Self::Integer),
            VarType::Boolean => match t {
                "true" | "1" => Some(Self::Boolean(true)),
                "false" | "0" => Some(Self::Boolean(false)),
                _ => None,
            },
            VarType::String => Some(Self::String(
                t.strip_prefix('"')
                    .and_then(|s| s.strip_suffix('"'))
                    .unwrap_or(text)
                    .to_string(),
            )),
        }
    }
}

impl Instance {
    /// Set one variable.
    pub fn set_value(&mut self, vr: u32, v: &Value) -> Result<(), ImportError> {
        match v {
            Value::Real(x) => self.set_real(&[vr], &[*x]),
            Value::Integer(i) => self.set_integer(&[vr], &[*i]),
            Value::Boolean(b) => self.set_boolean(&[vr], &[*b]),
            Value::String(s) => self.set_string(&[vr], &[s.as_str()]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_each_type_and_refuses_garbage() {
        assert_eq!(
            Value::parse(VarType::Real, "1e-3"),
            Some(Value::Real(0.001))
        );
        assert_eq!(Value::parse(VarType::Integer, "7"), Some(Value::Integer(7)));
        assert_eq!(Value::parse(VarType::Integer, "7.5"), None);
        assert_eq!(
            Value::parse(VarType::Boolean, "true"),
            Some(Value::Boolean(true))
        );
        assert_eq!(Value::parse(VarType::Boolean, "yes"), None);
        assert_eq!(
            Value::parse(VarType::String, "\"a b\""),
            Some(Value::String("a b".into()))
        );
    }
}
