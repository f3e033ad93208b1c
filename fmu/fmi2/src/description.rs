//! `modelDescription.xml`, generated from the model's [`ModelInfo`] and variable table (the
//! same table that defines the value references), in the element order of the FMI 2.0 schema.

use crate::logger::CATEGORIES;
use crate::model::Model;
use crate::variable::{format_real, Access, Causality, Dependencies, Variable};
use std::fmt::Write;

/// XML-escape `s` for an attribute value.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' => out.push_str("&#10;"),
            c => out.push(c),
        }
    }
    out
}

/// 1-based `ModelVariables` indices of the inputs an output depends on.
pub fn dependency_indices<M: Model>(var: &Variable<M>) -> Vec<usize> {
    let vars = M::variables();
    let inputs = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Input);
    match var.dependencies {
        Dependencies::None => Vec::new(),
        Dependencies::AllInputs => inputs.map(|(i, _)| i + 1).collect(),
        Dependencies::Inputs(names) => inputs
            .filter(|(_, v)| names.contains(&v.name))
            .map(|(i, _)| i + 1)
            .collect(),
    }
}

/// The complete `modelDescription.xml` of model `M`.
pub fn model_description<M: Model>() -> String {
    let info = M::INFO;
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" version="{}" generationTool="amsim-fmi2" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
        escape(info.model_name),
        escape(info.guid),
        escape(info.description),
        escape(info.version)
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="{}" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#,
        escape(info.model_identifier),
        M::CAN_HANDLE_VARIABLE_STEP
    );
    x.push_str("  <UnitDefinitions>\n");
    const BASE: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
    for (name, exps) in info.units {
        let _ = write!(x, r#"    <Unit name="{}"><BaseUnit"#, escape(name));
        for (b, e) in BASE.iter().zip(exps) {
            if *e != 0 {
                let _ = write!(x, r#" {b}="{e}""#);
            }
        }
        x.push_str("/></Unit>\n");
    }
    x.push_str("  </UnitDefinitions>\n  <LogCategories>\n");
    for (name, descr) in CATEGORIES {
        let _ = writeln!(
            x,
            r#"    <Category name="{name}" description="{}"/>"#,
            escape(descr)
        );
    }
    let (start, stop, step) = info.default_experiment;
    let _ = writeln!(
        x,
        r#"  </LogCategories>
  <DefaultExperiment startTime="{}" stopTime="{}" stepSize="{}"/>
  <ModelVariables>"#,
        format_real(start),
        format_real(stop),
        format_real(step)
    );
    for (vr, v) in M::variables().iter().enumerate() {
        let _ = write!(
            x,
            r#"    <!-- index {} --><ScalarVariable name="{}" valueReference="{vr}" description="{}" causality="{}" variability="{}""#,
            vr + 1,
            escape(v.name),
            escape(v.description),
            v.causality.xml(),
            v.variability.xml()
        );
        if v.causality != Causality::Input {
            if let Some(init) = v.initial() {
                let _ = write!(
                    x,
                    r#" initial="{}""#,
                    match init {
                        crate::variable::Initial::Exact => "exact",
                        crate::variable::Initial::Calculated => "calculated",
                    }
                );
            }
        }
        x.push('>');
        let _ = write!(x, "<{}", v.var_type().xml());
        if let Access::Real { unit: Some(u), .. } = v.access {
            let _ = write!(x, r#" unit="{}""#, escape(u));
        }
        if v.has_start() {
            let _ = write!(x, r#" start="{}""#, escape(&v.start_text()));
        }
        x.push_str("/></ScalarVariable>\n");
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
    let outputs: Vec<usize> = M::variables()
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, _)| i)
        .collect();
    for &i in &outputs {
        let deps = dependency_indices(&M::variables()[i]);
        let list = deps
            .iter()
            .map(|d| d.to_string())
            .collect::<Vec<_>>()
            .join(" ");
        let _ = writeln!(
            x,
            r#"      <Unknown index="{}" dependencies="{list}"/>"#,
            i + 1
        );
    }
    x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for &i in &outputs {
        let _ = writeln!(x, r#"      <Unknown index="{}"/>"#, i + 1);
    }
    x.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

/// A fingerprint of the interface: every variable's value reference, name, type, causality,
/// variability and unit, plus `state_layout` (a version the model bumps when its FMU-state
/// layout changes). The GUID must change whenever this does; models test that their GUID ends
/// in it.
pub fn interface_fingerprint<M: Model>(state_layout: u32) -> u64 {
    let mut s = format!("state-layout {state_layout}\n");
    for (vr, v) in M::variables().iter().enumerate() {
        let _ = writeln!(
            s,
            "{vr} {} {} {} {} {}",
            v.name,
            v.var_type().xml(),
            v.causality.xml(),
            v.variability.xml(),
            v.unit().unwrap_or("-")
        );
    }
    crate::hash::fnv1a64(s.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::escape;

    #[test]
    fn escapes_markup() {
        assert_eq!(
            escape(r#"a<b & "c">'"#),
            "a&lt;b &amp; &quot;c&quot;&gt;&apos;"
        );
    }
}
