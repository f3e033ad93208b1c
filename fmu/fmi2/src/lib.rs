//! A hand-written FMI 2.0 Co-Simulation export layer, modelled on the Reference-FMUs split:
//! the ABI plumbing ([`abi`], [`lifecycle`], [`logger`], [`instance`]) is generic and knows
//! nothing of the model; a model implements [`model::Model`] and lists its variables once in a
//! [`variable::VariableTable`], from which the value references, `modelDescription.xml`
//! ([`description`]) and the documentation ([`documentation`]) are derived.
//!
//! - All 34 `fmi2*` functions are exported by [`export_fmi2!`]; unsupported ones log and
//!   return `fmi2Error`.
//! - Every entry point runs inside `catch_unwind` (a panic becomes `fmi2Fatal`).
//! - No global mutable state: every instance is its own heap object.
//! - The C types ([`types`]) are written by hand: no bindgen, no libclang.
//! - FMU states ([`snapshot`]) are serialized with `postcard` in a versioned, checksummed
//!   envelope tied to the GUID.

#![warn(missing_docs)]
// Every `unsafe` operation sits in its own block with a `// SAFETY:` comment stating the
// contract it relies on.
#![deny(unsafe_op_in_unsafe_fn, clippy::undocumented_unsafe_blocks)]

pub mod abi;
pub mod description;
pub mod documentation;
pub mod error;
pub mod export;
pub mod hash;
pub mod host;
pub mod instance;
pub mod lifecycle;
pub mod logger;
pub mod model;
pub mod resource;
pub mod snapshot;
pub mod store;
pub mod types;
pub mod variable;

pub use error::ModelError;
pub use model::Model;
pub use variable::{
    Access, Bounds, Causality, Dependencies, ModelInfo, Variability, Variable, VariableTable,
};
