//! The plant FMU's dynamic state as `fmi2GetFMUstate` saves it (after the start time, which
//! the adapter saves first: [`crate::adapter::Saved`]).

use amsim_plant::State;
use serde::{Deserialize, Serialize};

/// The plant FMU's dynamic state after the start time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantState {
    /// `(k, state, held force-sensor reading)` once initialization has started.
    pub run: Option<(u64, State, f64)>,
    /// The rotor lag states (thrusts, N) when `actuators.enabled`.
    pub rotors: Option<[f64; 4]>,
    /// Time since sample k, s (0 on the grid; a master's communication point between samples).
    pub offset: f64,
}
