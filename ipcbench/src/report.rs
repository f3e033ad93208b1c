//! The stdout table: one row per case, one-hop latency in µs (RTT/2 for ping-pong, loop/3 for
//! the chain), percentiles from the HDR histogram, CPU per message and the machine load.

use crate::result::{CaseResult, Status};
use crate::spec::Scenario;
use crate::stats::Summary;
use std::fmt::Write;

/// Divisor from the measured round trip to one hop: 2 (ping-pong) or 3 (chain).
pub fn hops(s: Scenario) -> f64 {
    match s {
        Scenario::PingPong(_) => 2.0,
        Scenario::Chain => 3.0,
    }
}

fn us(ns: f64) -> String {
    if ns < 10_000.0 {
        format!("{:.2}", ns / 1e3)
    } else if ns < 1e6 {
        format!("{:.1}", ns / 1e3)
    } else {
        format!("{:.0}", ns / 1e3)
    }
}

/// The table of `results`, with `machine` as its first line.
pub fn table(machine: &str, results: &[CaseResult]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "machine: {machine}");
    let _ = writeln!(
        s,
        "one-hop latency, µs = RTT/2 (chain: loop/3); 1-way = payload timestamps; CPU = µs per message (bench + echo); others = CPU share of other processes"
    );
    let _ = writeln!(
        s,
        "{:<40} {:>6} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>7} {:>11} {:>6} {:>5}",
        "case",
        "n",
        "p50",
        "p90",
        "p99",
        "p99.9",
        "p99.99",
        "max",
        "1-way50",
        "serde50",
        "CPU",
        "others",
        "load"
    );
    for r in results {
        let label = r.case.label();
        match (&r.status, &r.rtt) {
            (Status::Ok, Some(h)) => {
                let sm = Summary::of(h);
                let d = hops(r.case.scenario);
                let ow = r.oneway.as_ref().map_or(0, |h| Summary::of(h).p50());
                let serde = r
                    .serde
                    .as_ref()
                    .map_or("-".to_string(), |h| us(Summary::of(h).p50() as f64));
                let _ = writeln!(
                    s,
                    "{:<40} {:>6} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>7} {:>11} {:>5.0}% {:>5.2}",
                    label,
                    sm.count,
                    us(sm.p[0] as f64 / d),
                    us(sm.p[1] as f64 / d),
                    us(sm.p[2] as f64 / d),
                    us(sm.p[3] as f64 / d),
                    us(sm.p[4] as f64 / d),
                    us(sm.max as f64 / d),
                    us(ow as f64),
                    serde,
                    format!("{}+{}", us(r.cpu_ping_ns), us(r.cpu_echo_ns)),
                    r.load.others_fraction * 100.0,
                    r.load.loadavg_1m
                );
            }
            (Status::NotApplicable { reason }, _) => {
                let _ = writeln!(s, "{label:<40} n/a: {reason}");
            }
            (Status::Failed { reason }, _) => {
                let _ = writeln!(s, "{label:<40} FAILED: {reason}");
            }
            (Status::Ok, None) => {
                let _ = writeln!(s, "{label:<40} FAILED: no histogram");
            }
        }
    }
    s
}
