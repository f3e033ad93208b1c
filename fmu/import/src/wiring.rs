//! Wiring an FMU by name: its inputs to the signals the master provides, the outputs the master
//! wants to its outputs, `NAME=COLUMN` renames and `NAME=VALUE` parameters. Every problem is
//! collected into one [`WiringError`] before anything runs.

use crate::description::{ModelDescription, VarType};
use crate::value::Value;

/// A signal the master can feed into an FMU input.
#[derive(Debug, Clone, Copy)]
pub struct Source<'a> {
    /// Its name (a CSV column name, or an alias).
    pub name: &'a str,
    /// Its type.
    pub ty: VarType,
}

/// An output the master reads.
#[derive(Debug, Clone, Copy)]
pub struct Wanted<'a> {
    /// Its name (a CSV column name).
    pub name: &'a str,
    /// Its type.
    pub ty: VarType,
    /// Whether the run cannot go without it.
    pub required: bool,
}

/// What to wire.
#[derive(Debug, Clone, Default)]
pub struct Request<'a> {
    /// Signals for the FMU's inputs.
    pub sources: &'a [Source<'a>],
    /// Outputs to read.
    pub wanted: &'a [Wanted<'a>],
    /// `FMU_NAME=COLUMN` renames.
    pub maps: &'a [(String, String)],
    /// `NAME=VALUE` parameters (or inputs held at a value) given by the user.
    pub params: &'a [(String, String)],
    /// Values for parameters the FMU has under these names, applied unless `params` sets them
    /// (the scenario's values for an FMU that takes scenario keys); skipped if the FMU's type
    /// does not read them.
    pub defaults: &'a [(String, String)],
    /// The master's communication step, s.
    pub step: f64,
}

/// The result: value references per connection.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Wiring {
    /// `(value reference, index into Request::sources)` of each connected Real input.
    pub real_inputs: Vec<(u32, usize)>,
    /// `(value reference, index into Request::sources)` of each connected Boolean input.
    pub boolean_inputs: Vec<(u32, usize)>,
    /// `(value reference, index into Request::wanted)` of each output found.
    pub outputs: Vec<(u32, usize)>,
    /// Parameters and held inputs to set before initialisation: `(name, value reference, value)`.
    pub params: Vec<(String, u32, Value)>,
}

/// Everything that keeps an FMU from being wired.
#[derive(Debug, Clone, thiserror::Error)]
#[error("FMU `{model}` cannot be used ({} problem{}):\n  - {}", problems.len(), if problems.len() == 1 { "" } else { "s" }, problems.join("\n  - "))]
pub struct WiringError {
    /// `modelName`.
    pub model: String,
    /// One line per problem.
    pub problems: Vec<String>,
}

/// Wire `d` as `req` asks.
pub fn wire(d: &ModelDescription, req: &Request<'_>) -> Result<Wiring, WiringError> {
    let mut problems = Vec::new();
    let mut w = Wiring::default();
    let source = |name: &str| req.sources.iter().position(|s| s.name == name);
    let wanted = |name: &str| req.wanted.iter().position(|s| s.name == name);
    for (fmu_name, column) in req.maps {
        if d.variable(fmu_name).is_none() {
            problems.push(format!(
                "--map {fmu_name}={column}: the FMU has no variable `{fmu_name}`"
            ));
        }
        if source(column).is_none() && wanted(column).is_none() {
            problems.push(format!(
                "--map {fmu_name}={column}: `{column}` is not a signal of this run (inputs: {}; outputs: {})",
                names(req.sources.iter().map(|s| s.name)),
                names(req.wanted.iter().map(|s| s.name))
            ));
        }
    }
    fn column_of<'b>(maps: &'b [(String, String)], fmu_name: &'b str) -> &'b str {
        maps.iter()
            .find(|(f, _)| f == fmu_name)
            .map_or(fmu_name, |(_, c)| c.as_str())
    }
    // Parameters given by the user.
    for (name, text) in req.params {
        match d.variable(name) {
            None => problems.push(format!(
                "--fmu-param {name}={text}: the FMU has no variable `{name}`"
            )),
            Some(v)
                if !matches!(v.causality.as_str(), "parameter" | "input")
                    || v.variability == "constant" =>
            {
                problems.push(format!(
                    "--fmu-param {name}={text}: `{name}` is a {} {} variable, not a parameter or input",
                    v.variability, v.causality
                ));
            }
            Some(v) => match Value::parse(v.ty, text) {
                Some(val) => w.params.push((name.clone(), v.vr, val)),
                None => problems.push(format!(
                    "--fmu-param {name}={text}: `{text}` is not a valid {} value",
                    v.ty.xml()
                )),
            },
        }
    }
    for (name, text) in req.defaults {
        if req.params.iter().any(|(n, _)| n == name) {
            continue;
        }
        if let Some(v) = d.variable(name).filter(|v| v.causality == "parameter") {
            match Value::parse(v.ty, text) {
                Some(val) => w.params.push((name.clone(), v.vr, val)),
                None => {
                    tracing::debug!(fmu = %d.model_name, name, text, "a default does not fit the parameter's type; left at its start value")
                }
            }
        }
    }
    // Inputs.
    for v in d.variables.iter().filter(|v| v.causality == "input") {
        if req.params.iter().any(|(n, _)| *n == v.name) {
            continue; // held at the given value
        }
        let column = column_of(req.maps, &v.name);
        match source(column) {
            Some(i) if req.sources[i].ty != v.ty => problems.push(format!(
                "input `{}` is {} but the signal `{column}` is {}",
                v.name,
                v.ty.xml(),
                req.sources[i].ty.xml()
            )),
            Some(i) => match v.ty {
                VarType::Real => w.real_inputs.push((v.vr, i)),
                VarType::Boolean => w.boolean_inputs.push((v.vr, i)),
                _ => problems.push(format!(
                    "input `{}`: {} signals are not supported",
                    v.name,
                    v.ty.xml()
                )),
            },
            None => problems.push(format!(
                "input `{}` ({}) is not connected: no signal `{column}` (signals: {}); rename with \
                 --map {}=SIGNAL or hold it with --fmu-param {}=VALUE",
                v.name,
                v.ty.xml(),
                names(req.sources.iter().map(|s| s.name)),
                v.name,
                v.name
            )),
        }
    }
    // Outputs.
    for (i, want) in req.wanted.iter().enumerate() {
        let fmu_name = req
            .maps
            .iter()
            .find(|(_, c)| c == want.name)
            .map_or(want.name, |(f, _)| f.as_str());
        match d.variable(fmu_name) {
            Some(v) if v.causality == "output" => {
                if v.ty != want.ty {
                    problems.push(format!(
                        "output `{fmu_name}` is {} but `{}` must be {}",
                        v.ty.xml(),
                        want.name,
                        want.ty.xml()
                    ));
                } else {
                    w.outputs.push((v.vr, i));
                }
            }
            Some(v) if want.required => problems.push(format!(
                "`{fmu_name}` is {} {}, not an output (`{}` must come from an output)",
                if v.causality.starts_with(['a', 'e', 'i', 'o', 'u']) {
                    "an"
                } else {
                    "a"
                },
                v.causality,
                want.name
            )),
            None if want.required => problems.push(format!(
                "missing output `{}` ({}){}",
                want.name,
                want.ty.xml(),
                if fmu_name == want.name {
                    format!("; if the FMU names it otherwise, --map NAME={}", want.name)
                } else {
                    format!(" (mapped from `{fmu_name}`)")
                }
            )),
            _ => {}
        }
    }
    if !d.co_simulation.variable_step {
        if let Some(s) = d.default_step {
            if (s - req.step).abs() > 1e-6 * req.step {
                problems.push(format!(
                    "canHandleVariableCommunicationStepSize=false and its DefaultExperiment \
                     stepSize {s} s is not the run's sample period h = {} s",
                    req.step
                ));
            }
        }
    }
    if problems.is_empty() {
        Ok(w)
    } else {
        Err(WiringError {
            model: d.model_name.clone(),
            problems,
        })
    }
}

fn names<'a>(it: impl Iterator<Item = &'a str>) -> String {
    it.collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::description::{CoSimulation, ScalarVariable};

    fn var(name: &str, vr: u32, causality: &str, ty: VarType) -> ScalarVariable {
        ScalarVariable {
            name: name.into(),
            vr,
            causality: causality.into(),
            variability: if causality == "parameter" {
                "fixed"
            } else {
                "continuous"
            }
            .into(),
            ty,
            start: Some("0".into()),
        }
    }

    fn desc(vars: Vec<ScalarVariable>, variable_step: bool) -> ModelDescription {
        ModelDescription {
            model_name: "m".into(),
            guid: "g".into(),
            co_simulation: CoSimulation {
                model_identifier: "m".into(),
                variable_step,
            },
            default_step: Some(0.01),
            variables: vars,
        }
    }

    const SOURCES: &[Source<'static>] = &[
        Source {
            name: "x",
            ty: VarType::Real,
        },
        Source {
            name: "z",
            ty: VarType::Real,
        },
    ];
    const WANTED: &[Wanted<'static>] = &[
        Wanted {
            name: "U1",
            ty: VarType::Real,
            required: true,
        },
        Wanted {
            name: "s_x",
            ty: VarType::Real,
            required: false,
        },
    ];

    #[test]
    fn wires_by_name_and_through_maps() {
        let d = desc(
            vec![
                var("x", 0, "input", VarType::Real),
                var("height", 1, "input", VarType::Real),
                var("thrust", 2, "output", VarType::Real),
                var("kp", 3, "parameter", VarType::Real),
            ],
            true,
        );
        let maps = vec![
            ("height".to_string(), "z".to_string()),
            ("thrust".to_string(), "U1".to_string()),
        ];
        let params = vec![("kp".to_string(), "2.5".to_string())];
        let w = wire(
            &d,
            &Request {
                sources: SOURCES,
                wanted: WANTED,
                maps: &maps,
                params: &params,
                defaults: &[],
                step: 0.001,
            },
        )
        .unwrap();
        assert_eq!(w.real_inputs, vec![(0, 0), (1, 1)]);
        assert_eq!(w.outputs, vec![(2, 0)]);
        assert_eq!(w.params, vec![("kp".to_string(), 3, Value::Real(2.5))]);
    }

    #[test]
    fn lists_every_problem_at_once() {
        let d = desc(
            vec![
                var("x", 0, "input", VarType::Integer),
                var("w", 1, "input", VarType::Real),
                var("kp", 3, "parameter", VarType::Real),
            ],
            false,
        );
        let params = vec![("kp".to_string(), "fast".to_string())];
        let e = wire(
            &d,
            &Request {
                sources: SOURCES,
                wanted: WANTED,
                maps: &[],
                params: &params,
                defaults: &[],
                step: 0.001,
            },
        )
        .unwrap_err();
        let text = e.to_string();
        assert_eq!(e.problems.len(), 5, "{text}");
        assert!(
            text.contains("input `x` is Integer but the signal `x` is Real"),
            "{text}"
        );
        assert!(text.contains("input `w` (Real) is not connected"), "{text}");
        assert!(text.contains("missing output `U1`"), "{text}");
        assert!(text.contains("`fast` is not a valid Real value"), "{text}");
        assert!(
            text.contains("canHandleVariableCommunicationStepSize=false"),
            "{text}"
        );
    }
}
