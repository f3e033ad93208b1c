//! The service layout of a run and the helpers that open it.
//!
//! | service                     | pattern    | writer       | readers                 |
//! |-----------------------------|------------|--------------|-------------------------|
//! | `amsim/measurement`         | pub/sub    | plant        | observer, controller    |
//! | `amsim/estimate`            | pub/sub    | observer     | controller              |
//! | `amsim/command`             | pub/sub    | controller   | plant                   |
//! | `amsim/<service>/wake`      | event      | its writer + orchestrator | its consumer |
//! | `amsim/control`             | blackboard | orchestrator | all nodes               |
//! | `amsim/status/<role>`       | blackboard | that node    | orchestrator            |
//! | `amsim/telemetry`           | pub/sub    | plant        | anyone (taps)           |
//! | `amsim/progress`            | blackboard | plant        | orchestrator, watchers  |
//!
//! A publisher wakes nobody, so every pub/sub service is paired with an event service: the
//! writer sends, then notifies [`DATA`]. The orchestrator also notifies [`CONTROL`] on each
//! consumer's wake service after changing the control blackboard, so every node blocks on
//! exactly one listener. Blackboards hold "latest state": the orchestrator's go / stop and each
//! node's phase and progress (which the orchestrator reads to say at which sample a node died).
//!
//! `amsim/telemetry` is for outside readers only (no wake service: taps poll), so a tap never
//! sits on the loop's services. It has a history and room for several subscribers; in
//! lockstep it does not overflow — the plant waits (bounded by [`TAP_STALL`]) for a tap whose
//! buffer is full, so a tap that keeps up sees every row — and in realtime the oldest rows
//! are dropped instead, so a slow tap never delays the loop.

use crate::error::{IpcError, Result};
use crate::payload::TelemetryMsg;
use crate::role::Role;
use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::reader::EntryHandle;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::writer::EntryHandleMut;
use iceoryx2::port::{BackpressureAction, BackpressureInfo};
use iceoryx2::prelude::BackpressureStrategy;
use iceoryx2::prelude::ZeroCopySend;
use iceoryx2::prelude::{ipc, EventId, NodeBuilder, NodeName, ServiceName, SignalHandlingMode};
use iceoryx2::service::port_factory::{blackboard, event, publish_subscribe};
use std::fmt::Debug;

/// The iceoryx2 service flavour used (inter-process, single-threaded ports).
pub type Svc = ipc::Service;

/// Event id: new data was published.
pub const DATA: EventId = EventId::new(0);
/// Event id: the control blackboard changed.
pub const CONTROL: EventId = EventId::new(1);
/// Largest event id a wake service accepts.
pub const EVENT_ID_MAX: usize = 3;
/// Subscriber buffer (samples a slow reader may fall behind before the oldest is dropped).
pub const BUFFER: usize = 8;

/// The measurement service.
pub const MEASUREMENT: &str = "amsim/measurement";
/// The estimate service.
pub const ESTIMATE: &str = "amsim/estimate";
/// The command service.
pub const COMMAND: &str = "amsim/command";
/// The control blackboard.
pub const CONTROL_BOARD: &str = "amsim/control";
/// The telemetry service (whole CSV rows, for taps).
pub const TELEMETRY: &str = "amsim/telemetry";
/// The progress blackboard (the plant's counters and latency so far, [`crate::payload::ProgressMsg`]).
pub const PROGRESS_BOARD: &str = "amsim/progress";
/// The least wall time between two updates of the progress board by the plant (reading the
/// latency percentiles walks a histogram: a few times per second keeps that off the loop).
pub const PROGRESS_EVERY: std::time::Duration = std::time::Duration::from_millis(100);
/// Telemetry rows kept for a tap that attaches late.
pub const TELEMETRY_HISTORY: usize = 256;
/// Telemetry rows a tap may fall behind (lockstep: before the plant waits for it).
pub const TELEMETRY_BUFFER: usize = 1024;
/// Taps that may attach at once.
pub const TELEMETRY_MAX_SUBSCRIBERS: usize = 4;
/// Lockstep: how long the plant waits for a tap whose buffer is full before it drops the row
/// for that tap (counted in the plant report).
pub const TAP_STALL: std::time::Duration = std::time::Duration::from_secs(1);
/// Publishers per loop service (one writer each).
pub const MAX_PUBLISHERS: usize = 1;
/// Subscribers per loop service.
pub const MAX_SUBSCRIBERS: usize = 4;
/// Notifiers and listeners per wake service.
pub const MAX_EVENT_PORTS: usize = 4;
/// Readers per blackboard.
pub const MAX_READERS: usize = 4;

/// Key of the single entry of each blackboard.
pub const KEY: u64 = 0;

/// The wake-up service paired with a pub/sub service.
pub fn wake_name(service: &str) -> String {
    format!("{service}/wake")
}

/// The status blackboard of `role`.
pub fn status_name(role: Role) -> String {
    format!("amsim/status/{}", role.name())
}

/// The pub/sub service whose wake-ups `role` blocks on (its input).
pub fn input_of(role: Role) -> &'static str {
    match role {
        Role::Plant => COMMAND,
        Role::Observer => MEASUREMENT,
        Role::Controller => ESTIMATE,
    }
}

fn service_name(name: &str) -> Result<ServiceName> {
    ServiceName::new(name).map_err(|e| IpcError::ice(format!("service name {name}"), e))
}

/// Create an iceoryx2 node called `name` in the domain of `config`, with iceoryx2's signal
/// handling disabled (amsim handles SIGINT/SIGTERM itself).
pub fn create_node(name: &str, config: &iceoryx2::config::Config) -> Result<Node<Svc>> {
    // iceoryx2 logs warnings to stderr (e.g. that no config file was read, which is on
    // purpose); keep only errors unless IOX2_LOG_LEVEL asks for more.
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    let node_name =
        NodeName::new(name).map_err(|e| IpcError::ice(format!("node name {name}"), e))?;
    NodeBuilder::new()
        .name(&node_name)
        .config(config)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Svc>()
        .map_err(|e| IpcError::ice(format!("creating node {name}"), e))
}

/// Open (or create) the pub/sub service `name` with payload `T`.
pub fn pubsub<T: Debug + ZeroCopySend + Copy + 'static>(
    node: &Node<Svc>,
    name: &str,
) -> Result<publish_subscribe::PortFactory<Svc, T, ()>> {
    node.service_builder(&service_name(name)?)
        .publish_subscribe::<T>()
        .history_size(0)
        .subscriber_max_buffer_size(BUFFER)
        .enable_safe_overflow(true)
        .max_publishers(MAX_PUBLISHERS)
        .max_subscribers(MAX_SUBSCRIBERS)
        .open_or_create()
        .map_err(|e| IpcError::ice(format!("opening service {name}"), e))
}

/// Open (or create) the event service `name`.
pub fn event(node: &Node<Svc>, name: &str) -> Result<event::PortFactory<Svc>> {
    node.service_builder(&service_name(name)?)
        .event()
        .event_id_max_value(EVENT_ID_MAX)
        .max_notifiers(MAX_EVENT_PORTS)
        .max_listeners(MAX_EVENT_PORTS)
        .open_or_create()
        .map_err(|e| IpcError::ice(format!("opening event service {name}"), e))
}

/// Create the blackboard `name` with one entry of type `T` at [`KEY`].
pub fn create_board<T: ZeroCopySend + Copy + Default + Debug + 'static>(
    node: &Node<Svc>,
    name: &str,
) -> Result<blackboard::PortFactory<Svc, u64>> {
    node.service_builder(&service_name(name)?)
        .blackboard_creator::<u64>()
        .max_readers(MAX_READERS)
        .add_with_default::<T>(KEY)
        .create()
        .map_err(|e| IpcError::ice(format!("creating blackboard {name}"), e))
}

/// Create the telemetry service (the orchestrator does, before the nodes start): lockstep
/// never overflows (the plant waits for a full tap, [`TAP_STALL`]), realtime drops the oldest.
pub fn create_telemetry(
    node: &Node<Svc>,
    lockstep: bool,
) -> Result<publish_subscribe::PortFactory<Svc, TelemetryMsg, ()>> {
    node.service_builder(&service_name(TELEMETRY)?)
        .publish_subscribe::<TelemetryMsg>()
        .history_size(TELEMETRY_HISTORY)
        .subscriber_max_buffer_size(TELEMETRY_BUFFER)
        .enable_safe_overflow(!lockstep)
        .max_publishers(MAX_PUBLISHERS)
        .max_subscribers(TELEMETRY_MAX_SUBSCRIBERS)
        .create()
        .map_err(|e| IpcError::ice(format!("creating service {TELEMETRY}"), e))
}

/// The plant's publisher of telemetry rows. In lockstep a full tap is waited for up to
/// [`TAP_STALL`], then that row is dropped for it and counted.
pub struct TelemetryOutlet {
    publisher: Publisher<Svc, TelemetryMsg, ()>,
    dropped: std::sync::Arc<std::sync::atomic::AtomicU64>,
    _service: publish_subscribe::PortFactory<Svc, TelemetryMsg, ()>,
}

impl TelemetryOutlet {
    /// Open the telemetry service (created by the orchestrator) and its publisher.
    pub fn open(node: &Node<Svc>) -> Result<Self> {
        let ps = node
            .service_builder(&service_name(TELEMETRY)?)
            .publish_subscribe::<TelemetryMsg>()
            .open()
            .map_err(|e| IpcError::ice(format!("opening service {TELEMETRY}"), e))?;
        let dropped = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
        let counter = dropped.clone();
        // Taps that once stalled for TAP_STALL: from then on they are not waited for.
        let stalled = std::sync::Mutex::new(Vec::<u128>::new());
        let publisher = ps
            .publisher_builder()
            .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
            .set_backpressure_handler(move |info: &BackpressureInfo| {
                let mut stalled = stalled.lock().unwrap_or_else(|e| e.into_inner());
                let known = stalled.contains(&info.receiver_port_id);
                if !known && info.elapsed_time < TAP_STALL {
                    std::thread::yield_now();
                    return BackpressureAction::Retry;
                }
                if !known {
                    tracing::warn!(
                        "a telemetry tap stalled for {TAP_STALL:?}: no longer waited for"
                    );
                    stalled.push(info.receiver_port_id);
                }
                counter.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                BackpressureAction::DiscardData
            })
            .create()
            .map_err(|e| IpcError::ice(format!("publisher of {TELEMETRY}"), e))?;
        Ok(Self {
            publisher,
            dropped,
            _service: ps,
        })
    }

    /// Publish one row.
    #[inline]
    pub fn send(&self, msg: TelemetryMsg) -> Result<()> {
        self.publisher
            .send_copy(msg)
            .map(|_| ())
            .map_err(|e| IpcError::ice(format!("sending on {TELEMETRY}"), e))
    }

    /// Rows dropped for a tap that stalled longer than [`TAP_STALL`].
    pub fn dropped(&self) -> u64 {
        self.dropped.load(std::sync::atomic::Ordering::Relaxed)
    }
}

/// Open the blackboard `name` (created by the orchestrator).
pub fn open_board(node: &Node<Svc>, name: &str) -> Result<blackboard::PortFactory<Svc, u64>> {
    node.service_builder(&service_name(name)?)
        .blackboard_opener::<u64>()
        .open()
        .map_err(|e| IpcError::ice(format!("opening blackboard {name}"), e))
}

/// The writable entry of a blackboard.
pub fn board_writer<T: ZeroCopySend + Copy + Debug + 'static>(
    board: &blackboard::PortFactory<Svc, u64>,
    name: &str,
) -> Result<EntryHandleMut<Svc, u64, T>> {
    let writer = board
        .writer_builder()
        .create()
        .map_err(|e| IpcError::ice(format!("writer of {name}"), e))?;
    writer
        .entry::<T>(&KEY)
        .map_err(|e| IpcError::ice(format!("entry of {name}"), e))
}

/// The readable entry of a blackboard.
pub fn board_reader<T: ZeroCopySend + Copy + Debug + 'static>(
    board: &blackboard::PortFactory<Svc, u64>,
    name: &str,
) -> Result<EntryHandle<Svc, u64, T>> {
    let reader = board
        .reader_builder()
        .create()
        .map_err(|e| IpcError::ice(format!("reader of {name}"), e))?;
    reader
        .entry::<T>(&KEY)
        .map_err(|e| IpcError::ice(format!("entry of {name}"), e))
}

/// A publisher with its paired wake-up notifier.
pub struct Outlet<T: Debug + ZeroCopySend + Copy + 'static> {
    publisher: Publisher<Svc, T, ()>,
    notifier: Notifier<Svc>,
    name: &'static str,
    _services: (
        publish_subscribe::PortFactory<Svc, T, ()>,
        event::PortFactory<Svc>,
    ),
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Outlet<T> {
    /// Publisher and notifier of the service `name`.
    pub fn open(node: &Node<Svc>, name: &'static str) -> Result<Self> {
        let ps = pubsub::<T>(node, name)?;
        let ev = event(node, &wake_name(name))?;
        let publisher = ps
            .publisher_builder()
            .create()
            .map_err(|e| IpcError::ice(format!("publisher of {name}"), e))?;
        let notifier = ev
            .notifier_builder()
            .create()
            .map_err(|e| IpcError::ice(format!("notifier of {name}"), e))?;
        Ok(Self {
            publisher,
            notifier,
            name,
            _services: (ps, ev),
        })
    }

    /// Send `value` and wake the readers.
    #[inline]
    pub fn send(&self, value: T) -> Result<()> {
        self.publisher
            .send_copy(value)
            .map_err(|e| IpcError::ice(format!("sending on {}", self.name), e))?;
        self.notifier
            .notify_with_custom_event_id(DATA)
            .map_err(|e| IpcError::ice(format!("notifying {}", self.name), e))?;
        Ok(())
    }
}

/// A subscriber (its wake-ups arrive on the node's [`Inbox`]).
pub struct Intake<T: Debug + ZeroCopySend + Copy + 'static> {
    subscriber: Subscriber<Svc, T, ()>,
    name: &'static str,
    _service: publish_subscribe::PortFactory<Svc, T, ()>,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Intake<T> {
    /// Subscriber of the service `name`.
    pub fn open(node: &Node<Svc>, name: &'static str) -> Result<Self> {
        let ps = pubsub::<T>(node, name)?;
        let subscriber = ps
            .subscriber_builder()
            .buffer_size(BUFFER)
            .create()
            .map_err(|e| IpcError::ice(format!("subscriber of {name}"), e))?;
        Ok(Self {
            subscriber,
            name,
            _service: ps,
        })
    }

    /// The oldest unread sample, if any.
    #[inline]
    pub fn take(&self) -> Result<Option<T>> {
        match self.subscriber.receive() {
            Ok(Some(s)) => Ok(Some(*s.payload())),
            Ok(None) => Ok(None),
            Err(e) => Err(IpcError::ice(format!("receiving on {}", self.name), e)),
        }
    }
}

/// What woke a node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Wake {
    /// New data on the input.
    pub data: bool,
    /// The control blackboard changed.
    pub control: bool,
    /// A signal interrupted the wait.
    pub interrupted: bool,
}

/// The one listener a node blocks on: wake-ups of its input service.
pub struct Inbox {
    listener: Listener<Svc>,
    _service: event::PortFactory<Svc>,
}

impl Inbox {
    /// Listener on the wake service of `input`.
    pub fn open(node: &Node<Svc>, input: &str) -> Result<Self> {
        let ev = event(node, &wake_name(input))?;
        let listener = ev
            .listener_builder()
            .create()
            .map_err(|e| IpcError::ice(format!("listener of {input}"), e))?;
        Ok(Self {
            listener,
            _service: ev,
        })
    }

    /// Block up to `timeout` for a wake-up (returns at once if one is pending), draining
    /// every pending one.
    #[inline]
    pub fn wait(&self, timeout: std::time::Duration) -> Result<Wake> {
        let mut wake = Wake::default();
        let r = self.listener.timed_wait(
            |a| {
                if a.id == DATA {
                    wake.data = true;
                } else if a.id == CONTROL {
                    wake.control = true;
                }
            },
            timeout,
        );
        match r {
            Ok(_) => Ok(wake),
            Err(iceoryx2::port::listener::ListenerWaitError::InterruptSignal) => {
                wake.interrupted = true;
                Ok(wake)
            }
            Err(e) => Err(IpcError::ice("waiting for a wake-up", e)),
        }
    }
}

/// The orchestrator's notifier on a node's wake service (to deliver [`CONTROL`]).
pub struct ControlBell {
    notifier: Notifier<Svc>,
    _service: event::PortFactory<Svc>,
}

impl ControlBell {
    /// Notifier on the wake service of `role`'s input.
    pub fn open(node: &Node<Svc>, role: Role) -> Result<Self> {
        let ev = event(node, &wake_name(input_of(role)))?;
        let notifier = ev
            .notifier_builder()
            .create()
            .map_err(|e| IpcError::ice(format!("control notifier for {role}"), e))?;
        Ok(Self {
            notifier,
            _service: ev,
        })
    }

    /// Ring it.
    pub fn ring(&self) -> Result<()> {
        self.notifier
            .notify_with_custom_event_id(CONTROL)
            .map(|_| ())
            .map_err(|e| IpcError::ice("notifying control", e))
    }
}
