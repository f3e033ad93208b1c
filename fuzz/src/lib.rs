//! Fuzz harnesses: functions that take arbitrary bytes, drive one of amsim's input surfaces
//! with them and panic when an invariant breaks.
//!
//! - [`scenario::check`]: the scenario parser and validator ([`amsim_controller::Scenario::parse`]).
//!   Every input is refused with a message that names its source, or accepted as a scenario
//!   that is within the documented limits, survives a TOML round trip unchanged and builds a
//!   closed loop for every law that steps without a panic.
//! - [`fmi_calls::check`]: a sequence of FMI 2.0 calls (decoded from the bytes) on the
//!   controller or the plant model through the export layer's ABI bodies
//!   ([`amsim_fmi2::abi`]), checked against a reference state machine written from the FMI 2.0
//!   standard (section 4.2.4): no call ever ends in `fmi2Fatal` (a caught panic), a call the
//!   standard does not allow in the current state is refused with `fmi2Error` and a logged
//!   message and changes nothing, and `fmi2OK` never hands out a non-finite real.
//!
//! `tests/corpus.rs` replays the committed corpus (`fuzz/corpus/*`), `tests/properties.rs`
//! generates further inputs with proptest; both run in the test command. docs/fuzzing.md says
//! how to run longer campaigns and grow the corpus.

#![warn(missing_docs)]

pub mod fmi_calls;
pub mod scenario;
