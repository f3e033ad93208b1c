//! The node side of a run. Every role is a [`Node`] — open its ports, take an input, handle
//! one sample — served by the one event loop of [`event_loop`], which owns the handshake, the
//! wait, the watchdog, the progress and the stop (docs/ipc-protocol.md).
//!
//! - [`context`]: joining the run (spec, domain, blackboards, inbox) and the handshake.
//! - [`event_loop`]: the [`Node`] trait, [`Context::next_input`] and [`serve`].
//! - [`plant`], [`observer`], [`controller`]: the three roles; [`plant_report`]: what the
//!   plant reports.
//! - [`fmu`]: an imported FMU in place of the law or the plant.
//! - [`entry`]: a node process's `main` (arguments, exit status).

pub mod context;
pub mod controller;
pub mod entry;
pub mod event_loop;
pub mod fmu;
pub mod observer;
pub mod plant;
pub mod plant_report;
pub mod stall;

pub use context::Context;
pub use entry::{
    main_exit_code, parse_args, protocol_culprit, protocol_exit, run, EXIT_PROTOCOL_BASE,
    EXIT_WATCHDOG,
};
pub use event_loop::{serve, Event, Flow, Node};
pub use plant_report::{BadCommand, Latencies, PlantReport};
