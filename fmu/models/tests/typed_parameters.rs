//! Parameters reach the scenario as typed values (`Scenario::with_values`), not as text, and
//! the result is what the earlier text path gave, bit for bit: the expectation here is that
//! path itself, re-created from its parts (each parameter that differs from its start value
//! written as `key=<format_real / literal>`, `simulation.duration` set to h, and the lot parsed
//! by `Scenario::parse`, the CLI's `--set`). Every scenario-key parameter of both FMUs is set
//! to values chosen to catch a lossy path (the next float up, `0.1 + 0.2`, `-0.0`, the
//! smallest subnormal, huge and tiny magnitudes, π) and to values the validator refuses; a
//! scenario that is accepted must be the same bit for bit (its `Debug` form prints every float
//! in its shortest round-trip form, `-0.0` included), a refusal must name the same parameter
//! with the same reason. Mixed sets of several parameters (seeded) check that the first
//! refused one is named, as before.

use amsim_controller::scenario::ScenarioError;
use amsim_controller::Scenario;
use amsim_fmi2::snapshot::Value;
use amsim_fmi2::store::HasParams;
use amsim_fmi2::variable::{format_real, Access, Causality};
use amsim_fmi2::{Model, ModelError, VariableTable};
use amsim_fmu_models::adapter::{Adapter, ScenarioModel};
use amsim_fmu_models::controller::Controller;
use amsim_fmu_models::params;
use amsim_fmu_models::plant::Plant;

/// The earlier text path: `key=value` overrides → `Scenario::parse`.
fn text_path<M: HasParams>(m: &M, is_key: impl Fn(&str) -> bool) -> Result<Scenario, String> {
    let vars = M::variables();
    let mut ov: Vec<String> = m
        .params()
        .iter()
        .filter_map(|(vr, v)| {
            let var = &vars[vr as usize];
            (var.causality == Causality::Parameter && is_key(var.name) && !is_start(&var.access, v))
                .then(|| format!("{}={}", var.name, literal(v)))
        })
        .collect();
    let h = ov
        .iter()
        .find_map(|o| o.strip_prefix("simulation.h="))
        .map(str::to_string)
        .unwrap_or_else(|| format_real(Scenario::paper().simulation.h));
    ov.push(format!("simulation.duration={h}"));
    Scenario::parse("", "t", &ov).map_err(|e| match e {
        ScenarioError::Override { arg, message } => ModelError::Parameter {
            name: arg,
            reason: message,
        }
        .to_string(),
        other => ModelError::Configuration {
            source: Box::new(other),
        }
        .to_string(),
    })
}

/// Whether `v` is the variable's start value (a Real in bits: `-0.0` is not `0.0`).
fn is_start<M>(access: &Access<M>, v: &Value) -> bool {
    match (access, v) {
        (Access::Real { start, .. }, Value::Real(x)) => start.to_bits() == x.to_bits(),
        (Access::Integer { start, .. }, Value::Integer(x)) => start == x,
        (Access::Boolean { start, .. }, Value::Boolean(x)) => start == x,
        (Access::String { start, .. }, Value::String(x)) => start == x,
        _ => false,
    }
}

/// The value as the text path wrote it.
fn literal(v: &Value) -> String {
    match v {
        Value::Real(x) => format_real(*x),
        Value::Integer(i) => i.to_string(),
        Value::Boolean(b) => b.to_string(),
        Value::String(s) => toml::Value::String(s.clone()).to_string(),
    }
}

/// The typed path, as the adapter takes it.
fn typed_path<S: ScenarioModel>(m: &Adapter<S>) -> Result<Scenario, String> {
    params::scenario(m, "t", S::is_scenario_key, false).map_err(|e| e.to_string())
}

/// Values to try for a parameter with start value `start`.
fn trials<M>(access: &Access<M>) -> Vec<Value> {
    match access {
        Access::Real { start, .. } => {
            let s = *start;
            let mut v = vec![
                s,
                f64::from_bits(s.to_bits() + 1),
                -s,
                s * 3.0 + 0.1,
                0.1 + 0.2,
                -0.0,
                0.0,
                f64::from_bits(1),
                -f64::from_bits(1),
                1e300,
                -1e-300,
                std::f64::consts::PI,
                -7.25,
            ];
            v.dedup_by(|a, b| a.to_bits() == b.to_bits());
            v.into_iter().map(Value::Real).collect()
        }
        Access::Integer { start, .. } => [*start, start + 1, 0, -1, 3, 1001, i32::MAX]
            .into_iter()
            .map(Value::Integer)
            .collect(),
        Access::Boolean { start, .. } => vec![Value::Boolean(!start), Value::Boolean(*start)],
        Access::String { start, choices, .. } => choices
            .iter()
            .map(|c| Value::String(c.to_string()))
            .chain([
                Value::String(format!("{start}x")),
                Value::String("1.5".into()),
                Value::String(String::new()),
                Value::String("long ".repeat(100)),
            ])
            .collect(),
    }
}

fn agree<S: ScenarioModel>(m: &Adapter<S>, what: &str) -> (bool, bool) {
    let (typed, text) = (typed_path(m), text_path(m, S::is_scenario_key));
    match (&typed, &text) {
        (Ok(a), Ok(b)) => assert_eq!(format!("{a:?}"), format!("{b:?}"), "{what}"),
        (Err(a), Err(b)) => assert_eq!(a, b, "{what}"),
        _ => panic!("{what}: typed {typed:?} but text {text:?}"),
    }
    (typed.is_ok(), typed.is_err())
}

/// Every scenario-key parameter of model `S`, one at a time, then seeded mixes.
fn every_parameter_agrees<S: ScenarioModel>() {
    let vars = Adapter::<S>::variables();
    let keys: Vec<usize> = (0..vars.len())
        .filter(|&i| vars[i].causality == Causality::Parameter && S::is_scenario_key(vars[i].name))
        .collect();
    assert!(keys.len() > 20, "{}: {} scenario keys", S::NAME, keys.len());
    let (mut accepted, mut refused) = (0, 0);
    for &i in &keys {
        for value in trials(&vars[i].access) {
            let mut m = Adapter::<S>::new();
            m.params_mut().set(i as u32, value.clone());
            let (ok, err) = agree(&m, &format!("{} = {value:?}", vars[i].name));
            accepted += usize::from(ok);
            refused += usize::from(err);
        }
    }
    // Both outcomes were exercised for the model.
    assert!(
        accepted > keys.len() && refused > 10,
        "{accepted} accepted, {refused} refused"
    );
    // Several parameters at once: the first refused (in value-reference order) is named.
    let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
    let mut next = |n: usize| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed % n as u64) as usize
    };
    for round in 0..300 {
        let mut m = Adapter::<S>::new();
        for _ in 0..4 {
            let i = keys[next(keys.len())];
            let t = trials(&vars[i].access);
            m.params_mut().set(i as u32, t[next(t.len())].clone());
        }
        agree(&m, &format!("{} mix {round}", S::NAME));
    }
    eprintln!(
        "{}: {} scenario keys, {accepted} accepted and {refused} refused single values agree",
        S::NAME,
        keys.len()
    );
}

#[test]
fn controller_parameters_reach_the_scenario_as_the_text_path_gave_them() {
    every_parameter_agrees::<Controller>();
}

#[test]
fn plant_parameters_reach_the_scenario_as_the_text_path_gave_them() {
    every_parameter_agrees::<Plant>();
}

#[test]
fn a_refused_value_names_the_parameter_and_its_value() {
    let vars = Adapter::<Controller>::variables();
    let vr = vars
        .iter()
        .position(|v| v.name == "cngftsm.position.epsilon")
        .unwrap();
    let mut m = Adapter::<Controller>::new();
    m.params_mut().set(vr as u32, Value::Real(-0.5));
    let e = typed_path(&m).unwrap_err();
    assert!(
        e.starts_with("parameter cngftsm.position.epsilon=-0.5: ") && e.contains("> 0"),
        "{e}"
    );
}
