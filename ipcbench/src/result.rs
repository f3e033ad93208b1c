//! What one case produced: how it ended ([`Status`]) and its measurements ([`CaseResult`]).
//! A leaf of the crate: the runner fills it in; the table, the CSV (and the root crate's
//! plots) read it.

use crate::spec::Case;
use crate::stats::Summary;
use amsim_ipc::load::Load;
use hdrhistogram::Histogram;

/// How a case ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Status {
    /// Measured.
    Ok,
    /// Not measurable on this transport (e.g. UDP above one datagram); nothing was run.
    NotApplicable {
        /// Why, for people.
        reason: String,
    },
    /// Failed.
    Failed {
        /// Why, for people.
        reason: String,
    },
}

impl Status {
    /// Short name: `ok`, `n/a`, `failed` (the `status` column of `runs.csv`).
    pub fn name(&self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::NotApplicable { .. } => "n/a",
            Self::Failed { .. } => "failed",
        }
    }

    /// Why the case was not measured (empty when it was).
    pub fn reason(&self) -> &str {
        match self {
            Self::Ok => "",
            Self::NotApplicable { reason } | Self::Failed { reason } => reason,
        }
    }
}

/// The outcome of one case.
#[derive(Debug)]
pub struct CaseResult {
    /// The case.
    pub case: Case,
    /// How it ended.
    pub status: Status,
    /// Round-trip (ping-pong) or loop (chain) latency, ns.
    pub rtt: Option<Histogram<u64>>,
    /// One-way latency by payload timestamps (chain: first hop), ns.
    pub oneway: Option<Histogram<u64>>,
    /// Benchmark-side (de)serialization per round trip, ns (sockets only).
    pub serde: Option<Histogram<u64>>,
    /// Chain only: per-hop one-way latency summaries.
    pub hops: Option<[Summary; 3]>,
    /// CPU time of the benchmark process per measured message, ns.
    pub cpu_ping_ns: f64,
    /// CPU time of the echo process(es) per measured message, ns.
    pub cpu_echo_ns: f64,
    /// The CPUs the processes ran on at the end (benchmark side first; -1 = unpinned).
    pub cpus: Vec<i64>,
    /// Machine load over the case (others' CPU share, load average).
    pub load: Load,
    /// Wall time of the whole case including setup, s.
    pub elapsed_s: f64,
}

impl CaseResult {
    /// A case that produced no measurement.
    pub fn unmeasured(case: Case, status: Status) -> Self {
        Self {
            case,
            status,
            rtt: None,
            oneway: None,
            serde: None,
            hops: None,
            cpu_ping_ns: 0.0,
            cpu_echo_ns: 0.0,
            cpus: Vec::new(),
            load: Load::default(),
            elapsed_s: 0.0,
        }
    }

    /// The round-trip summary of a measured case (`None` unless [`Status::Ok`]).
    pub fn measured(&self) -> Option<Summary> {
        (self.status == Status::Ok)
            .then(|| self.rtt.as_ref().map(Summary::of))
            .flatten()
    }
}
