//! The hub process (`node hub --spec FILE`): the orchestrator's side of the run's iceoryx2
//! services, in a process of its own.
//!
//! The orchestrator never maps the run's shared memory itself. A neighbour that writes into
//! `/dev/shm` can corrupt the run's segments, and iceoryx2 then dereferences garbage (seen:
//! SIGSEGV in a notifier and in the dead-node cleanup, a panic on an out-of-range slice). In
//! the hub process that kills the hub, not the orchestrator, which still has the plant's log
//! and writes the CSV and `run.json` (docs/ipc-protocol.md, "The hub").
//!
//! Protocol on stdin / stdout, one line per request and one per answer:
//!
//! | request     | answer                                                         |
//! |-------------|----------------------------------------------------------------|
//! | (start)     | `ready` once every service exists, or `error <message>`        |
//! | `phase <n>` | `ok` (control blackboard set to phase n, every node rung)      |
//! | `status`    | `status` and 6 numbers per role: layout phase done pid cpu fifo |
//! | `taps`      | `taps <n>`: subscribers attached to `amsim/telemetry`          |
//! | `progress`  | `progress` and the 11 fields of the plant's `amsim/progress`   |
//! | `cleanup`   | `ok` (iceoryx2's dead-node cleanup ran)                        |
//! | end of input| the hub drops its ports and exits 0                            |

use super::hub::Hub;
use crate::error::{IpcError, Result};
use crate::payload::{Phase, ProgressMsg, StatusMsg};
use crate::role::Role;
use crate::spec::RunSpec;
use std::io::{BufRead, Write};
use std::path::Path;

/// The argument after `node` that selects the hub process.
pub const HUB_ARG: &str = "hub";

/// Serve the hub of the run at `spec_path` on stdin / stdout until stdin closes.
pub fn serve(spec_path: &Path) -> Result<()> {
    let mut out = std::io::stdout().lock();
    let hub = RunSpec::read(spec_path)
        .and_then(|spec| Hub::open(&spec.domain, spec.mode == crate::spec::Mode::Lockstep));
    let hub = match hub {
        Ok(h) => h,
        Err(e) => {
            let _ = writeln!(out, "error {}", e.to_string().replace('\n', " "));
            return Err(e);
        }
    };
    let io = |e| IpcError::io("hub: answering the orchestrator", e);
    writeln!(out, "ready").map_err(io)?;
    out.flush().map_err(io)?;
    for line in std::io::stdin().lock().lines() {
        let line = line.map_err(|e| IpcError::io("hub: reading a request", e))?;
        let answer = match line.split_whitespace().collect::<Vec<_>>().as_slice() {
            ["phase", n] => match n.parse::<u32>() {
                Ok(n) => {
                    hub.set_phase(Phase::from_u32(n));
                    "ok".to_string()
                }
                Err(_) => format!("error bad phase `{n}`"),
            },
            ["status"] => format_statuses(&hub.statuses()),
            ["taps"] => format!("taps {}", hub.taps()),
            ["progress"] => format_progress(&hub.progress()),
            ["cleanup"] => {
                hub.cleanup_dead_nodes();
                "ok".to_string()
            }
            _ => format!("error unknown request `{line}`"),
        };
        writeln!(out, "{answer}").map_err(io)?;
        out.flush().map_err(io)?;
    }
    drop(hub);
    Ok(())
}

/// Run the hub as a process's main function: its exit status (0 when the orchestrator closed
/// the pipe, 1 on a failure, printed to stderr).
pub fn main_exit_code(spec_path: &Path) -> u8 {
    match serve(spec_path) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: hub: {e}");
            1
        }
    }
}

/// The `status` answer for the boards of [`Role::ALL`].
pub fn format_statuses(s: &[StatusMsg; 3]) -> String {
    let mut line = String::from("status");
    for m in s {
        line.push_str(&format!(
            " {} {} {} {} {} {} {} {} {}",
            m.layout,
            m.phase,
            m.done,
            m.pid,
            m.cpu,
            m.fifo,
            m.stalls,
            m.stall_longest_ns,
            m.stall_longest_end_ns
        ));
    }
    line
}

/// The `progress` answer.
pub fn format_progress(p: &ProgressMsg) -> String {
    format!(
        "progress {} {} {} {} {} {} {} {} {} {} {}",
        p.layout,
        p._pad,
        p.done,
        p.deadline_misses,
        p.late_commands,
        p.latency_count,
        p.latency_p50_ns,
        p.latency_p99_ns,
        p.latency_p999_ns,
        p.latency_max_ns,
        p.updated_ns
    )
}

/// Parse a `progress` answer.
pub fn parse_progress(line: &str) -> Option<ProgressMsg> {
    let words: Vec<&str> = line.split_whitespace().collect();
    let (&first, n) = words.split_first()?;
    if first != "progress" || n.len() != 11 {
        return None;
    }
    Some(ProgressMsg {
        layout: n[0].parse().ok()?,
        _pad: n[1].parse().ok()?,
        done: n[2].parse().ok()?,
        deadline_misses: n[3].parse().ok()?,
        late_commands: n[4].parse().ok()?,
        latency_count: n[5].parse().ok()?,
        latency_p50_ns: n[6].parse().ok()?,
        latency_p99_ns: n[7].parse().ok()?,
        latency_p999_ns: n[8].parse().ok()?,
        latency_max_ns: n[9].parse().ok()?,
        updated_ns: n[10].parse().ok()?,
    })
}

/// Parse a `status` answer.
pub fn parse_statuses(line: &str) -> Option<[StatusMsg; 3]> {
    let words: Vec<&str> = line.split_whitespace().collect();
    let (&first, nums) = words.split_first()?;
    const FIELDS: usize = 9;
    if first != "status" || nums.len() != FIELDS * Role::ALL.len() {
        return None;
    }
    let mut out = [StatusMsg::default(); 3];
    for (m, n) in out.iter_mut().zip(nums.chunks_exact(FIELDS)) {
        *m = StatusMsg {
            layout: n[0].parse().ok()?,
            phase: n[1].parse().ok()?,
            done: n[2].parse().ok()?,
            pid: n[3].parse().ok()?,
            cpu: n[4].parse().ok()?,
            fifo: n[5].parse().ok()?,
            stalls: n[6].parse().ok()?,
            stall_longest_ns: n[7].parse().ok()?,
            stall_longest_end_ns: n[8].parse().ok()?,
        };
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_lines_round_trip_and_bad_ones_are_refused() {
        let s: [StatusMsg; 3] = std::array::from_fn(|i| StatusMsg {
            layout: 1,
            phase: i as u32 + 1,
            done: 1000 + i as u64,
            pid: 42 + i as u64,
            cpu: i as i32 - 1,
            fifo: 10 * i as i32,
            stalls: i as u64,
            stall_longest_ns: 30_000_000 * i as u64,
            stall_longest_end_ns: 1 << 40,
        });
        assert_eq!(parse_statuses(&format_statuses(&s)), Some(s));
        assert_eq!(parse_statuses("status 1 2 3"), None);
        let p = ProgressMsg {
            layout: 1,
            done: 1234,
            deadline_misses: 5,
            late_commands: 2,
            latency_count: 1229,
            latency_p50_ns: 40_000,
            latency_p99_ns: 90_000,
            latency_p999_ns: 120_000,
            latency_max_ns: 500_000,
            updated_ns: u64::MAX,
            ..ProgressMsg::default()
        };
        assert_eq!(parse_progress(&format_progress(&p)), Some(p));
        assert_eq!(parse_progress("progress 1 2"), None);
        assert_eq!(parse_progress(&format_statuses(&s)), None);
        assert_eq!(parse_statuses("ok"), None);
        assert_eq!(
            parse_statuses("status 1 1 2 3 4 x 1 1 2 3 4 5 1 1 2 3 4 5"),
            None
        );
        let mut bad = format_statuses(&s);
        bad.replace_range(7..8, "x");
        assert_eq!(parse_statuses(&bad), None);
    }
}
