//! A thin FMI 2.0 Co-Simulation importer, built by a plain `cargo build` (no libclang):
//! [`Fmu::open`] unpacks the archive into a temporary directory (`zip`, removed on drop),
//! parses `modelDescription.xml` (`roxmltree`) and loads `binaries/linux64/<modelIdentifier>.so`
//! (`libloading`); [`Instance`] calls the FMI 2.0 functions through the C types of the export
//! layer (`amsim_fmi2::types`), with every status checked and the FMU's logger (a C shim for
//! the variadic callback) routed into `tracing`. [`wiring`] connects an FMU's variables to
//! named signals.

#![warn(missing_docs)]
#![deny(unsafe_op_in_unsafe_fn, clippy::undocumented_unsafe_blocks)]

pub mod api;
pub mod crash;
pub mod description;
pub mod error;
pub mod fmu;
pub mod instance;
pub mod logger;
pub mod value;
pub mod wiring;

pub use description::{ModelDescription, ScalarVariable, VarType};
pub use error::ImportError;
pub use fmu::Fmu;
pub use instance::Instance;
