//! The laws' gain parameter tables (`law::param`) against the scenario file they describe: every
//! gain key of every law's section is in exactly one table, the accessors read and write the
//! field the key names, and the declared bounds are the ones the scenario file enforces.

use amsim_controller::law::param::{Bound, ParamValue};
use amsim_controller::law::GAIN_PARAM_COUNT;
use amsim_controller::{ControllerKind, Scenario};

/// Every leaf key of the law sections of the paper scenario's TOML, with its value.
fn law_keys_of_the_file() -> Vec<(String, toml::Value)> {
    fn walk(prefix: &str, t: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
        for (k, v) in t {
            let key = format!("{prefix}{k}");
            match v {
                toml::Value::Table(t) => walk(&format!("{key}."), t, out),
                _ => out.push((key, v.clone())),
            }
        }
    }
    let table: toml::Table = toml::from_str(&Scenario::paper().to_toml()).unwrap();
    let mut out = Vec::new();
    for kind in ControllerKind::ALL {
        if let Some(toml::Value::Table(t)) = table.get(kind.name()) {
            walk(&format!("{}.", kind.name()), t, &mut out);
        }
    }
    out
}

fn toml_literal(v: ParamValue) -> String {
    match v {
        ParamValue::Real(x) => format!("{x:?}"),
        ParamValue::Integer(i) => i.to_string(),
    }
}

#[test]
fn every_gain_of_every_law_section_is_described_once_with_its_value() {
    let paper = Scenario::paper();
    let params = paper.gain_params();
    assert_eq!(params.len(), GAIN_PARAM_COUNT);
    let file = law_keys_of_the_file();
    assert_eq!(file.len(), params.len(), "{file:?}");
    for (key, value) in &file {
        let found: Vec<_> = params.iter().filter(|p| p.key == key).collect();
        assert_eq!(found.len(), 1, "{key} described {} times", found.len());
        let want = match value {
            toml::Value::Float(x) => ParamValue::Real(*x),
            toml::Value::Integer(i) => ParamValue::Integer(u32::try_from(*i).unwrap()),
            other => panic!("{key}: a gain is a number, not {other}"),
        };
        assert_eq!(found[0].value, want, "{key}");
        assert!(!found[0].description.is_empty(), "{key}");
    }
}

/// Setting a gain through its accessor gives the scenario that the same `--set key=value`
/// override gives: the accessor writes the field the key names, and only that one.
#[test]
fn the_accessors_write_the_field_their_key_names() {
    for p in Scenario::paper().gain_params() {
        let new = match p.value {
            ParamValue::Real(x) if p.bound == Bound::Negative => ParamValue::Real(x * 1.5),
            ParamValue::Real(x) => ParamValue::Real(x * 1.5 + 0.25),
            ParamValue::Integer(i) => ParamValue::Integer(i + 2),
        };
        let mut by_accessor = Scenario::paper();
        by_accessor.set_gain_param(p.key, new).unwrap();
        let arg = format!("{}={}", p.key, toml_literal(new));
        let by_key = Scenario::parse("", "test", &[arg]).unwrap();
        assert_eq!(by_accessor, by_key, "{}", p.key);
        assert_ne!(by_accessor, Scenario::paper(), "{}", p.key);
        let read = by_accessor.gain_params();
        assert_eq!(read.iter().find(|q| q.key == p.key).unwrap().value, new);
    }
    assert!(Scenario::paper()
        .set_gain_param("plant.m", ParamValue::Real(2.0))
        .is_err());
}

/// A value just outside a gain's declared bound is rejected by the scenario file and by the
/// accessor, one just inside is accepted by both.
#[test]
fn the_declared_bounds_are_the_scenario_files() {
    for p in Scenario::paper().gain_params() {
        let (outside, inside): (&[ParamValue], &[ParamValue]) = match p.bound {
            Bound::Positive => (&[ParamValue::Real(0.0)], &[ParamValue::Real(1e-3)]),
            Bound::NonNegative => (&[ParamValue::Real(-1e-3)], &[ParamValue::Real(0.0)]),
            Bound::Negative => (&[ParamValue::Real(0.0)], &[ParamValue::Real(-1e-3)]),
            Bound::OddPositive => (
                &[ParamValue::Integer(0), ParamValue::Integer(2)],
                &[ParamValue::Integer(1), ParamValue::Integer(7)],
            ),
        };
        for &v in outside {
            let arg = format!("{}={}", p.key, toml_literal(v));
            let e = Scenario::parse("", "test", std::slice::from_ref(&arg)).unwrap_err();
            assert!(e.to_string().contains(p.bound.text()), "{arg}: {e}");
            let e = Scenario::paper().set_gain_param(p.key, v).unwrap_err();
            assert!(e.to_string().contains(p.bound.text()), "{arg}: {e}");
        }
        for &v in inside {
            let arg = format!("{}={}", p.key, toml_literal(v));
            assert!(
                Scenario::parse("", "test", std::slice::from_ref(&arg)).is_ok(),
                "{arg}"
            );
            assert!(Scenario::paper().set_gain_param(p.key, v).is_ok(), "{arg}");
        }
        // The other type is refused by the accessor.
        let other = match p.value {
            ParamValue::Real(_) => ParamValue::Integer(1),
            ParamValue::Integer(_) => ParamValue::Real(1.0),
        };
        assert!(Scenario::paper().set_gain_param(p.key, other).is_err());
    }
}
