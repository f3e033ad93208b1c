//! What one benchmark case measures: transport, payload size, pacing, CPU placement and
//! iteration counts; and the specification handed to the echo process.

use crate::error::{BenchError, Result};
use crate::wire::{MAX_SIZE, MIN_SIZE, UDP_MAX_PAYLOAD};
use serde::{Deserialize, Serialize};
use std::fmt;

/// `64B`, `4KiB`, `1MiB`.
pub fn size_label(size: usize) -> String {
    if size >= 1 << 20 && size % (1 << 20) == 0 {
        format!("{}MiB", size >> 20)
    } else if size >= 1 << 10 && size % (1 << 10) == 0 {
        format!("{}KiB", size >> 10)
    } else {
        format!("{size}B")
    }
}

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
        (self == Self::Udp && size > UDP_MAX_PAYLOAD).then(|| {
            format!(
                "{size} B exceeds one UDP datagram (max {UDP_MAX_PAYLOAD} B of payload here); not fragmented"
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
        let n = amsim_ipc::sched::online_cpus();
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

/// Most round trips of one case, measured or warm-up (the full plan's largest is 50 000).
pub const MAX_ITERATIONS: u64 = 10_000_000;

/// Longest pacing period of a paced case, µs (1 s).
pub const MAX_PERIOD_US: u64 = 1_000_000;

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
            size_label(self.size),
            self.pacing.name(),
            self.placement.name()
        )
    }

    /// Why the case's transport cannot carry it, if it cannot (not an error: the case is
    /// reported as not applicable).
    pub fn not_applicable(&self) -> Option<String> {
        match self.scenario {
            Scenario::PingPong(t) => t.not_applicable(self.size),
            Scenario::Chain => None,
        }
    }

    /// Check the case is well-formed; [`BenchError::Spec`] says why not.
    pub fn validate(&self) -> Result<()> {
        if let Scenario::PingPong(_) = self.scenario {
            if self.size < MIN_SIZE || self.size > MAX_SIZE {
                return Err(BenchError::Spec(format!(
                    "payload {} B outside {MIN_SIZE}..={MAX_SIZE} B",
                    self.size
                )));
            }
        }
        if self.iterations == 0 {
            return Err(BenchError::Spec("zero iterations".into()));
        }
        for (what, n) in [("iterations", self.iterations), ("warmup", self.warmup)] {
            if n > MAX_ITERATIONS {
                return Err(BenchError::Spec(format!(
                    "{what} {n} is above the limit of {MAX_ITERATIONS} (MAX_ITERATIONS, \
                     docs/bench.md)"
                )));
            }
        }
        if let Pacing::Paced { period_us } = self.pacing {
            if !(1..=MAX_PERIOD_US).contains(&period_us) {
                return Err(BenchError::Spec(format!(
                    "pacing period {period_us} us outside 1..={MAX_PERIOD_US} us (docs/bench.md)"
                )));
            }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn case(scenario: Scenario, size: usize, iterations: u64) -> Case {
        Case {
            scenario,
            size,
            pacing: Pacing::BackToBack,
            placement: Placement::Unpinned,
            warmup: 0,
            iterations,
        }
    }

    #[test]
    fn not_applicable_is_apart_from_invalid() {
        let big_udp = case(Scenario::PingPong(Transport::Udp), UDP_MAX_PAYLOAD + 1, 10);
        let reason = big_udp.not_applicable().expect("too big for one datagram");
        assert!(
            reason.contains("UDP") && !reason.starts_with("n/a"),
            "{reason}"
        );
        assert!(
            big_udp.validate().is_ok(),
            "well-formed, just not applicable"
        );
        let udp = case(Scenario::PingPong(Transport::Udp), UDP_MAX_PAYLOAD, 10);
        assert_eq!(udp.not_applicable(), None);
        let stream = case(Scenario::PingPong(Transport::UdsStream), 1 << 20, 10);
        assert_eq!(stream.not_applicable(), None);
        let none = case(Scenario::Chain, 280, 0);
        assert!(matches!(none.validate(), Err(BenchError::Spec(_))));
        // Before the limit, u64::MAX iterations were accepted (warmup + iterations overflowed).
        let endless = case(Scenario::Chain, 280, u64::MAX);
        let Err(BenchError::Spec(why)) = endless.validate() else {
            panic!("u64::MAX iterations accepted")
        };
        assert!(
            why.contains("iterations") && why.contains("10000000"),
            "{why}"
        );
        let mut slow = case(Scenario::Chain, 280, 10);
        slow.pacing = Pacing::Paced {
            period_us: u64::MAX,
        };
        assert!(matches!(slow.validate(), Err(BenchError::Spec(_))));
        assert_eq!(size_label(256), "256B");
        assert_eq!(size_label(4 << 10), "4KiB");
        assert_eq!(size_label(1 << 20), "1MiB");
    }
}
