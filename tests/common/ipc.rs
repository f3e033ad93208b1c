//! Helpers of the end-to-end tests of `amsim run`: the run's report, its node processes, and
//! signals to them.

use std::path::Path;
use std::process::{Child, Command};
use std::time::{Duration, Instant};

/// `run.json` of the run written into `out`.
pub fn run_json(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap()
}

/// Wait until the run under `out` has logged `rows` rows (its plant log is that long).
pub fn wait_for_rows(out: &Path, child: &mut Child, rows: u64) {
    let bytes = 16 + rows * amsim_controller::sample::NUM_COLUMNS as u64 * 8;
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(120) {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended too early"
        );
        for e in std::fs::read_dir(out).unwrap().flatten() {
            if std::fs::metadata(e.path().join("plant.log")).is_ok_and(|m| m.len() > bytes) {
                return;
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    panic!("the run never got going");
}

/// The pid of the `role` node of the run whose output directory is `out` (its command line
/// names the run's spec under `out`).
pub fn node_pid(role: &str, out: &Path) -> u32 {
    let marker = out.to_string_lossy().into_owned();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(cmd) = std::fs::read(format!("/proc/{pid}/cmdline")) else {
            continue;
        };
        let args: Vec<String> = cmd
            .split(|b| *b == 0)
            .map(|a| String::from_utf8_lossy(a).into_owned())
            .collect();
        if args.len() >= 5 && args[1] == "node" && args[2] == role && args[4].contains(&marker) {
            return pid;
        }
    }
    panic!("no {role} node for {marker}");
}

/// Send `signal` (e.g. `-STOP`) to `pid`.
pub fn kill(signal: &str, pid: u32) {
    let st = Command::new("kill")
        .args([signal, &pid.to_string()])
        .status()
        .unwrap();
    assert!(st.success(), "kill {signal} {pid}");
}
