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

/// Civil date `(year, month, day)` of `days` since 1970-01-01 (Howard Hinnant's algorithm).
pub fn civil_from_days(days: i64) -> (i64, u8, u8) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u8;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u8;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

/// `generationDateAndTime` (xs:dateTime, UTC) of `SOURCE_DATE_EPOCH` seconds, the
/// reproducible-builds convention; `None` when it is unset or not a whole number ≥ 0 (the
/// attribute is then left out, so the description stays reproducible).
pub fn generation_date_time(source_date_epoch: Option<&str>) -> Option<String> {
    let secs: i64 = source_date_epoch?.trim().parse().ok().filter(|s| *s >= 0)?;
    let (y, mo, d) = civil_from_days(secs.div_euclid(86_400));
    let rem = secs.rem_euclid(86_400);
    Some(format!(
        "{y:04}-{mo:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    ))
}

/// The complete `modelDescription.xml` of model `M`, dated from `SOURCE_DATE_EPOCH` if set.
pub fn model_description<M: Model>() -> String {
    model_description_at::<M>(std::env::var("SOURCE_DATE_EPOCH").ok().as_deref())
}

/// 1-based `ModelVariables` indices of the knowns an initial unknown depends on: every
/// parameter (`initial="exact"`: a conservative superset, the model's outputs at
/// initialization are computed from its configuration) and the inputs it depends on directly.
pub fn initial_dependency_indices<M: Model>(var: &Variable<M>) -> Vec<usize> {
    let mut deps: Vec<usize> = M::variables()
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Parameter)
        .map(|(i, _)| i + 1)
        .chain(dependency_indices(var))
        .collect();
    deps.sort_unstable();
    deps
}

fn index_list(deps: &[usize]) -> String {
    deps.iter()
        .map(|d| d.to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

/// The `min`/`max` attributes of variable `vr` (whole numbers for an Integer).
fn bounds_attributes<M: Model>(vr: usize, v: &Variable<M>) -> String {
    let b = M::bounds(vr);
    let text = |x: f64| match v.access {
        Access::Integer { .. } => format!("{}", x as i64),
        _ => format_real(x),
    };
    let mut out = String::new();
    if matches!(v.access, Access::Real { .. } | Access::Integer { .. }) {
        if let Some(m) = b.min {
            let _ = write!(out, r#" min="{}""#, text(m));
        }
        if let Some(m) = b.max {
            let _ = write!(out, r#" max="{}""#, text(m));
        }
    }
    out
}

/// The complete `modelDescription.xml` of model `M`; `generationDateAndTime` from
/// `source_date_epoch` (seconds since 1970, the reproducible-builds convention), left out
/// without one, so the same sources give the same bytes.
pub fn model_description_at<M: Model>(source_date_epoch: Option<&str>) -> String {
    let info = M::INFO;
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" author="{}" version="{}" copyright="{}" license="{}" generationTool="amsim {}"{} variableNamingConvention="structured" numberOfEventIndicators="0">"#,
        escape(info.model_name),
        escape(info.guid),
        escape(info.description),
        escape(info.author),
        escape(info.version),
        escape(info.copyright),
        escape(info.license),
        escape(info.version),
        generation_date_time(source_date_epoch)
            .map(|d| format!(r#" generationDateAndTime="{d}""#))
            .unwrap_or_default()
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
        x.push_str(&bounds_attributes::<M>(vr, v));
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
        let list = index_list(&dependency_indices(&M::variables()[i]));
        let _ = writeln!(
            x,
            r#"      <Unknown index="{}" dependencies="{list}"/>"#,
            i + 1
        );
    }
    x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for &i in &outputs {
        let list = index_list(&initial_dependency_indices(&M::variables()[i]));
        let _ = writeln!(
            x,
            r#"      <Unknown index="{}" dependencies="{list}"/>"#,
            i + 1
        );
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
    fn generation_dates_follow_source_date_epoch() {
        use super::generation_date_time as g;
        assert_eq!(g(Some("0")).as_deref(), Some("1970-01-01T00:00:00Z"));
        assert_eq!(
            g(Some("1704067200")).as_deref(),
            Some("2024-01-01T00:00:00Z")
        );
        assert_eq!(
            g(Some("1709210096")).as_deref(),
            Some("2024-02-29T12:34:56Z")
        );
        assert_eq!(g(None), None);
        assert_eq!(g(Some("soon")), None);
        assert_eq!(g(Some("-5")), None);
    }

    #[test]
    fn escapes_markup() {
        assert_eq!(
            escape(r#"a<b & "c">'"#),
            "a&lt;b &amp; &quot;c&quot;&gt;&apos;"
        );
    }
}
