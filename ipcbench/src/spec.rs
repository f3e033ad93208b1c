//! What one benchmark case measures: transport, payload size, pacing, CPU placement and
//! iteration counts; and the specification handed to the echo process.

use serde::{Deserialize, Serialize};
use std::fmt;

/// A transport under test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Transport {
    /// iceoryx2 publish-subscribe, both sides busy-poll `receive()`.
    IoxPoll,
    /// iceoryx2 publish-subscribe plus an event service; the receiver blocks on its listener.
    IoxEvent,
    /// iceoryx2 publish-subscribe plus an event service; the receiver blocks in a WaitSet.
    IoxWaitset,
    /// iceoryx2 request-response, both sides busy-poll.
    IoxReqres,
    /// Unix stream socket, postcard-serialized, length-prefixed frames, blocking reads.
    UdsStream,
    /// Unix datagram socket, postcard-serialized, chunked into 64 KiB datagrams.
    UdsDgram,
    /// UDP on 127.0.0.1, postcard-serialized, one datagram per message (≤ 65 507 bytes).
    Udp,
}

impl Transport {
    /// Every two-process transport, in report order.
    pub const ALL: [Self; 7] = [
        Self::IoxPoll,
        Self::IoxEvent,
        Self::IoxWaitset,
        Self::IoxReqres,
        Self::UdsStream,
        Self::UdsDgram,
        Self::Udp,
    ];

    /// Short name used in tables, CSV and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::IoxPoll => "iox-poll",
            Self::IoxEvent => "iox-event",
            Self::IoxWaitset => "iox-waitset",
            Self::IoxReqres => "iox-reqres",
            Self::UdsStream => "uds-stream",
            Self::UdsDgram => "uds-dgram",
            Self::Udp => "udp",
        }
    }

    /// Parse a [`Transport::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.name() == s)
    }

    /// Whether the transport is iceoryx2 (zero-copy, no serialization).
    pub fn is_iceoryx(self) -> bool {
        matches!(
            self,
            Self::IoxPoll | Self::IoxEvent | Self::IoxWaitset | Self::IoxReqres
        )
    }

    /// Whether both sides spin instead of blocking.
    pub fn busy_polls(self) -> bool {
        matches!(self, Self::IoxPoll | Self::IoxReqres)
    }

    /// Why `size` bytes cannot be measured on this transport, if they cannot.
    pub fn not_applicable(self, size: usize) -> Option<String> {
        (self == Self::Udp && size > crate::wire::UDP_MAX_PAYLOAD).then(|| {
            format!(
                "n/a: {size} B exceeds one UDP datagram (max {} B of payload here); not fragmented",
                crate::wire::UDP_MAX_PAYLOAD
            )
        })
    }
}

impl fmt::Display for Transport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// How messages are sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Pacing {
    /// The next message leaves as soon as the reply arrived.
    BackToBack,
    /// One message per period (absolute `clock_nanosleep` ticks), like a control loop.
    Paced {
        /// The period, µs.
        period_us: u64,
    },
}

impl Pacing {
    /// The control-loop pacing: one message per millisecond.
    pub const MS: Self = Self::Paced { period_us: 1000 };

    /// Short name (`b2b`, `1000us`).
    pub fn name(self) -> String {
        match self {
            Self::BackToBack => "b2b".into(),
            Self::Paced { period_us } => format!("{period_us}us"),
        }
    }
}

/// Where the two (or three) processes run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Placement {
    /// No pinning: the scheduler decides (and may move the processes).
    Unpinned,
    /// All processes pinned to the same CPU.
    SameCore,
    /// Each process pinned to a different CPU (the chain puts the third back on the first).
    CrossCore,
}

impl Placement {
    /// Short name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Unpinned => "unpinned",
            Self::SameCore => "same-core",
            Self::CrossCore => "cross-core",
        }
    }

    /// The CPU of process `index` (0 = the benchmark process), `None` if unpinned.
    /// Uses the last CPUs of the machine (CPU 0 takes most interrupts).
    pub fn cpu(self, index: usize) -> Option<usize> {
        let n = crate::cpu::count();
        match self {
            Self::Unpinned => None,
            Self::SameCore => Some(n - 1),
            Self::CrossCore if n >= 2 => Some(n - 1 - (index % 2)),
            Self::CrossCore => Some(0),
        }
    }
}

/// What is being measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scenario {
    /// Two-process ping-pong over a transport.
    PingPong(Transport),
    /// Plant → observer → controller → plant, three processes, iceoryx2 with event wake-ups,
    /// the real `amsim-ipc` payload types.
    Chain,
}

impl Scenario {
    /// Short name (the transport's, or `chain`).
    pub fn name(self) -> &'static str {
        match self {
            Self::PingPong(t) => t.name(),
            Self::Chain => "chain",
        }
    }
}

/// One benchmark case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Case {
    /// Transport or chain.
    pub scenario: Scenario,
    /// Message size on the wire, bytes (the chain ignores it and uses its payload types).
    pub size: usize,
    /// Back-to-back or paced.
    pub pacing: Pacing,
    /// CPU placement.
    pub placement: Placement,
    /// Round trips before measuring (not recorded).
    pub warmup: u64,
    /// Round trips measured.
    pub iterations: u64,
}

impl Case {
    /// A one-line label: `iox-poll 256B b2b unpinned`.
    pub fn label(&self) -> String {
        format!(
            "{} {} {} {}",
            self.scenario.name(),
            crate::report::size_label(self.size),
            self.pacing.name(),
            self.placement.name()
        )
    }

    /// Check the case is measurable; `Err` says why not.
    pub fn validate(&self) -> crate::Result<()> {
        if let Scenario::PingPong(t) = self.scenario {
            if self.size < crate::wire::MIN_SIZE || self.size > crate::wire::MAX_SIZE {
                return Err(crate::BenchError::Spec(format!(
                    "payload {} B outside {}..={} B",
                    self.size,
                    crate::wire::MIN_SIZE,
                    crate::wire::MAX_SIZE
                )));
            }
            if let Some(why) = t.not_applicable(self.size) {
                return Err(crate::BenchError::Spec(why));
            }
        }
        if self.iterations == 0 {
            return Err(crate::BenchError::Spec("zero iterations".into()));
        }
        Ok(())
    }
}

/// Everything the echo process needs, passed as one JSON argument.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EchoSpec {
    /// The case.
    pub case: Case,
    /// Role in the chain (`observer` / `controller`), `None` for ping-pong echo.
    pub role: Option<ChainRole>,
    /// CPU to pin to, if any.
    pub cpu: Option<usize>,
    /// iceoryx2 prefix of the run.
    pub prefix: String,
    /// iceoryx2 root directory of the run.
    pub root: std::path::PathBuf,
    /// Socket path (Unix) or `127.0.0.1:port` (UDP) of the benchmark side.
    pub endpoint: String,
}

/// A child process of the chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ChainRole {
    /// Measurement → estimate.
    Observer,
    /// Estimate → command.
    Controller,
}

/// What the echo process reports on stdout (one JSON line) when it is done.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct EchoReport {
    /// Messages answered, including warm-up and handshake.
    pub messages: u64,
    /// CPU time of the echo process over the measured iterations, ns.
    pub cpu_ns: u64,
    /// Measured iterations the CPU time covers.
    pub measured: u64,
    /// The CPU it was pinned to, -1 if not pinned.
    pub cpu: i64,
    /// Sum of the bytes the echo read from the payloads (keeps the touch from being optimized
    /// away; meaningless otherwise).
    pub touched: u64,
}
