//! The golden FMU states of the current interfaces (`fmu/models/tests/golden/`), written by
//! `cargo xtask golden` after a deliberate interface or state-layout change (with a new GUID;
//! the earlier interface's blobs stay and the model learns to upgrade them).
//!
//! Both models run the CNGFTSM paper scenario in the Gauss-Seidel loop of MODEL.md §7 through
//! the export layer's own API bodies ([`amsim_fmi2::host::Slave`]: the same code and state
//! encoding as the shared libraries), up to the exchange of sample 1000 (t = 1 s), where both
//! states are serialized. `expected-t1s.csv` is the in-process row of that sample, which the
//! loop reproduces bit for bit.

use crate::controller::ControllerFmu;
use crate::plant::PlantFmu;
use amsim_controller::{simulate, ControllerKind, Scenario, COLUMNS};
use amsim_fmi2::host::Slave;
use amsim_fmi2::{Model, VariableTable};

/// The sample the states are saved at.
pub const SAMPLE: u64 = 1000;

/// One golden file: its name in the golden directory and its bytes.
pub type File = (String, Vec<u8>);

fn vrs<M: VariableTable>(names: &[&str]) -> Vec<u32> {
    names
        .iter()
        .map(|n| {
            M::variables()
                .iter()
                .position(|v| v.name == *n)
                .unwrap_or_else(|| panic!("no variable {n}")) as u32
        })
        .collect()
}

/// The file name of model `M`'s current golden state.
pub fn blob_name<M: Model>() -> String {
    let version = M::INFO
        .guid
        .split('-')
        .find(|p| p.len() > 1 && p.starts_with('v') && p[1..].bytes().all(|b| b.is_ascii_digit()))
        .unwrap_or("v0");
    format!("{}-{version}-t1s.bin", M::INFO.model_identifier)
}

/// The current golden files: both serialized states and the expected row.
pub fn files() -> Result<Vec<File>, amsim_fmi2::host::HostError> {
    let mut plant = Slave::<PlantFmu>::new("plant_golden")?;
    let mut ctl = Slave::<ControllerFmu>::new("controller_golden")?;
    plant.initialize(0.0)?;
    ctl.initialize(0.0)?;
    let state = vrs::<PlantFmu>(&amsim_plant::STATE_NAMES);
    let ctl_state = vrs::<ControllerFmu>(&amsim_plant::STATE_NAMES);
    let u = ["U1", "U2", "U3", "U4"];
    let (ctl_u, plant_u) = (vrs::<ControllerFmu>(&u), vrs::<PlantFmu>(&u));
    let h = Scenario::paper().simulation.h;
    let mut k = 0;
    loop {
        let mut x = [0.0; 12];
        plant.get_real(&state, &mut x)?;
        ctl.set_real(&ctl_state, &x)?;
        let mut cmd = [0.0; 4];
        ctl.get_real(&ctl_u, &mut cmd)?;
        plant.set_real(&plant_u, &cmd)?;
        if k == SAMPLE {
            break;
        }
        let t = k as f64 * h;
        plant.do_step(t, h)?;
        ctl.do_step(t, h)?;
        k += 1;
    }
    let row = simulate(&Scenario::paper(), ControllerKind::PAPER).rows[SAMPLE as usize];
    let values: Vec<String> = row.values().iter().map(|v| format!("{v:?}")).collect();
    let csv = format!("{}\n{}\n", COLUMNS.join(","), values.join(","));
    Ok(vec![
        (blob_name::<PlantFmu>(), plant.serialize_state()?),
        (blob_name::<ControllerFmu>(), ctl.serialize_state()?),
        ("expected-t1s.csv".to_string(), csv.into_bytes()),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blob_names_carry_the_interface_version() {
        assert_eq!(blob_name::<PlantFmu>(), "amsim_plant-v3-t1s.bin");
        assert_eq!(blob_name::<ControllerFmu>(), "amsim_controller-v4-t1s.bin");
    }
}
