//! amsim's own small C API for outside processes of an `amsim run` (iceoryx2's C bindings are
//! not on crates.io at 0.10): open a named domain's telemetry as a subscriber, wait for the
//! next row, read it into the header's `amsim_telemetry_msg`, format it exactly as amsim's
//! CSV writer does, close. Declared in `ipc/include/amsim_ipc_tap.h`; used by
//! `examples/c/tap.c` (tested by `tests/ipc_c_tap.rs`).
//!
//! - [`tap`]: the tap in Rust ([`tap::Tap`]);
//! - [`format`]: amsim's CSV spelling of a row;
//! - [`ffi`]: the `extern "C"` functions (each catches panics, returns a status code, and
//!   keeps its last error in the handle: no global mutable state);
//! - [`error`]: what can go wrong.

#![warn(missing_docs)]

pub mod error;
pub mod ffi;
pub mod format;
pub mod tap;

pub use error::CapiError;
pub use tap::{Next, Tap};
