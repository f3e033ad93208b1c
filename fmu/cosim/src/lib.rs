//! An imported FMI 2.0 Co-Simulation FMU as one side of amsim's loop (docs/fmu-import.md):
//! [`side::PreparedFmu`] opens it and wires it by name ([`signals`]), [`side::FmuController`]
//! and [`side::FmuPlant`] make the calls of MODEL.md §7 (measure → set → read → step), and
//! [`plant_side::PlantSide`] puts amsim's plant and a plant FMU behind the same two calls.
//! One implementation, used by `amsim simulate`/`compare` (the in-process master) and by the
//! plant and controller nodes of `amsim run` (crate amsim-ipc).

#![warn(missing_docs)]

pub mod error;
pub mod plant_side;
pub mod side;
pub mod signals;

pub use error::{PrepareError, Stop};
pub use plant_side::PlantSide;
pub use side::{FmuController, FmuPlant, FmuSpec, PlantReading, PreparedFmu, Role};
