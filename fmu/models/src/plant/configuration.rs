//! What the plant's parameters describe beyond the scenario keys: the disturbance profile
//! (`disturbance.*`) and the contact plane's vectors (`contact.point.*`, `contact.normal.*`).

use super::model::PlantFmu;
use crate::params;
use amsim_controller::limits::MAX_SCENARIO_BYTES;
use amsim_controller::Scenario;
use amsim_fmi2::ModelError;
use amsim_plant::{Disturbance, DisturbanceTerm};

/// Whether a parameter is a scenario key (the disturbance ones and the plane's vector
/// components are assembled here).
pub fn is_scenario_key(name: &str) -> bool {
    !(name.starts_with("disturbance.")
        || name.starts_with("fmu.")
        || name.starts_with("contact.point.")
        || name.starts_with("contact.normal."))
}

fn paper_term(m: &PlantFmu, group: &str) -> DisturbanceTerm {
    let p = |k: &str| params::real_param(m, &format!("disturbance.{group}.{k}"));
    DisturbanceTerm::Paper {
        base: p("base"),
        amplitude: p("amplitude"),
        omega: p("omega"),
        t1: p("t1"),
        t2: p("t2"),
    }
}

/// The disturbance the `disturbance.*` parameters of `m` describe.
pub fn disturbance(m: &PlantFmu) -> Result<Disturbance, ModelError> {
    match params::string_param(m, "disturbance.profile").as_str() {
        "paper" => {
            let pos = vec![paper_term(m, "position")];
            let att = vec![paper_term(m, "attitude")];
            Ok(Disturbance {
                x: pos.clone(),
                y: pos.clone(),
                z: pos,
                phi: att.clone(),
                theta: att.clone(),
                psi: att,
            })
        }
        "none" => Ok(Disturbance::none()),
        "custom" => {
            let text = params::string_param(m, "disturbance.custom");
            if text.len() as u64 > MAX_SCENARIO_BYTES {
                return Err(ModelError::Parameter {
                    name: "disturbance.custom".to_string(),
                    reason: format!(
                        "{} bytes is above the limit of {MAX_SCENARIO_BYTES} bytes \
                         (MAX_SCENARIO_BYTES, docs/scenarios.md)",
                        text.len()
                    ),
                });
            }
            let mut d: Disturbance = toml::from_str(&text).map_err(|e| ModelError::Parameter {
                name: "disturbance.custom".to_string(),
                reason: e.to_string().trim_end().to_string(),
            })?;
            // Channels the text leaves out get no disturbance (not the paper's).
            let table: toml::Table = toml::from_str(&text).unwrap_or_default();
            let none = Disturbance::none();
            for (name, slot, empty) in [
                ("x", &mut d.x, &none.x),
                ("y", &mut d.y, &none.y),
                ("z", &mut d.z, &none.z),
                ("phi", &mut d.phi, &none.phi),
                ("theta", &mut d.theta, &none.theta),
                ("psi", &mut d.psi, &none.psi),
            ] {
                if !table.contains_key(name) {
                    slot.clone_from(empty);
                }
            }
            Ok(d)
        }
        other => Err(ModelError::Parameter {
            name: "disturbance.profile".to_string(),
            reason: format!("unknown profile {other:?}; expected paper, none or custom"),
        }),
    }
}

/// The scenario `m`'s parameters describe: `sc` (the scenario keys applied) with the
/// disturbance and the contact plane.
pub fn configure(m: &PlantFmu, mut sc: Scenario) -> Result<Scenario, ModelError> {
    sc.disturbance = disturbance(m)?;
    let vector =
        |name: &str| ["x", "y", "z"].map(|c| params::real_param(m, &format!("contact.{name}.{c}")));
    sc.contact.point = vector("point");
    sc.contact.normal = vector("normal");
    let n = sc.contact.normal;
    if !(n.iter().all(|c| c.is_finite()) && n.iter().any(|&c| c != 0.0)) {
        return Err(ModelError::Parameter {
            name: "contact.normal.x/y/z".to_string(),
            reason: format!("must be a non-zero direction, got {n:?}"),
        });
    }
    if !sc.contact.point.iter().all(|c| c.is_finite()) {
        return Err(ModelError::Parameter {
            name: "contact.point.x/y/z".to_string(),
            reason: "must be finite".to_string(),
        });
    }
    Ok(sc)
}
