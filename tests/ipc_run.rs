//! End-to-end tests of `amsim run` (the multi-process loop over iceoryx2): lockstep CSVs equal
//! `amsim simulate`'s byte for byte for every controller; SIGINT shuts the run down cleanly;
//! a SIGKILLed node makes the run fail naming it; bad options are rejected. Every test checks
//! that no shared-memory file of the run remains.

mod common;

use amsim_controller::{simulate, ControllerKind, Scenario};
use common::ipc::{kill, node_pid, wait_for_rows};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn amsim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_amsim"))
}

fn output(args: &[&str]) -> Output {
    amsim().args(args).output().expect("amsim runs")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("amsim-ipc-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run_json(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap()
}

/// Assert nothing of the run whose report is `json` is left in /dev/shm or its root.
fn assert_no_leftovers(json: &serde_json::Value) {
    let prefix = json["domain_prefix"].as_str().unwrap();
    assert!(prefix.starts_with("amsim"), "{prefix}");
    let shm: Vec<_> = std::fs::read_dir("/dev/shm")
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(prefix))
        .collect();
    assert!(shm.is_empty(), "left in /dev/shm: {shm:?}");
    let root = std::env::temp_dir()
        .join("amsim-iceoryx2")
        .join(prefix.trim_end_matches('_'));
    assert!(!root.exists(), "{} remains", root.display());
    assert_eq!(json["files_left"], 0);
}

#[test]
fn lockstep_csv_equals_simulate_csv_byte_for_byte_for_every_controller() {
    let dir = temp_dir("identity");
    let sim = dir.join("sim");
    // `compare` is `simulate` for all five controllers at once (the same code path).
    let o = output(&["compare", "-o", sim.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for kind in ControllerKind::ALL {
        let out = dir.join(kind.name());
        let o = output(&["run", "-c", kind.name(), "-o", out.to_str().unwrap()]);
        assert!(
            o.status.success(),
            "{kind}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let file = format!("{}.csv", kind.name());
        let a = std::fs::read(sim.join(&file)).unwrap();
        let b = std::fs::read(out.join(&file)).unwrap();
        assert_eq!(a.len(), b.len(), "{kind}: CSV sizes differ");
        assert!(a == b, "{kind}: CSVs differ");
        let json = run_json(&out);
        assert_eq!(json["mode"], "lockstep");
        assert_eq!(json["plant"]["rows_logged"], 50_001);
        assert_no_leftovers(&json);
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn lockstep_wall_run_with_measured_force_feedback_equals_simulate_byte_for_byte() {
    // The board sensor's F_meas travels plant → controller in the measurement message.
    let dir = temp_dir("wall");
    let args = [
        "--scenario",
        "wall",
        "--set",
        "options.force_feedback=measured",
        "--set",
        "simulation.duration=20",
    ];
    let sim = dir.join("sim");
    let mut a = vec!["simulate", "-c", "cngftsm", "-o", sim.to_str().unwrap()];
    a.extend(args);
    let o = output(&a);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let run = dir.join("run");
    let mut a = vec!["run", "-c", "cngftsm", "-o", run.to_str().unwrap()];
    a.extend(args);
    let o = output(&a);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let x = std::fs::read(sim.join("cngftsm.csv")).unwrap();
    let y = std::fs::read(run.join("cngftsm.csv")).unwrap();
    assert!(x == y, "CSVs differ");
    let rows = amsim::csv::read_file(&run.join("cngftsm.csv")).unwrap();
    assert!(rows.iter().any(|r| r.F_meas > 4.0));
    assert_no_leftovers(&run_json(&run));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn sigint_to_the_orchestrator_stops_every_node_and_keeps_a_valid_partial_csv() {
    let out = temp_dir("sigint");
    let mut child = amsim()
        .args(["run", "-o", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_rows(&out, &mut child, 300);
    kill("-INT", child.id());
    let o = child.wait_with_output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let rows = amsim::csv::read_file(&out.join("cngftsm.csv")).unwrap();
    assert!(rows.len() >= 300 && rows.len() < 50_001, "{}", rows.len());
    let want = simulate(&Scenario::paper(), ControllerKind::Cngftsm).rows;
    for (i, (a, b)) in rows.iter().zip(&want).enumerate() {
        assert!(
            a.values()
                .iter()
                .zip(b.values().iter())
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "row {i}"
        );
    }
    let json = run_json(&out);
    assert_eq!(json["interrupted"], true);
    for n in json["nodes"].as_array().unwrap() {
        assert_eq!(n["exit"], "exited normally", "{n}");
    }
    assert_no_leftovers(&json);
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn a_sigkilled_node_fails_the_run_with_its_name_and_a_valid_partial_csv() {
    let out = temp_dir("sigkill");
    let mut child = amsim()
        .args(["run", "-c", "cnsm", "-o", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_rows(&out, &mut child, 300);
    kill("-KILL", node_pid("observer", &out));
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("node `observer`") && stderr.contains("SIGKILL"),
        "{stderr}"
    );
    let rows = amsim::csv::read_file(&out.join("cnsm.csv")).unwrap();
    assert!(rows.len() >= 300 && rows.len() < 50_001, "{}", rows.len());
    let json = run_json(&out);
    assert_eq!(json["failure"]["node"], "observer");
    assert_no_leftovers(&json);
    std::fs::remove_dir_all(out).unwrap();
}

/// SIGKILL `amsim run` (lockstep, 100 s) once it is under way and reap it; returns the
/// scratch directory it left.
fn kill_orchestrator_mid_run(out: &Path) -> PathBuf {
    let mut child = amsim()
        .args(["run", "--set", "simulation.duration=100", "-o"])
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for_rows(out, &mut child, 300);
    kill("-KILL", child.id());
    let st = child.wait().unwrap();
    assert_eq!(
        std::os::unix::process::ExitStatusExt::signal(&st),
        Some(9),
        "{st:?}"
    );
    let left: Vec<PathBuf> = std::fs::read_dir(out)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with(".amsim-run-")
        })
        .collect();
    assert_eq!(left.len(), 1, "{left:?}");
    assert!(!out.join("cngftsm.csv").exists(), "nothing was written");
    left[0].clone()
}

/// The recovered CSV in `out` is a prefix of `full` (the CSV of `amsim simulate`) byte for
/// byte, ends with a whole row and holds more than a few hundred rows; `run.json` says
/// recovered. Returns the number of rows.
fn assert_recovered(out: &Path, scratch: &Path, full: &[u8]) -> u64 {
    assert!(!scratch.exists(), "{} remains", scratch.display());
    let got = std::fs::read(out.join("cngftsm.csv")).unwrap();
    assert!(got.len() < full.len(), "not a partial CSV");
    assert!(got.ends_with(b"\n"));
    assert!(
        full.starts_with(&got),
        "the recovered CSV is not a prefix of simulate's"
    );
    let json = run_json(out);
    assert_eq!(json["recovered"], true, "{json}");
    let rows = json["rows"].as_u64().unwrap();
    assert_eq!(rows, got.iter().filter(|&&b| b == b'\n').count() as u64 - 1);
    assert!(rows >= 300, "{rows}");
    rows
}

#[test]
fn the_log_of_a_sigkilled_orchestrator_is_recovered_into_the_csv_it_would_have_written() {
    let dir = temp_dir("recover");
    let sim = dir.join("sim");
    let o = output(&[
        "simulate",
        "--set",
        "simulation.duration=100",
        "-o",
        sim.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let full = std::fs::read(sim.join("cngftsm.csv")).unwrap();
    std::fs::remove_dir_all(&sim).unwrap();
    let out = dir.join("run");
    std::fs::create_dir_all(&out).unwrap();

    // `amsim run --recover DIR`.
    let scratch = kill_orchestrator_mid_run(&out);
    let o = amsim()
        .arg("run")
        .arg("--recover")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stderr.contains("recovered") && stderr.contains("cngftsm.csv"),
        "{stderr}"
    );
    let rows = assert_recovered(&out, &scratch, &full);
    eprintln!("--recover: {rows} rows");
    std::fs::remove_file(out.join("cngftsm.csv")).unwrap();
    std::fs::remove_file(out.join("run.json")).unwrap();

    // The next plain `amsim run` in the same directory recovers first and does not start.
    let scratch = kill_orchestrator_mid_run(&out);
    let o = amsim().arg("run").arg("-o").arg(&out).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("recovered") && stderr.contains("not started"),
        "{stderr}"
    );
    let rows = assert_recovered(&out, &scratch, &full);
    eprintln!("next run: {rows} rows");

    // Nothing left: the run after that runs.
    let o = amsim()
        .args(["run", "--set", "simulation.duration=0.1", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(run_json(&out)["recovered"], serde_json::Value::Null);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn bad_run_options_are_rejected_with_a_clear_message() {
    let dir = temp_dir("bad");
    let out = dir.to_str().unwrap();
    for (args, needle) in [
        (vec!["run", "--pin", "same:99", "-o", out], "does not exist"),
        (vec!["run", "--pin", "wing=0", "-o", out], "unknown node"),
        (vec!["run", "-c", "lqr", "-o", out], "unknown controller"),
        (
            vec![
                "run",
                "--mode",
                "realtime",
                "--watchdog-ms",
                "3600001",
                "-o",
                out,
            ],
            "at most 3600000 ms",
        ),
        (
            vec!["run", "--deadline-us", "2000", "-o", out],
            "--deadline-us",
        ),
        (
            vec!["run", "--set", "simulation.h=-1", "-o", out],
            "simulation.h",
        ),
    ] {
        let o = output(&args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
    std::fs::remove_dir_all(dir).unwrap();
}
