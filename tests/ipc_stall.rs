//! A stall of the whole machine is not a node failure: every node of a lockstep run is
//! stopped (SIGSTOP) for longer than the watchdog, then continued (SIGCONT). The run goes on
//! to the end, bit-identical to `amsim simulate`, and `run.json` reports a machine stall at
//! least as long as the nodes were stopped. Before, the first node to wake declared its
//! (healthy) upstream dead: "stopped answering". Also: the watchdog may be lengthened.
//!
//! No timing is asserted beyond what the test itself guarantees: every node is stopped for
//! the whole of a sleep of [`STOPPED`], so each saw a stall at least that long (minus one
//! wait chunk of 10 ms); a loaded machine can only make the stall longer.

mod common;

use common::ipc::{kill, node_pid, run_json, wait_for_rows};
use std::process::{Command, Stdio};
use std::time::Duration;

/// How long every node is kept stopped (the lockstep watchdog is 1 s).
const STOPPED: Duration = Duration::from_millis(2500);

#[test]
fn a_stall_of_every_node_is_reported_as_a_machine_stall_and_the_run_goes_on() {
    let dir = common::temp_dir("ipc-stall", "all");
    let (sim, out) = (dir.join("sim"), dir.join("run"));
    let o = common::amsim(
        &dir,
        &["simulate", "-c", "cnsm", "-o", sim.to_str().unwrap()],
    );
    common::ok(&o, "simulate");
    let mut child = Command::new(env!("CARGO_BIN_EXE_amsim"))
        .args(["run", "-c", "cnsm", "-o", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::fs::create_dir_all(&out).unwrap();
    wait_for_rows(&out, &mut child, 2_000);
    let pids = ["plant", "observer", "controller"].map(|r| node_pid(r, &out));
    for &p in &pids {
        kill("-STOP", p);
    }
    std::thread::sleep(STOPPED);
    for &p in &pids {
        kill("-CONT", p);
    }
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(!stderr.contains("stopped answering"), "{stderr}");
    assert!(stderr.contains("machine stall"), "{stderr}");
    let json = run_json(&out);
    assert!(json["failure"].is_null(), "{json}");
    let stall = json["machine_stall"]["seconds"]
        .as_f64()
        .unwrap_or_else(|| panic!("no machine stall in run.json: {json}"));
    let floor = STOPPED.as_secs_f64() - 0.05;
    assert!(stall >= floor, "machine stall {stall} s < {floor} s");
    for node in json["nodes"].as_array().unwrap() {
        assert!(node["stalls"].as_u64().unwrap() >= 1, "{node}");
        assert!(
            node["longest_stall_ms"].as_f64().unwrap() >= floor * 1e3,
            "{node}"
        );
    }
    // Nothing of the loop changed: the CSV is the in-process run's, byte for byte.
    let a = std::fs::read(sim.join("cnsm.csv")).unwrap();
    let b = std::fs::read(out.join("cnsm.csv")).unwrap();
    assert!(a == b, "the CSV differs from amsim simulate's");
}

#[test]
fn the_realtime_watchdog_can_be_lengthened() {
    let dir = common::temp_dir("ipc-stall", "watchdog");
    let out = dir.join("run");
    let o = common::amsim(
        &dir,
        &[
            "run",
            "--mode",
            "realtime",
            "--watchdog-ms",
            "5000",
            "--set",
            "simulation.duration=0.2",
            "-o",
            out.to_str().unwrap(),
        ],
    );
    common::ok(&o, "a realtime run with a 5 s watchdog");
    assert_eq!(run_json(&out)["timing"]["watchdog_ns"], 5_000_000_000u64);
    let o = common::amsim(&dir, &["run", "--watchdog-ms", "3600001"]);
    assert_eq!(o.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("at most 3600000 ms"), "{stderr}");
}
