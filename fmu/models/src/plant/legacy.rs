//! Reading FMU states serialized by the plant's earlier interfaces. The first
//! ([`GUID_V1`]): its model state had no rotor states and no held force-sensor reading,
//! and its settable variables were the first ones of today's table, so an old state is today's
//! with every contact and realism parameter at its start value (no surface: the reading is 0).
//! The second ([`GUID_V2`]) had no sub-sample time (its communication points were
//! always on the grid: offset 0) and no `fmu.max_samples_per_step` (appended at its start
//! value).

use super::guid::{GUID_V1, GUID_V2};
use super::state::PlantState;
use super::variables::{V1_VARIABLES, V2_VARIABLES, VARIABLES};
use crate::adapter::Saved;
use crate::upgrade::settable_start;
use amsim_fmi2::snapshot::{decode_payload, Snapshot};
use amsim_fmi2::ModelError;
use serde::Deserialize;

/// The first interface's model state.
#[derive(Debug, Clone, Deserialize)]
struct PlantStateV1 {
    start_time: f64,
    run: Option<(u64, amsim_plant::State)>,
}

/// Upgrade a first-interface payload.
pub fn upgrade_v1(payload: &[u8]) -> Result<Snapshot<Saved<PlantState>>, ModelError> {
    let old: Snapshot<PlantStateV1> =
        decode_payload(payload).map_err(|source| ModelError::Upgrade {
            guid: GUID_V1,
            source,
        })?;
    let mut values = old.values;
    values.extend(
        VARIABLES[V1_VARIABLES..]
            .iter()
            .filter_map(|v| settable_start(&v.access)),
    );
    Ok(Snapshot {
        lifecycle: old.lifecycle,
        values,
        last_successful_time: old.last_successful_time,
        model: Saved {
            start_time: old.model.start_time,
            model: PlantState {
                run: old.model.run.map(|(k, x)| (k, x, 0.0)),
                rotors: None,
                offset: 0.0,
            },
        },
    })
}

/// The second interface's model state.
#[derive(Debug, Clone, Deserialize)]
struct PlantStateV2 {
    start_time: f64,
    run: Option<(u64, amsim_plant::State, f64)>,
    rotors: Option<[f64; 4]>,
}

/// Upgrade a second-interface payload.
pub fn upgrade_v2(payload: &[u8]) -> Result<Snapshot<Saved<PlantState>>, ModelError> {
    let old: Snapshot<PlantStateV2> =
        decode_payload(payload).map_err(|source| ModelError::Upgrade {
            guid: GUID_V2,
            source,
        })?;
    let mut values = old.values;
    values.extend(
        VARIABLES[V2_VARIABLES..]
            .iter()
            .filter_map(|v| settable_start(&v.access)),
    );
    Ok(Snapshot {
        lifecycle: old.lifecycle,
        values,
        last_successful_time: old.last_successful_time,
        model: Saved {
            start_time: old.model.start_time,
            model: PlantState {
                run: old.model.run,
                rotors: old.model.rotors,
                offset: 0.0,
            },
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_interface_ends_where_the_realism_parameters_begin() {
        assert_eq!(VARIABLES[V1_VARIABLES - 1].name, "D_psi");
        assert_eq!(VARIABLES[V1_VARIABLES].name, "contact.enabled");
        // After them only parameters (appended with their start values) and outputs.
        assert!(VARIABLES[V1_VARIABLES..].iter().all(|v| {
            settable_start(&v.access).is_some() || v.causality == amsim_fmi2::Causality::Output
        }));
    }

    #[test]
    fn the_second_interface_ends_where_the_step_bound_begins() {
        assert_eq!(VARIABLES[V2_VARIABLES - 1].name, "F_meas");
        assert_eq!(VARIABLES[V2_VARIABLES].name, "fmu.max_samples_per_step");
        assert!(VARIABLES[V2_VARIABLES..]
            .iter()
            .all(|v| settable_start(&v.access).is_some()));
    }
}
