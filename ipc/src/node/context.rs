//! What every node has: the run spec, its iceoryx2 node, the control and status blackboards,
//! the one listener it blocks on — and the node side of the handshake.

use super::stall::StallMeter;
use crate::error::{IpcError, Result};
use crate::payload::{ControlMsg, Phase, StatusMsg, LAYOUT_VERSION};
use crate::role::Role;
use crate::sched;
use crate::services::{self, Inbox, Svc, CONTROL_BOARD};
use crate::signals;
use crate::spec::RunSpec;
use amsim_controller::Scenario;
use iceoryx2::node::Node as IoxNode;
use iceoryx2::port::reader::EntryHandle;
use iceoryx2::port::writer::EntryHandleMut;
use iceoryx2::service::port_factory::blackboard;
use std::path::Path;
use std::time::{Duration, Instant};

/// How long a node waits for the orchestrator's go before giving up.
pub const GO_TIMEOUT: Duration = Duration::from_secs(30);

/// A node's connection to its run (opened before the role's ports, dropped after them).
pub struct Context {
    /// The run specification.
    pub spec: RunSpec,
    /// The scenario of the run.
    pub scenario: Scenario,
    /// This node's role.
    pub role: Role,
    /// The listener the node blocks on (wake-ups of its input and of the control blackboard).
    pub inbox: Inbox,
    control: EntryHandle<Svc, u64, ControlMsg>,
    status: EntryHandleMut<Svc, u64, StatusMsg>,
    current: StatusMsg,
    /// When the node last received an input, monotonic ns (the watchdog counts from here).
    pub(super) last_input_ns: u64,
    /// This node's own stalls (not counted as the upstream's silence).
    pub(super) stall: StallMeter,
    _boards: [blackboard::PortFactory<Svc, u64>; 2],
    /// The iceoryx2 node (dropped last).
    pub node: IoxNode<Svc>,
}

impl Context {
    /// Read the spec at `spec_path`, apply the CPU placement, join the domain, open the
    /// blackboards and the inbox of `role`, and publish phase `Starting`.
    pub fn open(role: Role, spec_path: &Path) -> Result<Self> {
        signals::install();
        let spec = RunSpec::read(spec_path)?;
        let scenario = spec.scenario()?;
        let applied = sched::apply(spec.placement.cpu[role.index()], spec.placement.fifo);
        for r in &applied.refused {
            tracing::warn!(node = role.name(), "placement not applied: {r}");
        }
        let node = services::create_node(role.name(), &spec.domain.config()?)?;
        // This node's own directory under the root is 0750 (docs/ipc-protocol.md,
        // "Permissions").
        spec.domain.restrict_permissions();
        let control_board = services::open_board(&node, CONTROL_BOARD)?;
        let status_board = services::open_board(&node, &services::status_name(role))?;
        let control = services::board_reader::<ControlMsg>(&control_board, CONTROL_BOARD)?;
        let status =
            services::board_writer::<StatusMsg>(&status_board, &services::status_name(role))?;
        let inbox = Inbox::open(&node, services::input_of(role))?;
        let current = StatusMsg {
            layout: LAYOUT_VERSION,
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
            last_input_ns: crate::clock::now_ns(),
            stall: StallMeter::default(),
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
        self.current.stalls = self.stall.count;
        self.current.stall_longest_ns = self.stall.longest_ns;
        self.current.stall_longest_end_ns = self.stall.longest_end_ns;
        self.status.update_with_copy(self.current);
    }

    /// The progress last published.
    pub fn done(&self) -> u64 {
        self.current.done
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
    /// control message, or `None` if told to stop first; [`IpcError::NoGo`] after
    /// [`GO_TIMEOUT`]. Starts the watchdog at go.
    pub fn handshake(&mut self) -> Result<Option<ControlMsg>> {
        self.set_phase(Phase::Ready);
        let start = Instant::now();
        loop {
            let c = self.control();
            match Phase::from_u32(c.phase) {
                Phase::Running => {
                    self.set_phase(Phase::Running);
                    self.last_input_ns = crate::clock::now_ns();
                    return Ok(Some(c));
                }
                Phase::Stopping => return Ok(None),
                _ => {}
            }
            if signals::stop_requested() {
                return Ok(None);
            }
            if start.elapsed() > GO_TIMEOUT {
                return Err(IpcError::NoGo {
                    role: self.role,
                    timeout_ms: GO_TIMEOUT.as_millis() as u64,
                });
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
        self.current.stalls = self.stall.count;
        self.current.stall_longest_ns = self.stall.longest_ns;
        self.current.stall_longest_end_ns = self.stall.longest_end_ns;
        self.set_phase(match result {
            Ok(()) => Phase::Done,
            Err(_) => Phase::Failed,
        });
    }
}
