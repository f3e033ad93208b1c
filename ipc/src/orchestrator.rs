//! `amsim run`: start the three nodes in a fresh iceoryx2 domain, handshake, watch them, stop
//! them, collect the plant's log and timing, and remove every shared-memory file of the run.
//!
//! Failure handling: the orchestrator polls its children every [`POLL`]. A node that exits
//! while the run is going (killed, crashed, or its own watchdog fired because its upstream
//! went silent) ends the run: the orchestrator names the culprit — a killed or crashed node
//! itself; for a watchdog exit, the first node of the chain plant → observer → controller that
//! is behind its upstream according to the status blackboards — tells everyone to stop, waits
//! up to [`STOP_GRACE`] for the plant to flush its log, then kills what is left.

use crate::domain::{self, Domain};
use crate::error::{IpcError, Result};
use crate::load::{self, Load};
use crate::log::read_log;
use crate::node::plant::PlantReport;
use crate::node::EXIT_WATCHDOG;
use crate::payload::{CommandMsg, ControlMsg, EstimateMsg, MeasurementMsg, Phase, StatusMsg};
use crate::services::{self, ControlBell, Svc, COMMAND, CONTROL_BOARD, ESTIMATE, MEASUREMENT};
use crate::signals;
use crate::spec::{Mode, Placement, Role, RunSpec, Timing};
use amsim_controller::sample::Sample;
use amsim_controller::{ControllerKind, Scenario};
use serde::Serialize;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, ExitStatus};
use std::time::{Duration, Instant};

/// How often the orchestrator looks at its children.
pub const POLL: Duration = Duration::from_millis(2);
/// How long stopped nodes get to exit before they are killed.
pub const STOP_GRACE: Duration = Duration::from_secs(3);

/// What to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Pacing mode.
    pub mode: Mode,
    /// The control law.
    pub controller: ControllerKind,
    /// The scenario.
    pub scenario: Scenario,
    /// Where the run's scratch files go (a subdirectory is created and removed).
    pub out_dir: PathBuf,
    /// Timing (realtime period, deadline, watchdog).
    pub timing: Timing,
    /// CPU placement and scheduling of the nodes.
    pub placement: Placement,
    /// The executable that runs a node as `<exe> node <role> --spec <file>`.
    pub exe: PathBuf,
    /// How long the nodes get to become ready.
    pub handshake_timeout: Duration,
}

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
    /// Exit status, as text.
    pub exit: String,
    /// Samples it completed.
    pub samples_done: u64,
    /// CPU it was pinned to.
    pub cpu: Option<i32>,
    /// SCHED_FIFO priority it obtained.
    pub fifo: Option<i32>,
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

type PubSub<T> = iceoryx2::service::port_factory::publish_subscribe::PortFactory<Svc, T, ()>;

/// The orchestrator's iceoryx2 side (dropped before the files are removed).
struct Hub {
    control: iceoryx2::port::writer::EntryHandleMut<Svc, u64, ControlMsg>,
    status: Vec<iceoryx2::port::reader::EntryHandle<Svc, u64, StatusMsg>>,
    bells: Vec<ControlBell>,
    _boards: Vec<iceoryx2::service::port_factory::blackboard::PortFactory<Svc, u64>>,
    _pubsub: (
        PubSub<MeasurementMsg>,
        PubSub<EstimateMsg>,
        PubSub<CommandMsg>,
    ),
    _events: Vec<iceoryx2::service::port_factory::event::PortFactory<Svc>>,
    node: iceoryx2::node::Node<Svc>,
}

impl Hub {
    fn open(domain: &Domain) -> Result<Self> {
        let node = services::create_node("orchestrator", &domain.config()?)?;
        let _ = node.try_cleanup_dead_nodes();
        let control_board = services::create_board::<ControlMsg>(&node, CONTROL_BOARD)?;
        let control = services::board_writer::<ControlMsg>(&control_board, CONTROL_BOARD)?;
        let mut boards = vec![control_board];
        let mut status = Vec::new();
        for role in Role::ALL {
            let name = services::status_name(role);
            let b = services::create_board::<StatusMsg>(&node, &name)?;
            status.push(services::board_reader::<StatusMsg>(&b, &name)?);
            boards.push(b);
        }
        let pubsub = (
            services::pubsub::<MeasurementMsg>(&node, MEASUREMENT)?,
            services::pubsub::<EstimateMsg>(&node, ESTIMATE)?,
            services::pubsub::<CommandMsg>(&node, COMMAND)?,
        );
        let mut events = Vec::new();
        for s in [MEASUREMENT, ESTIMATE, COMMAND] {
            events.push(services::event(&node, &services::wake_name(s))?);
        }
        let bells = Role::ALL
            .iter()
            .map(|&r| ControlBell::open(&node, r))
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            control,
            status,
            bells,
            _boards: boards,
            _pubsub: pubsub,
            _events: events,
            node,
        })
    }

    fn status(&self, role: Role) -> StatusMsg {
        *self.status[role.index()].get()
    }

    fn set_phase(&self, phase: Phase) {
        self.control.update_with_copy(ControlMsg {
            phase: phase as u32,
            ..ControlMsg::default()
        });
        for b in &self.bells {
            if let Err(e) = b.ring() {
                tracing::debug!("ringing a node: {e}");
            }
        }
    }
}

struct Proc {
    role: Role,
    child: Child,
    exit: Option<ExitStatus>,
}

fn describe(status: &ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(0), _) => "exited normally".into(),
        (Some(c), _) if c == i32::from(EXIT_WATCHDOG) => "exited: its watchdog fired".into(),
        (Some(c), _) => format!("failed (exit status {c})"),
        (None, Some(s)) => format!("was killed by signal {s} ({})", signal_name(s)),
        _ => "ended".into(),
    }
}

fn signal_name(s: i32) -> &'static str {
    match s {
        libc::SIGKILL => "SIGKILL",
        libc::SIGTERM => "SIGTERM",
        libc::SIGINT => "SIGINT",
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGABRT => "SIGABRT",
        libc::SIGBUS => "SIGBUS",
        _ => "signal",
    }
}

fn spawn(exe: &Path, role: Role, spec_path: &Path) -> Result<Child> {
    let mut cmd = std::process::Command::new(exe);
    cmd.arg("node")
        .arg(role.name())
        .arg("--spec")
        .arg(spec_path)
        .stdin(std::process::Stdio::null())
        // Own process group: a terminal's Ctrl-C reaches only the orchestrator, which then
        // stops the nodes in order (the plant flushes its log).
        .process_group(0);
    // SAFETY: prctl is async-signal-safe; the closure allocates nothing.
    unsafe {
        cmd.pre_exec(|| {
            // If the orchestrator dies, the nodes get SIGTERM and shut down.
            libc::prctl(
                libc::PR_SET_PDEATHSIG,
                libc::SIGTERM as libc::c_ulong,
                0,
                0,
                0,
            );
            Ok(())
        });
    }
    cmd.spawn()
        .map_err(|e| IpcError::io(format!("starting `{} node {role}`", exe.display()), e))
}

/// The sample a node was at, from its progress (plant: the sample whose measurement it
/// published last; observer / controller: the first sample they did not answer).
fn at_sample(role: Role, s: &StatusMsg) -> u64 {
    match role {
        Role::Plant => s.done.saturating_sub(1),
        _ => s.done,
    }
}

/// After a watchdog fired: the first node of the chain that is behind its upstream.
fn stalled(hub: &Hub) -> Role {
    let [p, o, c] = Role::ALL.map(|r| hub.status(r).done);
    if o < p {
        Role::Observer
    } else if c < o {
        Role::Controller
    } else {
        Role::Plant
    }
}

/// Run the three nodes to the end of the scenario (or the first failure). Returns the rows
/// logged and the report; a node failure is reported in `report.failure`, not as an error.
pub fn run(opts: &RunOptions) -> Result<RunOutcome> {
    let started = Instant::now();
    signals::install();
    let stale_files_removed = domain::remove_stale_domains();
    let domain = Domain::unique();
    let scratch = opts.out_dir.join(format!(
        ".amsim-run-{}",
        domain.prefix.trim_end_matches('_')
    ));
    std::fs::create_dir_all(&scratch)
        .map_err(|e| IpcError::io(format!("creating {}", scratch.display()), e))?;
    let result = run_in(opts, &domain, &scratch, started, stale_files_removed);
    let _ = std::fs::remove_dir_all(&scratch);
    // Whatever happened above, nothing of this run stays in /dev/shm or the root.
    domain.remove_resources();
    let mut outcome = result?;
    outcome.report.files_left = domain.shm_files().len() + domain.root_files().len();
    outcome.report.wall_seconds = started.elapsed().as_secs_f64();
    Ok(outcome)
}

fn run_in(
    opts: &RunOptions,
    domain: &Domain,
    scratch: &Path,
    started: Instant,
    stale_files_removed: usize,
) -> Result<RunOutcome> {
    let scenario_toml = opts.scenario.to_toml();
    let reparsed = Scenario::parse(&scenario_toml, "<run spec>", &[])
        .map_err(|e| IpcError::Spec(format!("the scenario does not survive TOML: {e}")))?;
    if reparsed != opts.scenario {
        return Err(IpcError::Spec(
            "the scenario changes when written as TOML and read back".into(),
        ));
    }
    let spec = RunSpec {
        domain: domain.clone(),
        mode: opts.mode,
        controller: opts.controller,
        timing: opts.timing,
        placement: opts.placement,
        scenario_toml,
        log_path: scratch.join("plant.log"),
        report_path: scratch.join("plant-report.json"),
    };
    let spec_path = scratch.join("spec.json");
    spec.write(&spec_path)?;

    let hub = Hub::open(domain)?;
    let load0 = load::Snapshot::take();
    let mut procs: Vec<Proc> = Vec::new();
    for role in Role::ALL {
        match spawn(&opts.exe, role, &spec_path) {
            Ok(child) => procs.push(Proc {
                role,
                child,
                exit: None,
            }),
            Err(e) => {
                hub.set_phase(Phase::Stopping);
                reap_all(&mut procs, STOP_GRACE);
                return Err(e);
            }
        }
    }

    let wd_ms = opts.timing.watchdog_ns / 1_000_000;
    let mut failure: Option<NodeFailure> = None;
    let mut interrupted = false;
    let handshake_started = Instant::now();

    // Handshake: every node has created its ports (so no sample can be lost) before go.
    loop {
        if let Some(f) = poll_exits(&mut procs, &hub, &mut failure, Stage::Starting, wd_ms) {
            tracing::debug!("{f}");
        }
        if failure.is_some() {
            break;
        }
        if signals::stop_requested() {
            interrupted = true;
            break;
        }
        let ready = Role::ALL
            .iter()
            .all(|&r| Phase::from_u32(hub.status(r).phase) == Phase::Ready);
        if ready {
            break;
        }
        if handshake_started.elapsed() > opts.handshake_timeout {
            let role = Role::ALL
                .into_iter()
                .find(|&r| Phase::from_u32(hub.status(r).phase) != Phase::Ready)
                .unwrap_or(Role::Plant);
            hub.set_phase(Phase::Stopping);
            reap_all(&mut procs, STOP_GRACE);
            return Err(IpcError::Handshake {
                role,
                timeout_ms: opts.handshake_timeout.as_millis() as u64,
            });
        }
        std::thread::sleep(Duration::from_micros(500));
    }
    let handshake_ms = handshake_started.elapsed().as_secs_f64() * 1e3;

    if failure.is_none() && !interrupted {
        hub.set_phase(Phase::Running);
        loop {
            poll_exits(&mut procs, &hub, &mut failure, Stage::Running, wd_ms);
            let plant_done = procs[Role::Plant.index()].exit.is_some();
            if failure.is_some() || plant_done {
                break;
            }
            if signals::stop_requested() {
                interrupted = true;
                break;
            }
            std::thread::sleep(POLL);
        }
    }

    // Stop: tell everyone, give the plant time to flush, then kill what is left.
    hub.set_phase(Phase::Stopping);
    let deadline = Instant::now() + STOP_GRACE;
    while procs.iter().any(|p| p.exit.is_none()) && Instant::now() < deadline {
        poll_exits(&mut procs, &hub, &mut failure, Stage::Stopping, wd_ms);
        std::thread::sleep(POLL);
    }
    reap_all(&mut procs, Duration::ZERO);
    if failure.is_none() && !interrupted {
        // The plant ended; did it end well?
        let plant = &procs[Role::Plant.index()];
        if let Some(st) = plant.exit.filter(|s| !s.success()) {
            failure = Some(NodeFailure {
                node: Role::Plant,
                pid: plant.child.id(),
                at_sample: at_sample(Role::Plant, &hub.status(Role::Plant)),
                cause: describe(&st),
            });
        }
    }
    let load = load0.load_since();

    let nodes = procs
        .iter()
        .map(|p| {
            let s = hub.status(p.role);
            NodeSummary {
                node: p.role,
                pid: p.child.id(),
                exit: p.exit.as_ref().map_or("unknown".into(), describe),
                samples_done: s.done,
                cpu: (s.cpu >= 0).then_some(s.cpu),
                fifo: (s.fifo > 0).then_some(s.fifo),
            }
        })
        .collect();

    // Resources of killed nodes: let iceoryx2 reclaim them, then drop our side.
    let _ = hub.node.try_cleanup_dead_nodes();
    drop(hub);

    let (rows, torn) = match read_log(&spec.log_path) {
        Ok(r) => r,
        Err(e) if failure.is_some() || interrupted => {
            tracing::warn!("no usable log: {e}");
            (Vec::new(), false)
        }
        Err(e) => return Err(e),
    };
    if torn {
        tracing::warn!("the plant log ended in a partial row (dropped)");
    }
    let plant = std::fs::read_to_string(&spec.report_path)
        .ok()
        .and_then(|t| serde_json::from_str::<PlantReport>(&t).ok());
    if let (None, false, Some(p)) = (&failure, interrupted, &plant) {
        // The plant ended "normally" but early without diverging: it was told to stop by
        // someone else (e.g. SIGTERM sent to it directly).
        if !p.completed && p.divergence.is_none() {
            failure = Some(NodeFailure {
                node: Role::Plant,
                pid: nodes_pid(&procs, Role::Plant),
                at_sample: p.rows_logged,
                cause: p.failure.clone().unwrap_or_else(|| "ended early".into()),
            });
        }
    }
    let report = RunReport {
        controller: opts.controller,
        mode: opts.mode,
        timing: opts.timing,
        placement: opts.placement,
        domain_prefix: domain.prefix.clone(),
        wall_seconds: started.elapsed().as_secs_f64(),
        handshake_ms,
        plant,
        rows: rows.len() as u64,
        failure,
        interrupted,
        nodes,
        load,
        stale_files_removed,
        files_left: 0,
    };
    Ok(RunOutcome { rows, report })
}

fn nodes_pid(procs: &[Proc], role: Role) -> u32 {
    procs[role.index()].child.id()
}

/// Where the run is, for judging an exit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stage {
    Starting,
    Running,
    Stopping,
}

/// Collect exits; on the first unexpected one, decide who is to blame and begin the stop.
fn poll_exits(
    procs: &mut [Proc],
    hub: &Hub,
    failure: &mut Option<NodeFailure>,
    stage: Stage,
    watchdog_ms: u64,
) -> Option<String> {
    let mut note = None;
    for i in 0..procs.len() {
        if procs[i].exit.is_some() {
            continue;
        }
        let Ok(Some(st)) = procs[i].child.try_wait() else {
            continue;
        };
        procs[i].exit = Some(st);
        let role = procs[i].role;
        let expected = stage == Stage::Stopping || (role == Role::Plant && st.success());
        if expected || failure.is_some() {
            continue;
        }
        let watchdog = st.code() == Some(i32::from(EXIT_WATCHDOG));
        let culprit = if watchdog { stalled(hub) } else { role };
        let pid = procs[culprit.index()].child.id();
        let cause = if watchdog && culprit != role {
            format!("stopped answering ({role}'s watchdog fired after {watchdog_ms} ms)")
        } else if watchdog {
            // It timed out waiting for its upstream, yet is itself behind: the whole loop
            // stalled (on this VM: the machine was starved for longer than the watchdog).
            format!("stalled with the whole loop for over {watchdog_ms} ms (machine overloaded?)")
        } else if stage == Stage::Starting {
            format!("{} during start-up", describe(&st))
        } else {
            describe(&st)
        };
        let f = NodeFailure {
            node: culprit,
            pid,
            at_sample: at_sample(culprit, &hub.status(culprit)),
            cause,
        };
        note = Some(f.to_string());
        *failure = Some(f);
        hub.set_phase(Phase::Stopping);
    }
    note
}

/// Wait up to `grace` for every child, then SIGKILL (by pid, our own children only) and reap.
fn reap_all(procs: &mut [Proc], grace: Duration) {
    let deadline = Instant::now() + grace;
    for p in procs.iter_mut() {
        while p.exit.is_none() {
            if let Ok(Some(st)) = p.child.try_wait() {
                p.exit = Some(st);
                break;
            }
            if Instant::now() >= deadline {
                let _ = p.child.kill();
                p.exit = p.child.wait().ok();
                break;
            }
            std::thread::sleep(POLL);
        }
    }
}
