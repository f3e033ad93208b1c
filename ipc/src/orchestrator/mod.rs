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
//! - [`lifecycle`]: the [`Run`] life cycle; [`hub`]: its iceoryx2 services, served by the hub
//!   process ([`hub_process`], so that corrupted shared memory cannot crash the orchestrator)
//!   and reached through [`hub_link`]; [`children`]: its node processes; [`blame`]: who is to
//!   blame for an exit; [`collect`]: the plant's log and report; [`recover`]: the rows of a
//!   run whose orchestrator died.

pub mod blame;
pub mod children;
pub mod collect;
pub mod domain_file;
pub mod hub;
pub mod hub_link;
pub mod hub_process;
pub mod lifecycle;
pub mod options;
pub mod recover;
pub mod report;

use crate::error::IpcError;
pub use lifecycle::Run;
pub use options::{RunOptions, ServiceOptions, DEFAULT_JOIN_TIMEOUT, POLL, STOP_GRACE};
pub use report::{NodeFailure, NodeSummary, RunOutcome, RunProgress, RunReport};

/// Run the three nodes to the end of the scenario (or the first failure): [`Run::start`],
/// [`Run::handshake`], [`Run::supervise`], [`Run::finish`]. Returns the rows logged and the
/// report; a node failure is reported in `report.failure`, not as an error.
pub fn run(opts: &RunOptions) -> crate::error::Result<RunOutcome> {
    run_then(opts, |_| Ok::<(), std::convert::Infallible>(())).map(|(outcome, _)| outcome)
}

/// [`run`], then `save` the outcome while the plant's log still exists ([`Run::finish_then`]):
/// the scratch directory is removed only once `save` succeeded. A panic anywhere in the
/// orchestrator is caught and returned as [`IpcError::Panicked`]; the nodes are stopped and the
/// plant's log is kept for `amsim run --recover` if it holds rows.
pub fn run_then<E>(
    opts: &RunOptions,
    save: impl FnOnce(&RunOutcome) -> std::result::Result<(), E>,
) -> crate::error::Result<(RunOutcome, std::result::Result<(), E>)> {
    run_observed(opts, None, save)
}

/// [`run_then`], telling `on_progress` (if any) how far the loop is while it runs
/// ([`Run::supervise_with`]).
pub fn run_observed<E>(
    opts: &RunOptions,
    on_progress: Option<&mut dyn FnMut(&RunProgress)>,
    save: impl FnOnce(&RunOutcome) -> std::result::Result<(), E>,
) -> crate::error::Result<(RunOutcome, std::result::Result<(), E>)> {
    let go = std::panic::AssertUnwindSafe(|| {
        let mut run = Run::start(opts)?;
        run.handshake()?;
        run.supervise_with(on_progress);
        run.finish_then(save)
    });
    std::panic::catch_unwind(go).unwrap_or_else(|p| {
        let msg = p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic".into());
        Err(IpcError::Panicked(msg))
    })
}
