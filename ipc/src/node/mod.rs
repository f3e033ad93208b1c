//! The three node loops and what they share: opening the run's domain, the control and status
//! blackboards, the handshake (report ready, wait for go) and the stop conditions.

pub mod controller;
pub mod observer;
pub mod plant;

use crate::error::{IpcError, Result};
use crate::payload::{ControlMsg, Phase, StatusMsg};
use crate::sched;
use crate::services::{self, Inbox, Svc, CONTROL_BOARD};
use crate::signals;
use crate::spec::{Role, RunSpec};
use amsim_controller::Scenario;
use iceoryx2::node::Node;
use iceoryx2::port::reader::EntryHandle;
use iceoryx2::port::writer::EntryHandleMut;
use iceoryx2::service::port_factory::blackboard;
use std::path::Path;
use std::time::Duration;

/// Exit status of a node whose watchdog fired (its upstream went silent: a symptom, not the
/// cause, of a failure elsewhere).
pub const EXIT_WATCHDOG: u8 = 4;

/// How long a node waits for the orchestrator's go before giving up.
const GO_TIMEOUT: Duration = Duration::from_secs(30);

/// What every node has: its iceoryx2 node, the blackboards, its inbox and the run spec.
pub struct Context {
    /// The run specification.
    pub spec: RunSpec,
    /// The scenario of the run.
    pub scenario: Scenario,
    /// This node's role.
    pub role: Role,
    /// The listener the node blocks on.
    pub inbox: Inbox,
    control: EntryHandle<Svc, u64, ControlMsg>,
    status: EntryHandleMut<Svc, u64, StatusMsg>,
    current: StatusMsg,
    _boards: [blackboard::PortFactory<Svc, u64>; 2],
    /// The iceoryx2 node (dropped last).
    pub node: Node<Svc>,
}

impl Context {
    /// Read the spec at `spec_path`, apply the CPU placement, join the domain and open the
    /// blackboards and the inbox of `role`.
    pub fn open(role: Role, spec_path: &Path) -> Result<Self> {
        signals::install();
        let spec = RunSpec::read(spec_path)?;
        let scenario = spec.scenario()?;
        let applied = sched::apply(spec.placement.cpu[role.index()], spec.placement.fifo);
        for r in &applied.refused {
            tracing::warn!(node = role.name(), "placement not applied: {r}");
        }
        let node = services::create_node(role.name(), &spec.domain.config()?)?;
        let control_board = services::open_board(&node, CONTROL_BOARD)?;
        let status_board = services::open_board(&node, &services::status_name(role))?;
        let control = services::board_reader::<ControlMsg>(&control_board, CONTROL_BOARD)?;
        let status =
            services::board_writer::<StatusMsg>(&status_board, &services::status_name(role))?;
        let inbox = Inbox::open(&node, services::input_of(role))?;
        let current = StatusMsg {
            phase: Phase::Starting as u32,
            pid: u64::from(std::process::id()),
            cpu: applied.cpu.map_or(-1, |c| c as i32),
            fifo: applied.fifo.unwrap_or(0),
            ..StatusMsg::default()
        };
        status.update_with_copy(current);
        Ok(Self {
            spec,
            scenario,
            role,
            inbox,
            control,
            status,
            current,
            _boards: [control_board, status_board],
            node,
        })
    }

    /// Publish this node's phase.
    pub fn set_phase(&mut self, phase: Phase) {
        self.current.phase = phase as u32;
        self.status.update_with_copy(self.current);
    }

    /// Publish this node's progress (samples completed).
    #[inline]
    pub fn set_done(&mut self, done: u64) {
        self.current.done = done;
        self.status.update_with_copy(self.current);
    }

    /// The orchestrator's latest control message.
    #[inline]
    pub fn control(&self) -> ControlMsg {
        *self.control.get()
    }

    /// Whether the node should stop now (orchestrator said so, or SIGINT/SIGTERM).
    #[inline]
    pub fn should_stop(&self) -> bool {
        signals::stop_requested() || Phase::from_u32(self.control().phase) == Phase::Stopping
    }

    /// Report ready (all ports exist) and block until the orchestrator says go. Returns the
    /// control message, or `None` if told to stop first.
    pub fn handshake(&mut self) -> Result<Option<ControlMsg>> {
        self.set_phase(Phase::Ready);
        let start = std::time::Instant::now();
        loop {
            let c = self.control();
            match Phase::from_u32(c.phase) {
                Phase::Running => {
                    self.set_phase(Phase::Running);
                    return Ok(Some(c));
                }
                Phase::Stopping => return Ok(None),
                _ => {}
            }
            if signals::stop_requested() {
                return Ok(None);
            }
            if start.elapsed() > GO_TIMEOUT {
                return Err(IpcError::Spec(format!(
                    "{}: no go from the orchestrator within {} s",
                    self.role,
                    GO_TIMEOUT.as_secs()
                )));
            }
            self.inbox.wait(Duration::from_millis(20))?;
        }
    }

    /// The watchdog time.
    pub fn watchdog(&self) -> Duration {
        Duration::from_nanos(self.spec.timing.watchdog_ns)
    }

    /// Record the final phase.
    pub fn finish(&mut self, result: &Result<()>) {
        self.set_phase(match result {
            Ok(()) => Phase::Done,
            Err(_) => Phase::Failed,
        });
    }
}

/// Run the node `role` of the run described at `spec_path` to completion.
pub fn run(role: Role, spec_path: &Path) -> Result<()> {
    let mut ctx = Context::open(role, spec_path)?;
    let result = match role {
        Role::Plant => plant::run(&mut ctx),
        Role::Observer => observer::run(&mut ctx),
        Role::Controller => controller::run(&mut ctx),
    };
    ctx.finish(&result);
    result
}

/// Run a node as a process's main function: the exit status to end the process with —
/// 0 when done (or stopped on request), [`EXIT_WATCHDOG`] when its watchdog fired, 1 on any
/// other failure (printed to stderr).
pub fn main_exit_code(role: Role, spec_path: &Path) -> u8 {
    match run(role, spec_path) {
        Ok(()) => 0,
        Err(e @ IpcError::Stopped { .. }) => {
            tracing::info!("{e}");
            0
        }
        Err(e @ IpcError::Watchdog { .. }) => {
            eprintln!("error: {e}");
            EXIT_WATCHDOG
        }
        Err(e) => {
            eprintln!("error: {role} node: {e}");
            1
        }
    }
}

/// Parse a node command line `node <role> --spec FILE` (after the program name).
pub fn parse_args(args: &[String]) -> Result<(Role, std::path::PathBuf)> {
    let usage = || IpcError::Spec("usage: node {plant|observer|controller} --spec FILE".into());
    match args {
        [node, role, flag, file] if node == "node" && flag == "--spec" => {
            let role = Role::ALL
                .into_iter()
                .find(|r| r.name() == role)
                .ok_or_else(usage)?;
            Ok((role, file.into()))
        }
        _ => Err(usage()),
    }
}
