//! The interface both FMUs declare, checked against independent expectations without loading
//! the libraries: parameter start values are the paper scenario, names are the MODEL.md §9
//! columns, the GUIDs follow the interface fingerprint, and the XML is consistent with the
//! variable table (units declared, causality/variability/initial legal, ModelStructure
//! complete).

use amsim_controller::{Scenario, COLUMNS};
use amsim_fmi2::description::{interface_fingerprint, model_description};
use amsim_fmi2::variable::{Causality, VarType, Variability};
use amsim_fmi2::{Model, VariableTable};
use amsim_fmu_models::{params, ControllerFmu, PlantFmu};

/// Bump together with the GUID when an FMU's state layout changes (both went to 2 with the
/// second interface: the controller's with the force-feedback integrator, the plant's with the
/// rotor lag states and the held force-sensor reading; to 3 with the third, variable
/// communication steps: the controller's off-grid point and held output, the plant's
/// sub-sample offset; the controller's fourth interface, tunable gains and set-points, kept the
/// third's layout).
const CONTROLLER_STATE_LAYOUT: u32 = 3;
const PLANT_STATE_LAYOUT: u32 = 3;

#[test]
fn guids_end_in_the_interface_fingerprint() {
    for (guid, fp) in [
        (
            ControllerFmu::INFO.guid,
            interface_fingerprint::<ControllerFmu>(CONTROLLER_STATE_LAYOUT),
        ),
        (
            PlantFmu::INFO.guid,
            interface_fingerprint::<PlantFmu>(PLANT_STATE_LAYOUT),
        ),
    ] {
        let want = format!("-i{fp:016x}");
        assert!(
            guid.ends_with(&want),
            "the interface changed: set the GUID to end in {want} (and regenerate the golden blobs)"
        );
        assert!(guid.chars().all(|c| c.is_ascii_alphanumeric() || c == '-'));
    }
}

#[test]
fn parameter_start_values_are_the_paper_scenario() {
    let c = ControllerFmu::new();
    let all = params::scenario(
        &c,
        "test",
        |n| !amsim_fmu_models::controller::variables::NON_SCENARIO.contains(&n),
        true,
    )
    .unwrap();
    let mut paper = Scenario::paper();
    paper.simulation.duration = paper.simulation.h;
    assert_eq!(all, paper);
    let config = c.configuration().unwrap();
    assert_eq!(
        (config.scenario, config.kind, config.external),
        (
            paper.clone(),
            amsim_controller::ControllerKind::Cngftsm,
            false
        )
    );
    let p = PlantFmu::new();
    let mut sc = p.configuration().unwrap();
    assert_eq!(sc.disturbance, Scenario::paper().disturbance);
    sc.simulation.duration = paper.simulation.duration;
    assert_eq!(sc, paper);
}

#[test]
fn every_scenario_key_of_the_controller_is_a_parameter() {
    // Keys the controller does not use: duration, substeps, initial state, disturbance, contact
    // surface, metrics, and the plant-side realism sections (sensors, actuators, mismatch).
    let toml: toml::Table = toml::from_str(&Scenario::paper().to_toml()).unwrap();
    let mut keys = Vec::new();
    fn walk(prefix: &str, t: &toml::Table, out: &mut Vec<String>) {
        for (k, v) in t {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(t) => walk(&key, t, out),
                _ => out.push(key),
            }
        }
    }
    walk("", &toml, &mut keys);
    let names: Vec<&str> = ControllerFmu::variables().iter().map(|v| v.name).collect();
    for k in keys {
        let unused = ["simulation.duration", "simulation.substeps"].contains(&k.as_str())
            || [
                "initial.",
                "disturbance",
                "contact.",
                "metrics.",
                "sensors.",
                "actuators.",
                "mismatch.",
            ]
            .iter()
            .any(|p| k.starts_with(p));
        assert_eq!(names.contains(&k.as_str()), !unused, "scenario key {k}");
        // Every realism key is a plant parameter (with its scenario name).
        if ["sensors.", "actuators.", "mismatch."]
            .iter()
            .any(|p| k.starts_with(p))
        {
            assert!(
                PlantFmu::variables().iter().any(|v| v.name == k),
                "realism key {k} is no plant parameter"
            );
        }
    }
}

#[test]
fn inputs_and_outputs_carry_the_csv_column_names() {
    let io = |vars: Vec<(&'static str, Causality)>| {
        vars.into_iter()
            .filter(|(_, c)| matches!(c, Causality::Input | Causality::Output))
            .map(|(n, _)| n)
            .collect::<Vec<_>>()
    };
    let ctl = io(ControllerFmu::variables()
        .iter()
        .map(|v| (v.name, v.causality))
        .collect());
    let plant = io(PlantFmu::variables()
        .iter()
        .map(|v| (v.name, v.causality))
        .collect());
    // Together they provide every CSV column but t (the independent variable).
    for c in COLUMNS.iter().filter(|c| **c != "t") {
        assert!(
            ctl.contains(c) || plant.contains(c),
            "no FMU provides column {c}"
        );
    }
    // The wiring by name: every plant output the controller takes, every controller output the
    // plant takes.
    for n in amsim_plant::STATE_NAMES {
        assert!(ctl.contains(&n) && plant.contains(&n), "{n}");
    }
}

fn check_description<M: Model>() {
    let xml = model_description::<M>();
    let units: Vec<&str> = M::INFO.units.iter().map(|u| u.0).collect();
    for v in M::variables() {
        if let Some(u) = v.unit() {
            assert!(units.contains(&u), "{}: unit {u} not declared", v.name);
            assert!(xml.contains(&format!(r#"unit="{u}""#)));
        }
        match v.causality {
            Causality::Parameter => assert!(matches!(
                v.variability,
                Variability::Fixed | Variability::Tunable
            )),
            Causality::Input | Causality::Output => assert!(matches!(
                v.variability,
                Variability::Discrete | Variability::Continuous
            )),
            _ => {}
        }
        if v.variability == Variability::Continuous {
            assert_eq!(v.var_type(), VarType::Real, "{}", v.name);
        }
    }
    let outputs = M::variables()
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .count();
    let outputs_section = xml
        .split("<Outputs>")
        .nth(1)
        .unwrap()
        .split("</Outputs>")
        .next()
        .unwrap();
    assert_eq!(outputs_section.matches("<Unknown").count(), outputs);
    assert!(
        xml.contains(r#"<DefaultExperiment startTime="0.0" stopTime="50.0" stepSize="0.001"/>"#)
    );
    assert!(
        xml.contains(r#"canGetAndSetFMUstate="true""#)
            && xml.contains(r#"canSerializeFMUstate="true""#)
    );
    // Element order of the FMI 2.0 schema.
    let pos = |tag: &str| xml.find(tag).unwrap_or_else(|| panic!("{tag} missing"));
    let order = [
        "<CoSimulation",
        "<UnitDefinitions",
        "<LogCategories",
        "<DefaultExperiment",
        "<ModelVariables",
        "<ModelStructure",
    ];
    assert!(order.windows(2).all(|w| pos(w[0]) < pos(w[1])));
}

#[test]
fn model_descriptions_are_consistent_with_the_tables() {
    check_description::<ControllerFmu>();
    check_description::<PlantFmu>();
    // Direct feedthrough: the controller's U1 depends on all 20 inputs (12 measured states,
    // F_meas, 7 references); the plant's state on none.
    let xml = model_description::<ControllerFmu>();
    let u1 = ControllerFmu::variables()
        .iter()
        .position(|v| v.name == "U1")
        .unwrap()
        + 1;
    let line = xml
        .lines()
        .find(|l| l.contains(&format!(r#"<Unknown index="{u1}" dependencies=""#)))
        .unwrap();
    let deps = line
        .split("dependencies=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    assert_eq!(deps.split(' ').count(), 20, "{line}");
    let xml = model_description::<PlantFmu>();
    let x = PlantFmu::variables()
        .iter()
        .position(|v| v.name == "x")
        .unwrap()
        + 1;
    assert!(xml.contains(&format!(r#"<Unknown index="{x}" dependencies=""/>"#)));
}
