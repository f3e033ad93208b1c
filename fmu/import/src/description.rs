//! `modelDescription.xml` of an FMI 2.0 FMU, parsed with `roxmltree`: the model's identity, its
//! Co-Simulation capabilities and its scalar variables.

use crate::error::ImportError;
use std::path::Path;

/// A variable's type: the export layer's (`<Enumeration>` is read as `Integer`, which FMI 2.0
/// accesses it as).
pub use amsim_fmi2::variable::VarType;

/// One `<ScalarVariable>`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarVariable {
    /// `name`.
    pub name: String,
    /// `valueReference`.
    pub vr: u32,
    /// `causality` (default `local`).
    pub causality: String,
    /// `variability` (default `continuous`).
    pub variability: String,
    /// The type element.
    pub ty: VarType,
    /// The `start` attribute, if any.
    pub start: Option<String>,
}

/// The `<CoSimulation>` element.
#[derive(Debug, Clone, PartialEq)]
pub struct CoSimulation {
    /// `modelIdentifier`: the library's file stem.
    pub model_identifier: String,
    /// `canHandleVariableCommunicationStepSize`.
    pub variable_step: bool,
}

/// What the importer needs of `modelDescription.xml`.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDescription {
    /// `modelName`.
    pub model_name: String,
    /// `guid`.
    pub guid: String,
    /// The Co-Simulation interface.
    pub co_simulation: CoSimulation,
    /// `<DefaultExperiment stepSize>`, if given.
    pub default_step: Option<f64>,
    /// Every scalar variable, in file order.
    pub variables: Vec<ScalarVariable>,
}

impl ModelDescription {
    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// Parse the text of `modelDescription.xml` of the FMU at `path` (for messages). Refuses
    /// FMI versions other than 2.0 and FMUs without a Co-Simulation interface.
    pub fn parse(path: &Path, xml: &str) -> Result<Self, ImportError> {
        let bad = |reason: String| ImportError::Description {
            path: path.to_path_buf(),
            reason,
        };
        let doc = roxmltree::Document::parse(xml).map_err(|e| bad(e.to_string()))?;
        let root = doc.root_element();
        if root.tag_name().name() != "fmiModelDescription" {
            return Err(bad(format!(
                "the root element is <{}>, not <fmiModelDescription>",
                root.tag_name().name()
            )));
        }
        let version = root.attribute("fmiVersion").unwrap_or("").to_string();
        if version != "2.0" {
            return Err(ImportError::Version {
                path: path.to_path_buf(),
                version: if version.is_empty() {
                    "(no fmiVersion attribute)".into()
                } else {
                    version
                },
            });
        }
        let model_name = root
            .attribute("modelName")
            .ok_or_else(|| bad("no modelName attribute".into()))?
            .to_string();
        let guid = root
            .attribute("guid")
            .ok_or_else(|| bad("no guid attribute".into()))?
            .to_string();
        let child = |name: &str| root.children().find(|n| n.has_tag_name(name));
        let cs = child("CoSimulation").ok_or_else(|| ImportError::ModelExchangeOnly {
            path: path.to_path_buf(),
            model: model_name.clone(),
        })?;
        let co_simulation = CoSimulation {
            model_identifier: cs
                .attribute("modelIdentifier")
                .ok_or_else(|| bad("<CoSimulation> has no modelIdentifier".into()))?
                .to_string(),
            variable_step: cs.attribute("canHandleVariableCommunicationStepSize") == Some("true"),
        };
        let default_step =
            match child("DefaultExperiment").and_then(|d| d.attribute("stepSize")) {
                Some(s) => Some(s.trim().parse::<f64>().map_err(|_| {
                    bad(format!("DefaultExperiment stepSize `{s}` is not a number"))
                })?),
                None => None,
            };
        let mut variables = Vec::new();
        if let Some(mv) = child("ModelVariables") {
            for sv in mv.children().filter(|n| n.has_tag_name("ScalarVariable")) {
                let name = sv
                    .attribute("name")
                    .ok_or_else(|| bad("a <ScalarVariable> has no name".into()))?;
                let vr = sv
                    .attribute("valueReference")
                    .and_then(|v| v.trim().parse::<u32>().ok())
                    .ok_or_else(|| bad(format!("variable `{name}` has no valid valueReference")))?;
                let (ty, elem) = sv
                    .children()
                    .filter(|n| n.is_element())
                    .find_map(|n| {
                        let ty = match n.tag_name().name() {
                            "Real" => VarType::Real,
                            "Integer" | "Enumeration" => VarType::Integer,
                            "Boolean" => VarType::Boolean,
                            "String" => VarType::String,
                            _ => return None,
                        };
                        Some((ty, n))
                    })
                    .ok_or_else(|| bad(format!("variable `{name}` has no type element")))?;
                variables.push(ScalarVariable {
                    name: name.to_string(),
                    vr,
                    causality: sv.attribute("causality").unwrap_or("local").to_string(),
                    variability: sv
                        .attribute("variability")
                        .unwrap_or("continuous")
                        .to_string(),
                    ty,
                    start: elem.attribute("start").map(str::to_string),
                });
            }
        }
        Ok(Self {
            model_name,
            guid,
            co_simulation,
            default_step,
            variables,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(xml: &str) -> Result<ModelDescription, ImportError> {
        ModelDescription::parse(Path::new("t.fmu"), xml)
    }

    #[test]
    fn reads_variables_and_capabilities() {
        let d = parse(
            r#"<?xml version="1.0"?><fmiModelDescription fmiVersion="2.0" modelName="pd" guid="g">
            <CoSimulation modelIdentifier="pdlib" canHandleVariableCommunicationStepSize="true"/>
            <DefaultExperiment stepSize="0.001"/>
            <ModelVariables>
              <ScalarVariable name="x" valueReference="3" causality="input"><Real start="0"/></ScalarVariable>
              <ScalarVariable name="mode" valueReference="1" causality="parameter" variability="fixed"><Enumeration declaredType="M" start="2"/></ScalarVariable>
            </ModelVariables></fmiModelDescription>"#,
        )
        .unwrap();
        assert_eq!(d.model_name, "pd");
        assert_eq!(d.co_simulation.model_identifier, "pdlib");
        assert!(d.co_simulation.variable_step);
        assert_eq!(d.default_step, Some(0.001));
        let x = d.variable("x").unwrap();
        assert_eq!(
            (x.vr, x.ty, x.causality.as_str()),
            (3, VarType::Real, "input")
        );
        assert_eq!(d.variable("mode").unwrap().ty, VarType::Integer);
        assert_eq!(d.variable("mode").unwrap().start.as_deref(), Some("2"));
    }

    #[test]
    fn refuses_other_versions_and_model_exchange_only() {
        let v1 = parse(r#"<fmiModelDescription fmiVersion="1.0" modelName="a" guid="g"/>"#);
        assert!(v1
            .unwrap_err()
            .to_string()
            .contains("FMI 1.0 FMUs are not supported"));
        let v3 = parse(
            r#"<fmiModelDescription fmiVersion="3.0" modelName="a" instantiationToken="g"/>"#,
        );
        assert!(v3.unwrap_err().to_string().contains("FMI 3.0"));
        let me = parse(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="a" guid="g"><ModelExchange modelIdentifier="a"/></fmiModelDescription>"#,
        );
        assert!(me.unwrap_err().to_string().contains("Model Exchange only"));
    }
}
