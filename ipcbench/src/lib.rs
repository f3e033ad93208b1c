//! `amsim bench ipc`: an IPC latency benchmark suite that shows what iceoryx2's zero-copy
//! transport buys a multi-process control loop, and where it does not.
//!
//! Two-process ping-pong over iceoryx2 (pub/sub busy-poll, pub/sub + event listener,
//! pub/sub + WaitSet, request-response) and over Unix stream / datagram sockets and UDP on
//! loopback (postcard-serialized), swept over payload size, pacing and CPU placement; plus the
//! three-hop plant → observer → controller → plant chain with the real `amsim-ipc` payloads.
//!
//! - [`spec`]: what a case is; [`plan`]: the quick and full case lists.
//! - [`wire`]: the message (header + body) and its postcard form.
//! - [`link`], [`iox_pubsub`], [`iox_reqres`], [`sockets`]: the transports.
//! - [`pingpong`], [`chain`]: the measuring loops; [`echo`]: the echo process.
//! - [`runner`]: one case with its processes and cleanup; [`suite`]: a whole run.
//! - [`result`]: what a case produced; [`stats`], [`report`], [`csv`], [`machine`]: outputs.
//!   The plots are drawn by the `amsim` binary (`src/plots_bench.rs`), so this library does
//!   not depend on a plotting crate.
//!
//! CPU pinning and the clocks are `amsim_ipc::{sched, clock}`, the ones the nodes use.
//!
//! The echo process is the `amsim` binary itself (`amsim bench ipc-echo`), started through
//! [`runner::EchoCommand`].

#![warn(missing_docs)]

pub mod chain;
pub mod csv;
pub mod echo;
pub mod error;
pub mod iox_pubsub;
pub mod iox_reqres;
pub mod link;
pub mod machine;
pub mod pingpong;
pub mod plan;
pub mod report;
pub mod result;
pub mod runner;
pub mod sockets;
pub mod spec;
pub mod stats;
pub mod suite;
pub mod wire;

pub use error::{BenchError, Result};
pub use result::{CaseResult, Status};
pub use runner::{run_case, EchoCommand};
pub use spec::{Case, Pacing, Placement, Scenario, Transport};
