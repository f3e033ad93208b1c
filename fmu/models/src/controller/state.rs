//! The controller FMU's dynamic state as `fmi2GetFMUstate` saves it. It is made of the core
//! crate's own snapshot types (which derive serde), so a field added to the core is saved
//! without a copy here; their postcard encoding is field after field, the same bytes as the
//! mirror structs this module held up to interface v2 (the committed golden blobs load). The
//! adapter saves the start time before it ([`crate::adapter::Saved`]).

use amsim_controller::closed_loop::ControllerOutput;
use amsim_controller::law::LawState;
use amsim_controller::observer::ObserverState;
use amsim_controller::signals::Command;
use serde::{Deserialize, Serialize};

/// Observer and law state.
pub type StackState = (ObserverState, LawState);

/// The controller FMU's dynamic state after the start time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerState {
    /// Inputs changed since the last published output.
    pub inputs_changed: bool,
    /// The running loop, once initialization has started.
    pub run: Option<RunState>,
}

/// A running controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunState {
    /// Sample index of the next (or current) sample.
    pub k: u64,
    /// The command held over the previous interval.
    pub applied: Command,
    /// Observer and law now.
    pub stack: StackState,
    /// Observer and law before the current sample was computed.
    pub base: StackState,
    /// The output published for sample k, if computed.
    pub published: Option<ControllerOutput>,
    /// Set while the communication point is between samples (interface v3).
    pub off_grid: Option<OffGrid>,
}

/// A communication point between two samples: its time and the output held there (the last
/// committed sample's).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OffGrid {
    /// The communication point, s (as the master's step reached it).
    pub t: f64,
    /// The output of the last committed sample.
    pub held: ControllerOutput,
}
