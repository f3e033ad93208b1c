//! `amsim run`: start the three nodes in a fresh iceoryx2 domain, handshake, watch them, stop
//! them, collect the plant's log and timing, and remove every shared-memory file of the run.
//!
//! Failure handling: the orchestrator polls its children every [`POLL`]. A node that exits
//! while the run is going (killed, crashed, or its own watchdog fired because its upstream
//! went silent) ends the run: the orchestrator names the culprit ([`blame`]), tells everyone
//! to stop, waits up to [`STOP_GRACE`] for the plant to flush its log, then kills what is
//! left. [`Run`]'s `Drop` cleans up on every path, errors and panics included.
//!
//! - [`options`]: what to run; [`report`]: what a run reports.
//! - [`lifecycle`]: the [`Run`] life cycle; [`hub`]: its iceoryx2 services; [`children`]: its node
//!   processes; [`blame`]: who is to blame for an exit; [`collect`]: the plant's log and report.

pub mod blame;
pub mod children;
pub mod collect;
pub mod hub;
pub mod lifecycle;
pub mod options;
pub mod report;

pub use lifecycle::Run;
pub use options::{RunOptions, POLL, STOP_GRACE};
pub use report::{NodeFailure, NodeSummary, RunOutcome, RunReport};

/// Run the three nodes to the end of the scenario (or the first failure): [`Run::start`],
/// [`Run::handshake`], [`Run::supervise`], [`Run::finish`]. Returns the rows logged and the
/// report; a node failure is reported in `report.failure`, not as an error.
pub fn run(opts: &RunOptions) -> crate::error::Result<RunOutcome> {
    let mut run = Run::start(opts)?;
    run.handshake()?;
    run.supervise();
    run.finish()
}
