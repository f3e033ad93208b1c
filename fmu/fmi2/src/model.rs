//! What a model implements to be exported: construction with start values, the
//! initialization and step hooks, and its dynamic state for `fmi2GetFMUstate` and
//! serialization. Variable access goes through the [`VariableTable`].

use crate::error::ModelError;
use crate::snapshot::Snapshot;
use crate::variable::{ModelInfo, VariableTable};
use serde::de::DeserializeOwned;
use serde::Serialize;

/// A model exported through this layer. No global state: everything lives in `Self`, one value
/// per instance.
pub trait Model: VariableTable + Send {
    /// Names, GUID, units and the default experiment.
    const INFO: ModelInfo;

    /// The dynamic state saved by `fmi2GetFMUstate` (parameter and input values are saved by the
    /// layer itself through the variable table).
    type State: Serialize + DeserializeOwned + Clone + Send;

    /// A fresh instance with every variable at its start value.
    fn new() -> Self;

    /// `fmi2EnterInitializationMode` with the experiment's start time: check the parameters and
    /// build the model.
    fn enter_initialization(&mut self, start_time: f64) -> Result<(), ModelError>;

    /// `fmi2ExitInitializationMode`: rebuild if parameters changed during initialization.
    fn exit_initialization(&mut self) -> Result<(), ModelError>;

    /// `fmi2DoStep` from `t` over `h` (already checked finite and `h > 0`). A rejected request
    /// must leave the model unchanged; a [`ModelError::Diverged`] leaves it at its last finite
    /// state (the layer returns `fmi2Discard`, and [`Model::time`] is then the last successful
    /// time).
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), ModelError>;

    /// `canHandleVariableCommunicationStepSize`: whether [`Model::do_step`] accepts any
    /// positive step (false, the default: the model documents which steps it takes).
    const CAN_HANDLE_VARIABLE_STEP: bool = false;

    /// The time the model has reached, s.
    fn time(&self) -> f64;

    /// The dynamic state.
    fn save(&self) -> Self::State;

    /// Restore a dynamic state, after the layer has restored the parameter and input values.
    fn restore(&mut self, state: &Self::State) -> Result<(), ModelError>;

    /// Direct slots of the hot `fmi2SetReal` of a co-simulation loop: `(first value reference,
    /// count)` of a contiguous block of Real **inputs** whose setters do nothing but store the
    /// value in [`Model::real_input_slots`] at `vr − first` and then run
    /// [`Model::real_inputs_stored`]. A call whose references all fall in the block skips the
    /// per-variable dispatch; its checks are the same (an input is settable in every state
    /// `fmi2SetReal` is allowed in; a non-finite value is refused before any value is stored).
    /// `(0, 0)`, the default, serves every call through the variable table.
    const REAL_INPUT_BLOCK: (u32, u32) = (0, 0);

    /// The slots of [`Model::REAL_INPUT_BLOCK`] (exactly `count` of them).
    fn real_input_slots(&mut self) -> &mut [f64] {
        &mut []
    }

    /// What the block's setters do after storing (e.g. mark the outputs stale).
    fn real_inputs_stored(&mut self) {}

    /// Direct read of the hot `fmi2GetReal`: `(first value reference, count)` of a contiguous
    /// block of Real **outputs** whose getters return [`Model::real_output_values`] at
    /// `vr − first` (or its error). `(0, 0)`, the default, disables it.
    const REAL_OUTPUT_BLOCK: (u32, u32) = (0, 0);

    /// The values of [`Model::REAL_OUTPUT_BLOCK`] (exactly `count` of them), computed as the
    /// block's getters compute them.
    fn real_output_values(&mut self) -> Result<&[f64], ModelError> {
        Ok(&[])
    }

    /// GUIDs of earlier interface versions whose serialized states this model still reads
    /// (through [`Model::upgrade`]).
    const LEGACY_GUIDS: &'static [&'static str] = &[];

    /// Convert the postcard payload of a state serialized under `LEGACY_GUIDS[which]` into a
    /// snapshot of the current interface.
    fn upgrade(which: usize, payload: &[u8]) -> Result<Snapshot<Self::State>, ModelError> {
        let _ = payload;
        Err(ModelError::State {
            reason: format!("no upgrade from earlier interface {which}"),
        })
    }
}
