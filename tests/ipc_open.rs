//! The IPC plant as an open service, against real `amsim run` processes and the Python
//! examples (pinned venv with the `iceoryx2==0.10.0` wheel, scripts/python-env.sh):
//!
//! - `examples/python/controller.py` plays the controller (`--external controller`) and holds
//!   the paper set-point, in lockstep and (5 s) realtime;
//! - `examples/python/tap.py` with `--wait-for-taps 1` in lockstep writes amsim's CSV byte for
//!   byte; in realtime every row it wrote is one of amsim's;
//! - an external process that is killed, never joins, joins with another layout version, or
//!   sends a stale sample index ends the run with a message naming it; a second run on a live
//!   domain is refused naming the first.
//!
//! Every test has its own domain name (with this process's pid) and checks that nothing of it
//! is left in /dev/shm or under `$TMPDIR/amsim-iceoryx2`. Lockstep for equality; realtime
//! only with generous bounds and no timing asserts.

mod common;

use common::ipc::{amsim_run_domain, assert_domain_clean, domain_name, finish, run_json};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The pinned venv's Python (created by scripts/python-env.sh if missing).
fn python() -> PathBuf {
    let py = repo().join(".venv/bin/python");
    if !py.is_file() {
        let st = Command::new("bash")
            .arg(repo().join("scripts/python-env.sh"))
            .status()
            .expect("running scripts/python-env.sh");
        assert!(st.success(), "scripts/python-env.sh failed");
    }
    py
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("amsim-open-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn example(script: &str, args: &[&str]) -> Command {
    let mut c = Command::new(python());
    c.arg(repo().join("examples/python").join(script))
        .args(args);
    c
}

/// Rows of a CSV (header dropped).
fn rows(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(str::to_string)
        .collect()
}

/// Column `name` of every row of the CSV at `path`.
fn column(path: &Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let i = head.iter().position(|h| *h == name).unwrap();
    lines
        .map(|l| l.split(',').nth(i).unwrap().parse().unwrap())
        .collect()
}

/// Largest distance (per axis) from the set-point (0, 1, 1) for t in [from, to).
fn worst_error(csv: &Path, from: f64, to: f64) -> f64 {
    let (t, x, y, z) = (
        column(csv, "t"),
        column(csv, "x"),
        column(csv, "y"),
        column(csv, "z"),
    );
    let mut worst = 0.0f64;
    for i in 0..t.len() {
        if t[i] >= from && t[i] < to {
            worst = worst
                .max(x[i].abs())
                .max((y[i] - 1.0).abs())
                .max((z[i] - 1.0).abs());
        }
    }
    worst
}

/// The watchdog of runs with a Python process in the loop: a shared machine under heavy load
/// stalls an unpinned Python process for over a second now and then (seen: 1.9 s).
const LOADED: &str = "10000";

/// The bounds the Python PD controller holds the paper set-point within (stated in
/// examples/python/controller.py): 5 cm from t = 3 s on, 35 cm in the 1.5 s after the wind's
/// jump at t = 20 s.
const HOLD_BOUND_M: f64 = 0.05;
/// See [`HOLD_BOUND_M`].
const JUMP_BOUND_M: f64 = 0.35;

#[test]
fn a_python_controller_flies_the_paper_scenario_in_lockstep() {
    let name = domain_name("ctl");
    let out = temp_dir("ctl");
    let run = amsim_run_domain(
        &name,
        &out,
        &["--external", "controller", "--watchdog-ms", LOADED],
    );
    let py = example("controller.py", &["--domain", &name])
        .output()
        .unwrap();
    let (o, text) = finish(run);
    assert!(
        py.status.success(),
        "controller.py: {}",
        String::from_utf8_lossy(&py.stderr)
    );
    assert!(o.status.success(), "{text}");
    assert!(
        text.contains(&format!("domain {name} (prefix amsim-{name}_")),
        "{text}"
    );
    let csv = out.join("cngftsm.csv");
    assert_eq!(rows(&csv).len(), 50_001);
    for (from, to, bound) in [
        (3.0, 20.0, HOLD_BOUND_M),
        (20.0, 21.5, JUMP_BOUND_M),
        (21.5, 51.0, HOLD_BOUND_M),
    ] {
        let worst = worst_error(&csv, from, to);
        assert!(
            worst < bound,
            "set-point error {worst} m in [{from}, {to}) s"
        );
    }
    let json = run_json(&out);
    assert_eq!(json["external"], "controller");
    assert_eq!(json["domain_name"], name.as_str());
    assert!(json["failure"].is_null(), "{}", json["failure"]);
    let ext = json["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|n| n["node"] == "controller")
        .unwrap();
    assert_eq!(ext["external"], true);
    assert_eq!(ext["samples_done"], 50_001);
    let dom: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("domain.json")).unwrap()).unwrap();
    assert_eq!(dom["prefix"], format!("amsim-{name}_"));
    assert_eq!(dom["layout_version"], 1);
    assert_eq!(dom["services"]["command"], "amsim/command");
    assert_domain_clean(&name);
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn a_python_controller_completes_a_5_s_realtime_run() {
    let name = domain_name("rt");
    let out = temp_dir("rt");
    // The calm scenario (no wind): held commands after a late Python answer cannot make it
    // run away; a generous watchdog for a loaded machine. No timing is asserted.
    let mut args = vec![
        "--external",
        "controller",
        "--mode",
        "realtime",
        "--watchdog-ms",
        LOADED,
        "--set",
        "simulation.duration=5",
    ];
    for ch in ["x", "y", "z", "phi", "theta", "psi"] {
        args.push("--set");
        args.push(Box::leak(format!("disturbance.{ch}=[]").into_boxed_str()));
    }
    let run = amsim_run_domain(&name, &out, &args);
    let py = example("controller.py", &["--domain", &name])
        .output()
        .unwrap();
    let (o, text) = finish(run);
    assert!(
        py.status.success(),
        "controller.py: {}",
        String::from_utf8_lossy(&py.stderr)
    );
    assert!(o.status.success(), "{text}");
    assert!(text.contains("deadline misses:"), "{text}");
    let json = run_json(&out);
    assert_eq!(json["mode"], "realtime");
    assert_eq!(json["plant"]["rows_logged"], 5_001);
    assert!(json["plant"]["deadline_misses"].is_u64());
    assert_eq!(rows(&out.join("cngftsm.csv")).len(), 5_001);
    assert_domain_clean(&name);
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn the_python_tap_reproduces_amsims_csv_byte_for_byte_in_lockstep() {
    let name = domain_name("tap");
    let out = temp_dir("tap");
    let run = amsim_run_domain(
        &name,
        &out,
        &[
            "--wait-for-taps",
            "1",
            "--watchdog-ms",
            LOADED,
            "--set",
            "simulation.duration=10",
        ],
    );
    let tap_csv = out.join("tap.csv");
    let tap = example("tap.py", &["--domain", &name, tap_csv.to_str().unwrap()])
        .output()
        .unwrap();
    let (o, text) = finish(run);
    assert!(o.status.success(), "{text}");
    assert!(
        tap.status.success(),
        "tap.py: {}",
        String::from_utf8_lossy(&tap.stderr)
    );
    let a = std::fs::read(out.join("cngftsm.csv")).unwrap();
    let b = std::fs::read(&tap_csv).unwrap();
    assert_eq!(a.len(), b.len(), "CSV sizes differ");
    assert!(a == b, "the tap's CSV differs from amsim's");
    let json = run_json(&out);
    assert_eq!(json["taps_at_go"], 1);
    assert_eq!(json["plant"]["telemetry_dropped"], 0);
    assert_domain_clean(&name);
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn a_realtime_tap_writes_only_amsims_rows() {
    let name = domain_name("rtap");
    let out = temp_dir("rtap");
    let run = amsim_run_domain(
        &name,
        &out,
        &[
            "--mode",
            "realtime",
            "--wait-for-taps",
            "1",
            "--watchdog-ms",
            LOADED,
            "--set",
            "simulation.duration=5",
        ],
    );
    let tap_csv = out.join("tap.csv");
    let tap = example("tap.py", &["--domain", &name, tap_csv.to_str().unwrap()])
        .output()
        .unwrap();
    let (o, text) = finish(run);
    // The run may diverge under heavy load (held commands in the paper's first second);
    // whatever it logged, the tap's rows are among them.
    assert!(matches!(o.status.code(), Some(0 | 3)), "{text}");
    // 0: every row seen; 2: some rows missed (a tap never slows a realtime loop).
    assert!(matches!(tap.status.code(), Some(0 | 2)), "{tap:?}");
    let amsim: std::collections::HashSet<String> =
        rows(&out.join("cngftsm.csv")).into_iter().collect();
    let tapped = rows(&tap_csv);
    assert!(!tapped.is_empty());
    for r in &tapped {
        assert!(amsim.contains(r), "a tapped row is not in amsim's CSV: {r}");
    }
    assert_domain_clean(&name);
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn killing_the_external_controller_is_reported_naming_it_and_keeps_the_rows() {
    let name = domain_name("kill");
    let out = temp_dir("kill");
    let mut run = amsim_run_domain(
        &name,
        &out,
        &["--external", "controller", "--watchdog-ms", LOADED],
    );
    let mut py = example("controller.py", &["--domain", &name])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    common::ipc::wait_for_rows(&out, &mut run, 300);
    py.kill().unwrap(); // SIGKILL
    let pid = py.id();
    py.wait().unwrap();
    let (o, text) = finish(run);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(
        text.contains(&format!("node `controller` (pid {pid}) (external) died")),
        "{text}"
    );
    let json = run_json(&out);
    assert_eq!(json["failure"]["node"], "controller");
    let n = rows(&out.join("cngftsm.csv")).len();
    assert!((300..50_001).contains(&n), "{n} rows");
    assert_eq!(json["rows"], n as u64);
    assert_domain_clean(&name);
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn a_stale_sample_index_is_rejected_by_the_plant_and_blamed_on_the_controller() {
    let name = domain_name("stale");
    let out = temp_dir("stale");
    let run = amsim_run_domain(&name, &out, &["--external", "controller"]);
    let _ = example(
        "controller.py",
        &["--domain", &name, "--stale-index", "100"],
    )
    .output()
    .unwrap();
    let (o, text) = finish(run);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(
        text.contains("a command for sample 99 while sample 100 is under way"),
        "{text}"
    );
    let json = run_json(&out);
    assert_eq!(json["failure"]["node"], "controller");
    assert!(json["failure"]["cause"]
        .as_str()
        .unwrap()
        .contains("plant rejected"));
    assert_eq!(rows(&out.join("cngftsm.csv")).len(), 100);
    assert_domain_clean(&name);
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn an_external_controller_that_never_joins_times_out_with_a_clear_message() {
    let name = domain_name("never");
    let out = temp_dir("never");
    let run = amsim_run_domain(
        &name,
        &out,
        &["--external", "controller", "--join-timeout-s", "1"],
    );
    let (o, text) = finish(run);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(
        text.contains("external controller: no process joined within 1 s"),
        "{text}"
    );
    assert_domain_clean(&name);
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn an_external_process_with_another_layout_version_is_refused() {
    let name = domain_name("layout");
    let out = temp_dir("layout");
    let run = amsim_run_domain(&name, &out, &["--external", "controller"]);
    let script = format!(
        "import sys, time\nsys.path.insert(0, {:?})\nimport amsim_ipc as a\n\
         s = a.Session(domain={name:?})\ns.join('controller')\ns._current.layout = 99\n\
         s.ready()\ntime.sleep(20)\n",
        repo().join("python").to_str().unwrap()
    );
    let mut py = Command::new(python())
        .arg("-c")
        .arg(script)
        .spawn()
        .unwrap();
    let (o, text) = finish(run);
    let _ = py.kill();
    py.wait().unwrap();
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(
        text.contains("external controller: joined (pid") && text.contains("layout version 99"),
        "{text}"
    );
    assert_domain_clean(&name);
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn a_second_run_on_a_live_domain_is_refused_naming_the_first() {
    let name = domain_name("twice");
    let out = temp_dir("twice");
    let first = amsim_run_domain(
        &name,
        &out.join("a"),
        &["--external", "controller", "--join-timeout-s", "120"],
    );
    let start = Instant::now();
    while !out.join("a/domain.json").exists() {
        assert!(start.elapsed() < Duration::from_secs(60), "no domain.json");
        std::thread::sleep(Duration::from_millis(10));
    }
    let second = amsim_run_domain(&name, &out.join("b"), &[]);
    let (o, text) = finish(second);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(
        text.contains(&format!(
            "domain `{name}` is in use by amsim run pid {}",
            first.id()
        )),
        "{text}"
    );
    let st = Command::new("kill")
        .args(["-INT", &first.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let (o, text) = finish(first);
    assert_eq!(o.status.code(), Some(130), "{text}");
    assert_domain_clean(&name);
    std::fs::remove_dir_all(out).unwrap();
}
