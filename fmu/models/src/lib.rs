//! The two amsim FMUs' models on the [`amsim_fmi2`] export layer:
//!
//! - [`controller::ControllerFmu`] (`amsim_controller.fmu`): both extended state observers and
//!   the selectable control law, with direct feedthrough from the measured state to U1–U4;
//! - [`plant::PlantFmu`] (`amsim_plant.fmu`): the 6-DoF plant with its disturbance profile.
//!
//! Both call exactly the functions of the in-process loop (`ControllerStack::sample`,
//! `PlantStack::measure/truth/advance`) with time t_k = k·h from a step counter, so a
//! Gauss-Seidel wiring of the two reproduces `amsim simulate` bit for bit. Each is one folder on
//! the generic [`adapter`] (a `ScenarioModel`); [`MODELS`] lists them; the cdylib crates
//! `fmu/export/<name>/` only export these types.

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod adapter;
pub mod golden;
pub mod metadata;
pub mod params;
#[macro_use]
pub mod registry;
pub mod timing;
pub mod units;
pub mod upgrade;

pub use controller::ControllerFmu;
pub use metadata::COPYRIGHT;
pub use plant::PlantFmu;
pub use registry::FmuModel;

// The FMU models: each a folder `fmu/models/src/<folder>/` and one entry here.
models!(controller::ControllerFmu, plant::PlantFmu);
