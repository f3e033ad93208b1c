//! The amsim closed loop as three cooperating processes — plant, observer, controller — that
//! share state through iceoryx2 zero-copy shared memory, the way the loop runs on a vehicle's
//! companion computer or in a hardware-in-the-loop rig.
//!
//! - [`payload`]: the fixed-size `#[repr(C)]` messages (measurement, estimate, command, control,
//!   status), each with the sample index and time.
//! - [`services`]: the service layout (pub/sub paired with event services for wake-ups;
//!   blackboards for the latest control and status).
//! - [`role`]: the node roles (a leaf: every module may name one).
//! - [`node`]: the one node event loop and the three roles served by it, each calling exactly
//!   the observer / control-law / plant code of the in-process loop (MODEL.md §7), so lockstep
//!   runs are bit-identical to `amsim simulate`.
//! - [`orchestrator`]: `amsim run` as a [`Run`] — domain per run, handshake, supervision,
//!   stop, cleanup on every path.
//!
//! The protocol between the orchestrator and the nodes is in `docs/ipc-protocol.md`.
//!
//! Waiting strategy: every node blocks on one iceoryx2 listener (never busy-polls): on this
//! 2-core VM three spinning processes collapse. CPU placement and SCHED_FIFO are optional
//! ([`spec::Placement`]).

#![warn(missing_docs)]

pub mod clock;
pub mod domain;
pub mod error;
pub mod load;
pub mod log;
pub mod node;
pub mod orchestrator;
pub mod payload;
pub mod role;
pub mod sched;
pub mod services;
pub mod signals;
pub mod spec;
pub mod stats;

pub use error::{IpcError, Result};
pub use orchestrator::{run, Run, RunOptions, RunOutcome, RunReport, ServiceOptions};
pub use role::Role;
pub use spec::{Mode, Placement, Timing};
