//! [`Saved`]: the FMU state the generic adapter serializes, the experiment's start time then
//! the model's own part. Postcard writes a struct as its fields one after the other, so
//! `Saved { start_time, model }` has the bytes of a flat struct whose first field is the start
//! time and whose other fields are the model's (the layout of the committed golden blobs).

use serde::{Deserialize, Serialize};

/// The dynamic state `fmi2GetFMUstate` saves for a [`super::ScenarioModel`]: the start time
/// (kept by the adapter) and the model's own state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Saved<S> {
    /// Start time of the experiment, s.
    pub start_time: f64,
    /// The model's part.
    pub model: S,
}
