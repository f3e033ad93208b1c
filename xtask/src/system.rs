//! The system files of the closed loop, generated from the variable tables of
//! [`amsim_fmu_models::MODELS`] so they cannot drift from the FMUs:
//!
//! - `amsim_closed_loop.ssp` (SSP 1.0): `SystemStructure.ssd` with every FMU as a component
//!   (`resources/<id>.fmu`), every connection by name (an output of one FMU to the input of the
//!   same name of another), the default experiment 0–50 s with libcosim's fixed-step
//!   annotation at 1 ms, and one parameter set `resources/<id>.ssv` per component holding every
//!   parameter at its start value (the paper's);
//! - `OspSystemStructure.xml` (libcosim's own format) beside the FMUs, with the same
//!   connections.

use amsim_fmi2::description::escape;
use amsim_fmi2::variable::Causality;
use amsim_fmu_models::registry::Port;
use amsim_fmu_models::{FmuModel, MODELS};
use anyhow::{Context, Result};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// The SSP archive's file name.
pub const SSP_FILE: &str = "amsim_closed_loop.ssp";
/// The OSP system structure's file name.
pub const OSP_FILE: &str = "OspSystemStructure.xml";
/// Default experiment: start, stop, base step, s.
pub const EXPERIMENT: (f64, f64, f64) = (0.0, 50.0, 0.001);

/// A component's name in the system files: the identifier without `amsim_`.
pub fn component_name(m: &FmuModel) -> &'static str {
    m.identifier.strip_prefix("amsim_").unwrap_or(m.identifier)
}

/// One connection: (from component, output) → (to component, input).
pub type Connection = (&'static str, &'static str, &'static str, &'static str);

/// Every connection by name between the components of `models`, with the ports it uses.
pub fn connections(models: &[FmuModel]) -> Vec<Connection> {
    let ports: Vec<Vec<Port>> = models.iter().map(|m| (m.ports)()).collect();
    let mut out = Vec::new();
    for (a, pa) in models.iter().zip(&ports) {
        for (b, pb) in models.iter().zip(&ports) {
            if a.identifier == b.identifier {
                continue;
            }
            for o in pa.iter().filter(|p| p.causality == Causality::Output) {
                if pb.iter().any(|i| {
                    i.causality == Causality::Input && i.name == o.name && i.var_type == o.var_type
                }) {
                    out.push((component_name(a), o.name, component_name(b), o.name));
                }
            }
        }
    }
    out
}

fn ssc_type(p: &Port) -> &'static str {
    p.var_type.xml()
}

/// `SystemStructure.ssd`.
pub fn ssd(models: &[FmuModel], version: &str) -> String {
    let links = connections(models);
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        r#"<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations" version="1.0" name="amsim_closed_loop" generationTool="amsim {}">"#,
        escape(version)
    );
    x.push_str("  <ssd:System name=\"amsim_closed_loop\" description=\"The aerial manipulator's controller and plant, wired by name (MODEL.md section 7)\">\n");
    x.push_str("    <ssd:Elements>\n");
    for m in models {
        let name = component_name(m);
        let ports = (m.ports)();
        let _ = writeln!(
            x,
            r#"      <ssd:Component name="{name}" type="application/x-fmu-sharedlibrary" source="resources/{}.fmu">"#,
            m.identifier
        );
        x.push_str("        <ssd:Connectors>\n");
        for p in &ports {
            let used = links
                .iter()
                .any(|l| (l.0 == name && l.1 == p.name) || (l.2 == name && l.3 == p.name));
            if !used {
                continue;
            }
            let kind = if p.causality == Causality::Output {
                "output"
            } else {
                "input"
            };
            let _ = writeln!(
                x,
                r#"          <ssd:Connector name="{}" kind="{kind}"><ssc:{}/></ssd:Connector>"#,
                escape(p.name),
                ssc_type(p)
            );
        }
        x.push_str("        </ssd:Connectors>\n");
        x.push_str("        <ssd:ParameterBindings>\n");
        let _ = writeln!(
            x,
            r#"          <ssd:ParameterBinding source="resources/{}.ssv"/>"#,
            m.identifier
        );
        x.push_str("        </ssd:ParameterBindings>\n");
        x.push_str("      </ssd:Component>\n");
    }
    x.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for (a, o, b, i) in &links {
        let _ = writeln!(
            x,
            r#"      <ssd:Connection startElement="{a}" startConnector="{}" endElement="{b}" endConnector="{}"/>"#,
            escape(o),
            escape(i)
        );
    }
    x.push_str("    </ssd:Connections>\n  </ssd:System>\n");
    let (start, stop, step) = EXPERIMENT;
    let _ = writeln!(
        x,
        r#"  <ssd:DefaultExperiment startTime="{start:?}" stopTime="{stop:?}">"#
    );
    x.push_str(
        "    <ssd:Annotations>\n      <ssc:Annotation type=\"com.opensimulationplatform\">\n",
    );
    let _ = writeln!(
        x,
        r#"        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="{step:?}"/></osp:Algorithm>"#
    );
    x.push_str("      </ssc:Annotation>\n    </ssd:Annotations>\n  </ssd:DefaultExperiment>\n");
    x.push_str("</ssd:SystemStructureDescription>\n");
    x
}

/// The parameter set of `m`: every parameter at its start value.
pub fn ssv(m: &FmuModel) -> String {
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        r#"<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="paper">"#
    );
    x.push_str("  <ssv:Parameters>\n");
    for p in (m.ports)()
        .iter()
        .filter(|p| p.causality == Causality::Parameter)
    {
        let Some(v) = &p.start else { continue };
        let _ = writeln!(
            x,
            r#"    <ssv:Parameter name="{}"><ssv:{} value="{}"/></ssv:Parameter>"#,
            escape(p.name),
            p.var_type.xml(),
            escape(v)
        );
    }
    x.push_str("  </ssv:Parameters>\n</ssv:ParameterSet>\n");
    x
}

/// `OspSystemStructure.xml` for FMUs in the same folder.
pub fn osp(models: &[FmuModel]) -> String {
    let (start, _, step) = EXPERIMENT;
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str("<OspSystemStructure xmlns=\"http://opensimulationplatform.com/MSMI/OSPSystemStructure\" version=\"0.1\">\n");
    let _ = writeln!(x, "  <StartTime>{start:?}</StartTime>");
    let _ = writeln!(x, "  <BaseStepSize>{step:?}</BaseStepSize>");
    x.push_str("  <Algorithm>fixedStep</Algorithm>\n  <Simulators>\n");
    for m in models {
        let _ = writeln!(
            x,
            r#"    <Simulator name="{}" source="{}.fmu" stepSize="{step:?}"/>"#,
            component_name(m),
            m.identifier
        );
    }
    x.push_str("  </Simulators>\n  <Connections>\n");
    for (a, o, b, i) in connections(models) {
        let _ = writeln!(
            x,
            "    <VariableConnection>\n      <Variable simulator=\"{a}\" name=\"{}\"/>\n      <Variable simulator=\"{b}\" name=\"{}\"/>\n    </VariableConnection>",
            escape(o),
            escape(i)
        );
    }
    x.push_str("  </Connections>\n</OspSystemStructure>\n");
    x
}

/// Write both system files into `dir`, which holds the FMUs of [`MODELS`].
pub fn write_all(dir: &Path, time: zip::DateTime) -> Result<Vec<PathBuf>> {
    let version = env!("CARGO_PKG_VERSION");
    let mut entries = vec![(
        "SystemStructure.ssd".to_string(),
        ssd(MODELS, version).into_bytes(),
        0o644,
    )];
    for m in MODELS {
        let fmu = dir.join(format!("{}.fmu", m.identifier));
        let bytes = std::fs::read(&fmu).with_context(|| format!("reading {}", fmu.display()))?;
        entries.push((format!("resources/{}.fmu", m.identifier), bytes, 0o644));
        entries.push((
            format!("resources/{}.ssv", m.identifier),
            ssv(m).into_bytes(),
            0o644,
        ));
    }
    let ssp = dir.join(SSP_FILE);
    crate::package::write_entries(&ssp, entries, time)?;
    let osp_path = dir.join(OSP_FILE);
    std::fs::write(&osp_path, osp(MODELS))
        .with_context(|| format!("writing {}", osp_path.display()))?;
    Ok(vec![ssp, osp_path])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_connection_is_by_name_and_none_is_missing() {
        let links = connections(MODELS);
        let mut want: Vec<Connection> = ["U1", "U2", "U3", "U4"]
            .iter()
            .map(|n| ("controller", *n, "plant", *n))
            .collect();
        for n in [
            "x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r",
        ] {
            want.push(("plant", n, "controller", n));
        }
        want.push(("plant", "F_meas", "controller", "F_meas"));
        assert_eq!(links, want);
        let s = ssd(MODELS, "0.0.0");
        assert_eq!(s.matches("<ssd:Connection ").count(), 17);
        assert!(s.contains(r#"source="resources/amsim_plant.fmu""#));
        assert!(s.contains(r#"baseStepSize="0.001""#));
        assert!(s.contains(r#"stopTime="50.0""#));
        let o = osp(MODELS);
        assert_eq!(o.matches("<VariableConnection>").count(), 17);
    }

    #[test]
    fn parameter_sets_hold_every_parameter_at_the_paper_value() {
        let c = ssv(&MODELS[0]);
        assert!(c.contains(r#"<ssv:Parameter name="controller"><ssv:String value="cngftsm"/>"#));
        assert!(c.contains(r#"<ssv:Parameter name="plant.m"><ssv:Real value="1.8"/>"#));
        assert!(c.contains(r#"<ssv:Parameter name="observer.eta1"><ssv:Real value="-20.0"/>"#));
        assert!(!c.contains(r#"name="x""#), "an input in the parameter set");
        let p = ssv(&MODELS[1]);
        assert!(p.contains(r#"name="contact.enabled"><ssv:Boolean value="false"/>"#));
        let params = (MODELS[1].ports)()
            .iter()
            .filter(|p| p.causality == Causality::Parameter)
            .count();
        assert_eq!(p.matches("<ssv:Parameter ").count(), params);
    }
}
