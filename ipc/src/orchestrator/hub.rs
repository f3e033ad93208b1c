//! The orchestrator's iceoryx2 side: it creates every service of the run (so nodes only open
//! them), writes the control blackboard, reads the status blackboards and rings the nodes'
//! listeners after changing the phase.

use crate::domain::Domain;
use crate::error::Result;
use crate::payload::{
    CommandMsg, ControlMsg, EstimateMsg, MeasurementMsg, Phase, ProgressMsg, StatusMsg,
    TelemetryMsg, LAYOUT_VERSION,
};
use crate::role::Role;
use crate::services::{
    self, ControlBell, Svc, COMMAND, CONTROL_BOARD, ESTIMATE, MEASUREMENT, PROGRESS_BOARD,
};
use iceoryx2::port::reader::EntryHandle;
use iceoryx2::port::writer::EntryHandleMut;
use iceoryx2::service::port_factory::PortFactory;
use iceoryx2::service::port_factory::{blackboard, event, publish_subscribe};

type PubSub<T> = publish_subscribe::PortFactory<Svc, T, ()>;

/// The run's services as the orchestrator holds them (drop it before removing the files).
pub struct Hub {
    control: EntryHandleMut<Svc, u64, ControlMsg>,
    status: Vec<EntryHandle<Svc, u64, StatusMsg>>,
    progress: EntryHandle<Svc, u64, ProgressMsg>,
    bells: Vec<ControlBell>,
    _boards: Vec<blackboard::PortFactory<Svc, u64>>,
    _pubsub: (
        PubSub<MeasurementMsg>,
        PubSub<EstimateMsg>,
        PubSub<CommandMsg>,
    ),
    telemetry: PubSub<TelemetryMsg>,
    _events: Vec<event::PortFactory<Svc>>,
    node: iceoryx2::node::Node<Svc>,
}

impl Hub {
    /// Join `domain` as the orchestrator and create the run's services (the telemetry
    /// service's overflow depends on `lockstep`, see [`services::create_telemetry`]).
    pub fn open(domain: &Domain, lockstep: bool) -> Result<Self> {
        // Owner-only from the start (docs/ipc-protocol.md, "Permissions").
        domain.create_private_root()?;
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
        let progress_board = services::create_board::<ProgressMsg>(&node, PROGRESS_BOARD)?;
        let progress = services::board_reader::<ProgressMsg>(&progress_board, PROGRESS_BOARD)?;
        boards.push(progress_board);
        let pubsub = (
            services::pubsub::<MeasurementMsg>(&node, MEASUREMENT)?,
            services::pubsub::<EstimateMsg>(&node, ESTIMATE)?,
            services::pubsub::<CommandMsg>(&node, COMMAND)?,
        );
        let telemetry = services::create_telemetry(&node, lockstep)?;
        let mut events = Vec::new();
        for s in [MEASUREMENT, ESTIMATE, COMMAND] {
            events.push(services::event(&node, &services::wake_name(s))?);
        }
        let bells = Role::ALL
            .iter()
            .map(|&r| ControlBell::open(&node, r))
            .collect::<Result<Vec<_>>>()?;
        // Before the orchestrator announces the domain: iceoryx2 made its global management
        // segment 0666.
        domain.restrict_permissions();
        Ok(Self {
            control,
            status,
            progress,
            bells,
            _boards: boards,
            _pubsub: pubsub,
            telemetry,
            _events: events,
            node,
        })
    }

    /// The latest status of `role`.
    pub fn status(&self, role: Role) -> StatusMsg {
        *self.status[role.index()].get()
    }

    /// The latest status of every role, in [`Role::ALL`] order.
    pub fn statuses(&self) -> [StatusMsg; 3] {
        Role::ALL.map(|r| self.status(r))
    }

    /// The plant's latest progress (layout 0 before it first wrote it).
    pub fn progress(&self) -> ProgressMsg {
        *self.progress.get()
    }

    /// Tell every node the run's phase, and wake them to read it.
    pub fn set_phase(&self, phase: Phase) {
        self.control.update_with_copy(ControlMsg {
            layout: LAYOUT_VERSION,
            phase: phase as u32,
            ..ControlMsg::default()
        });
        for b in &self.bells {
            if let Err(e) = b.ring() {
                tracing::debug!("ringing a node: {e}");
            }
        }
    }

    /// Subscribers attached to the telemetry service (taps).
    pub fn taps(&self) -> usize {
        self.telemetry.dynamic_config().number_of_subscribers()
    }

    /// Let iceoryx2 reclaim the port slots of nodes that died.
    pub fn cleanup_dead_nodes(&self) {
        let _ = self.node.try_cleanup_dead_nodes();
    }
}
