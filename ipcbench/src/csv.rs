//! `runs.csv`: one row per case with every percentile in ns (full round trip / loop, and
//! one way), CPU per message, placement obtained, and the load of the machine during the case.

use crate::error::{BenchError, Result};
use crate::result::{CaseResult, Status};
use crate::spec::Scenario;
use crate::stats::Summary;
use std::fmt::Write as _;
use std::path::Path;

/// Column names of `runs.csv`.
pub const COLUMNS: &[&str] = &[
    "scenario",
    "transport_kind",
    "size_bytes",
    "pacing",
    "placement",
    "warmup",
    "iterations",
    "status",
    "reason",
    "rtt_min_ns",
    "rtt_p50_ns",
    "rtt_p90_ns",
    "rtt_p99_ns",
    "rtt_p999_ns",
    "rtt_p9999_ns",
    "rtt_max_ns",
    "rtt_mean_ns",
    "oneway_p50_ns",
    "oneway_p99_ns",
    "oneway_p9999_ns",
    "oneway_max_ns",
    "serde_p50_ns",
    "serde_p99_ns",
    "hop1_p50_ns",
    "hop2_p50_ns",
    "hop3_p50_ns",
    "cpu_bench_ns_per_msg",
    "cpu_echo_ns_per_msg",
    "cpus",
    "others_cpu_fraction",
    "steal_fraction",
    "loadavg_1m",
    "elapsed_s",
];

fn field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The CSV text of `results`.
pub fn to_csv(results: &[CaseResult]) -> String {
    let mut s = COLUMNS.join(",");
    s.push('\n');
    for r in results {
        let c = &r.case;
        let (status, reason) = (r.status.name(), r.status.reason());
        let kind = match c.scenario {
            Scenario::PingPong(t) if t.is_iceoryx() => "iceoryx2",
            Scenario::PingPong(_) => "socket",
            Scenario::Chain => "iceoryx2-chain",
        };
        let _ = write!(
            s,
            "{},{},{},{},{},{},{},{},{}",
            c.scenario.name(),
            kind,
            c.size,
            c.pacing.name(),
            c.placement.name(),
            c.warmup,
            c.iterations,
            status,
            field(reason)
        );
        let opt = |h: &Option<hdrhistogram::Histogram<u64>>| h.as_ref().map(Summary::of);
        match opt(&r.rtt) {
            Some(m) => {
                let _ = write!(
                    s,
                    ",{},{},{},{},{},{},{},{:.1}",
                    m.min, m.p[0], m.p[1], m.p[2], m.p[3], m.p[4], m.max, m.mean
                );
            }
            None => s.push_str(",,,,,,,,"),
        }
        match opt(&r.oneway) {
            Some(m) => {
                let _ = write!(s, ",{},{},{},{}", m.p[0], m.p[2], m.p[4], m.max);
            }
            None => s.push_str(",,,,"),
        }
        match opt(&r.serde) {
            Some(m) => {
                let _ = write!(s, ",{},{}", m.p[0], m.p[2]);
            }
            None => s.push_str(",,"),
        }
        match &r.hops {
            Some(h) => {
                let _ = write!(s, ",{},{},{}", h[0].p50(), h[1].p50(), h[2].p50());
            }
            None => s.push_str(",,,"),
        }
        let ok = r.status == Status::Ok;
        let cpus: Vec<String> = r.cpus.iter().map(|c| c.to_string()).collect();
        let _ = writeln!(
            s,
            ",{},{},{},{:.4},{:.4},{:.2},{:.2}",
            if ok {
                format!("{:.0}", r.cpu_ping_ns)
            } else {
                String::new()
            },
            if ok {
                format!("{:.0}", r.cpu_echo_ns)
            } else {
                String::new()
            },
            cpus.join(" "),
            r.load.others_fraction,
            r.load.steal_fraction,
            r.load.loadavg_1m,
            r.elapsed_s
        );
    }
    s
}

/// Write `runs.csv` of `results` to `path`.
pub fn write(path: &Path, results: &[CaseResult]) -> Result<()> {
    std::fs::write(path, to_csv(results)).map_err(|source| BenchError::Write {
        path: path.to_path_buf(),
        source,
    })
}
