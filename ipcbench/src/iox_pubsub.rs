//! iceoryx2 publish-subscribe links: a `[u8]` slice service per direction (`a2b`, `b2a`),
//! plus, for the blocking variants, an event service per direction (`a2b/wake`, `b2a/wake`)
//! whose notifier the sender rings after every send.
//!
//! - [`Transport::IoxPoll`]: the receiver polls `receive()` (see [`crate::link::poll`]).
//! - [`Transport::IoxEvent`]: the receiver blocks in `Listener::timed_wait`.
//! - [`Transport::IoxWaitset`]: the receiver blocks in a `WaitSet` the listener is attached to.
//!
//! The sender writes the header and the last byte into the loaned chunk and leaves the rest of
//! the body as it is in shared memory, as the iceoryx2 project's own benchmark does (it loans
//! uninitialized and sends): zero-copy means the producer writes its data in place once, and
//! that write is the producer's work, not the transport's.

use crate::error::{BenchError, Result};
use crate::link::{poll, Link};
use crate::spec::Transport;
use crate::wire::{Header, Received, HEADER_LEN};
use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event, publish_subscribe};
use std::time::{Duration, Instant};

/// The iceoryx2 service flavour (inter-process, single-threaded ports).
pub type Svc = ipc::Service;

/// Which end of a ping-pong.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The benchmark process (sends `a2b`, receives `b2a`).
    Ping,
    /// The echo process.
    Echo,
}

impl Side {
    /// (outgoing, incoming) service names.
    pub fn services(self) -> (&'static str, &'static str) {
        match self {
            Self::Ping => ("bench/a2b", "bench/b2a"),
            Self::Echo => ("bench/b2a", "bench/a2b"),
        }
    }
}

/// Create an iceoryx2 node in the domain of `config`, signal handling disabled.
pub fn node(name: &str, config: &iceoryx2::config::Config) -> Result<Node<Svc>> {
    let n = NodeName::new(name).map_err(|e| BenchError::ice("node name", e))?;
    NodeBuilder::new()
        .name(&n)
        .config(config)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Svc>()
        .map_err(|e| BenchError::ice("creating node", e))
}

/// A service name.
pub fn service_name(name: &str) -> Result<ServiceName> {
    ServiceName::new(name).map_err(|e| BenchError::ice(format!("service name {name}"), e))
}

/// Open (or create) the event service `name`.
pub fn event_service(node: &Node<Svc>, name: &str) -> Result<event::PortFactory<Svc>> {
    node.service_builder(&service_name(name)?)
        .event()
        .max_notifiers(2)
        .max_listeners(2)
        .open_or_create()
        .map_err(|e| BenchError::ice(format!("event service {name}"), e))
}

fn slice_service(
    node: &Node<Svc>,
    name: &str,
) -> Result<publish_subscribe::PortFactory<Svc, [u8], ()>> {
    node.service_builder(&service_name(name)?)
        .publish_subscribe::<[u8]>()
        .history_size(0)
        .subscriber_max_buffer_size(4)
        .enable_safe_overflow(true)
        .max_publishers(1)
        .max_subscribers(1)
        .open_or_create()
        .map_err(|e| BenchError::ice(format!("pub/sub service {name}"), e))
}

struct Ports {
    publisher: Publisher<Svc, [u8], ()>,
    subscriber: Subscriber<Svc, [u8], ()>,
    wake: Option<(Notifier<Svc>, Listener<Svc>)>,
    _services: Vec<Box<dyn std::any::Any>>,
    size: usize,
    _node: Node<Svc>,
}

impl Ports {
    fn open(
        side: Side,
        blocking: bool,
        size: usize,
        config: &iceoryx2::config::Config,
    ) -> Result<Self> {
        let node = node(
            if side == Side::Ping {
                "bench-ping"
            } else {
                "bench-echo"
            },
            config,
        )?;
        let (out, inp) = side.services();
        let out_s = slice_service(&node, out)?;
        let in_s = slice_service(&node, inp)?;
        let subscriber = in_s
            .subscriber_builder()
            .buffer_size(4)
            .create()
            .map_err(|e| BenchError::ice("subscriber", e))?;
        let publisher = out_s
            .publisher_builder()
            .initial_max_slice_len(size)
            .create()
            .map_err(|e| BenchError::ice("publisher", e))?;
        let mut services: Vec<Box<dyn std::any::Any>> = vec![Box::new(out_s), Box::new(in_s)];
        let wake = if blocking {
            let out_e = event_service(&node, &format!("{out}/wake"))?;
            let in_e = event_service(&node, &format!("{inp}/wake"))?;
            let listener = in_e
                .listener_builder()
                .create()
                .map_err(|e| BenchError::ice("listener", e))?;
            let notifier = out_e
                .notifier_builder()
                .create()
                .map_err(|e| BenchError::ice("notifier", e))?;
            services.push(Box::new(out_e));
            services.push(Box::new(in_e));
            Some((notifier, listener))
        } else {
            None
        };
        Ok(Self {
            publisher,
            subscriber,
            wake,
            _services: services,
            size,
            _node: node,
        })
    }
}

enum Strategy<'a> {
    Poll,
    Listener(&'a Listener<Svc>),
    WaitSet(&'a WaitSet<Svc>, &'a Listener<Svc>),
}

struct IoxLink<'a> {
    ports: &'a Ports,
    wait: Strategy<'a>,
}

impl IoxLink<'_> {
    #[inline]
    fn try_take(&self) -> Result<Option<Received>> {
        match self.ports.subscriber.receive() {
            Ok(Some(sample)) => {
                let recv_ns = amsim_ipc::clock::now_ns();
                let b = sample.payload();
                let header = Header::read(b)?;
                Ok(Some(Received {
                    header,
                    recv_ns,
                    last: b[b.len() - 1],
                }))
            }
            Ok(None) => Ok(None),
            Err(e) => Err(BenchError::ice("receive", e)),
        }
    }
}

impl Link for IoxLink<'_> {
    #[inline]
    fn send(&mut self, h: &Header) -> Result<()> {
        let size = self.ports.size;
        let mut sample = self
            .ports
            .publisher
            .loan_slice_uninit(size)
            .map_err(|e| BenchError::ice("loan", e))?;
        let mut raw = [0u8; HEADER_LEN];
        h.write(&mut raw);
        let p = sample.payload_mut();
        for (d, s) in p[..HEADER_LEN].iter_mut().zip(raw) {
            d.write(s);
        }
        p[size - 1].write(h.seq as u8);
        // SAFETY: the header and the last byte are written; the body between them is plain
        // bytes of a shared-memory chunk (zero-filled by the kernel or written by an earlier
        // message) that no one reads — the same as the iceoryx2 benchmark's assume_init
        // right after loan_slice_uninit.
        let sample = unsafe { sample.assume_init() };
        sample.send().map_err(|e| BenchError::ice("send", e))?;
        if let Some((notifier, _)) = &self.ports.wake {
            notifier
                .notify()
                .map_err(|e| BenchError::ice("notify", e))?;
        }
        Ok(())
    }

    #[inline]
    fn recv(&mut self, timeout: Duration) -> Result<Option<Received>> {
        match self.wait {
            Strategy::Poll => poll(timeout, || self.try_take()),
            Strategy::Listener(l) => {
                let start = Instant::now();
                loop {
                    if let Some(r) = self.try_take()? {
                        return Ok(Some(r));
                    }
                    let left = timeout.saturating_sub(start.elapsed());
                    if left.is_zero() {
                        return Ok(None);
                    }
                    l.timed_wait(|_| {}, left)
                        .map_err(|e| BenchError::ice("listener wait", e))?;
                }
            }
            Strategy::WaitSet(ws, l) => {
                let start = Instant::now();
                loop {
                    if let Some(r) = self.try_take()? {
                        return Ok(Some(r));
                    }
                    let left = timeout.saturating_sub(start.elapsed());
                    if left.is_zero() {
                        return Ok(None);
                    }
                    let mut drained = Ok(());
                    ws.wait_and_process_once_with_timeout(
                        |_| {
                            drained = l.try_wait(|_| {}).map(|_| ());
                            CallbackProgression::Continue
                        },
                        left,
                    )
                    .map_err(|e| BenchError::ice("waitset wait", e))?;
                    drained.map_err(|e| BenchError::ice("listener drain", e))?;
                }
            }
        }
    }
}

/// Open the pub/sub link of `transport` (one of the three pub/sub variants) for `side`, with
/// messages of `size` bytes, and run `f` on it. Ports and node are dropped before returning.
pub fn with_link<R>(
    transport: Transport,
    side: Side,
    size: usize,
    config: &iceoryx2::config::Config,
    f: impl FnOnce(&mut dyn Link) -> Result<R>,
) -> Result<R> {
    let blocking = match transport {
        Transport::IoxPoll => false,
        Transport::IoxEvent | Transport::IoxWaitset => true,
        other => return Err(BenchError::Spec(format!("{other} is not iceoryx2 pub/sub"))),
    };
    let ports = Ports::open(side, blocking, size, config)?;
    match (&ports.wake, transport) {
        (Some((_, l)), Transport::IoxWaitset) => {
            let ws = WaitSetBuilder::new()
                .signal_handling_mode(SignalHandlingMode::Disabled)
                .create::<Svc>()
                .map_err(|e| BenchError::ice("waitset", e))?;
            let _guard = ws
                .attach_notification(l)
                .map_err(|e| BenchError::ice("waitset attach", e))?;
            let mut link = IoxLink {
                ports: &ports,
                wait: Strategy::WaitSet(&ws, l),
            };
            f(&mut link)
        }
        (Some((_, l)), _) => f(&mut IoxLink {
            ports: &ports,
            wait: Strategy::Listener(l),
        }),
        (None, _) => f(&mut IoxLink {
            ports: &ports,
            wait: Strategy::Poll,
        }),
    }
}
