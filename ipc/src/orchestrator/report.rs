//! What a run reports: `run.json` ([`RunReport`]), the failure that ended it and who is to
//! blame ([`NodeFailure`]), each node's summary, and the rows ([`RunOutcome`]).

use crate::load::Load;
use crate::node::PlantReport;
use crate::role::Role;
use crate::spec::{Mode, Placement, Timing};
use amsim_controller::sample::Sample;
use amsim_controller::ControllerKind;
use serde::Serialize;

/// Why a run ended early, and who is to blame.
#[derive(Debug, Clone, Serialize)]
pub struct NodeFailure {
    /// The node that failed (or stopped answering).
    pub node: Role,
    /// Its pid.
    pub pid: u32,
    /// The sample it was at: the first sample it did not deliver.
    pub at_sample: u64,
    /// What happened, for people.
    pub cause: String,
}

impl std::fmt::Display for NodeFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "node `{}` (pid {}) {} at sample {}",
            self.node, self.pid, self.cause, self.at_sample
        )
    }
}

/// One node as the orchestrator saw it.
#[derive(Debug, Clone, Serialize)]
pub struct NodeSummary {
    /// Role.
    pub node: Role,
    /// Pid.
    pub pid: u32,
    /// Whether an outside process played it (`--external`).
    pub external: bool,
    /// Exit status, as text.
    pub exit: String,
    /// Samples it completed.
    pub samples_done: u64,
    /// CPU it was pinned to.
    pub cpu: Option<i32>,
    /// SCHED_FIFO priority it obtained.
    pub fifo: Option<i32>,
    /// Times its process did not run for at least 20 ms although it should have
    /// (`amsim_ipc::node::stall`).
    pub stalls: u64,
    /// Its longest stall, ms.
    pub longest_stall_ms: f64,
}

/// A stall of the whole machine: every node's process stopped running for the same wall time
/// (SIGSTOP of every node, a paused VM, a starved machine). Not a node failure.
#[derive(Debug, Clone, Serialize)]
pub struct MachineStall {
    /// How long every node was stalled at once, s.
    pub seconds: f64,
    /// Each node's longest stall (plant, observer, controller), ms.
    pub nodes_longest_ms: [f64; 3],
}

/// Everything `run.json` reports.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    /// The control law.
    pub controller: ControllerKind,
    /// Pacing mode.
    pub mode: Mode,
    /// Timing settings.
    pub timing: Timing,
    /// Placement requested.
    pub placement: Placement,
    /// The iceoryx2 prefix of the run.
    pub domain_prefix: String,
    /// The domain name (`--domain`), if named.
    pub domain_name: Option<String>,
    /// The role played by an outside process (`--external`), if any.
    pub external: Option<Role>,
    /// Imported FMUs the controller and plant nodes ran (`controller` above is then not the
    /// law of a controller FMU run).
    pub fmus: crate::spec::NodeFmus,
    /// Taps attached to `amsim/telemetry` at go (counted with `--wait-for-taps` only).
    pub taps_at_go: usize,
    /// Wall time of the whole run including start-up and shutdown, s.
    pub wall_seconds: f64,
    /// Start-up: spawn to all nodes ready, ms.
    pub handshake_ms: f64,
    /// The plant's report (missing if the plant died before writing it).
    pub plant: Option<PlantReport>,
    /// Rows recovered from the log.
    pub rows: u64,
    /// The failure that ended the run, if any.
    pub failure: Option<NodeFailure>,
    /// Whether SIGINT/SIGTERM stopped the run.
    pub interrupted: bool,
    /// The nodes.
    pub nodes: Vec<NodeSummary>,
    /// How the hub process (the orchestrator's iceoryx2 side) ended.
    pub hub: String,
    /// Set if the hub was lost during the run (crashed or hung: the run's shared memory was
    /// damaged); the nodes were then stopped by SIGTERM.
    pub shared_memory_fault: Option<String>,
    /// The longest stall of the whole machine during the run, if every node went through one
    /// at once (see [`MachineStall`]).
    pub machine_stall: Option<MachineStall>,
    /// Machine load during the run.
    pub load: Load,
    /// Stale files of dead earlier runs removed at start.
    pub stale_files_removed: usize,
    /// Files of this run left in /dev/shm or the iceoryx2 root after cleanup (should be 0).
    pub files_left: usize,
}

/// The outcome of a run.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The logged rows (complete, or up to the failure).
    pub rows: Vec<Sample>,
    /// The report.
    pub report: RunReport,
}

/// How far a run's loop is while it runs ([`super::Run::progress`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RunProgress {
    /// Samples the plant has completed.
    pub done: u64,
    /// Samples of a complete run (N + 1).
    pub planned: u64,
    /// The plant's progress board (deadline misses, latency so far), if it was read.
    pub board: Option<crate::payload::ProgressMsg>,
}
