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

/// The name of a test's own named domain (with this process's pid).
pub fn domain_name(tag: &str) -> String {
    format!("t{tag}{}", std::process::id())
}

/// Start `amsim run --domain NAME -o OUT EXTRA…` (stdout and stderr piped).
pub fn amsim_run_domain(name: &str, out: &Path, extra: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_amsim"))
        .args(["run", "--domain", name, "-o"])
        .arg(out)
        .args(extra)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("amsim run starts")
}

/// Wait for the child's exit: its output and stdout + stderr as text.
pub fn finish(child: Child) -> (std::process::Output, String) {
    let o = child.wait_with_output().unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    (o, text)
}

/// `OUT/domain.json` of a run, once it exists (bounded wait; the run must still be going).
pub fn wait_for_domain_file(out: &Path, child: &mut Child) -> serde_json::Value {
    let path = out.join("domain.json");
    let start = Instant::now();
    loop {
        if let Some(v) = std::fs::read_to_string(&path)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
        {
            return v;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before writing domain.json"
        );
        assert!(start.elapsed() < Duration::from_secs(120), "no domain.json");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Files of the named domain `name` in /dev/shm (only this domain's prefix is looked at).
pub fn shm_files_of(name: &str) -> Vec<std::path::PathBuf> {
    let prefix = format!("amsim-{name}_");
    std::fs::read_dir("/dev/shm")
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
        .map(|e| e.path())
        .collect()
}

/// Nothing of the named domain is left: no /dev/shm file, no root, no owner or info file.
pub fn assert_domain_clean(name: &str) {
    let shm = shm_files_of(name);
    assert!(shm.is_empty(), "left in /dev/shm: {shm:?}");
    let roots = std::env::temp_dir().join("amsim-iceoryx2");
    for f in [
        format!("amsim-{name}"),
        format!("amsim-{name}.owner"),
        format!("amsim-{name}.json"),
    ] {
        assert!(
            !roots.join(&f).exists(),
            "{f} remains in {}",
            roots.display()
        );
    }
}
