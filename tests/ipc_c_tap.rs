//! `examples/c/tap.c`, compiled with `cc` against `ipc/include/amsim_ipc_tap.h` and linked with
//! amsim's C API (`amsim-ipc-capi`, its cdylib built with this test), records real
//! `amsim run --domain NAME` processes:
//!
//! - lockstep with `--wait-for-taps 1`: the tap's file equals amsim's CSV byte for byte;
//! - realtime, 5 s: the tap sees rows, and every row it wrote is one of amsim's (a realtime
//!   tap may miss rows; no equality, no timing asserted).
//!
//! Each test has its own domain and checks that nothing of it is left behind.

mod common;

use common::ipc::{amsim_run_domain, assert_domain_clean, domain_name, finish, run_json};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// A generous watchdog: the machine is shared and loaded.
const LOADED: &str = "10000";

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The newest `libamsim_ipc_capi*.so` next to this test binary (cargo builds the C API's
/// cdylib as a dev-dependency of the `amsim` package).
fn capi_library() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    let mut found: Vec<(std::time::SystemTime, PathBuf)> = [deps, deps.parent().unwrap()]
        .iter()
        .flat_map(|d| std::fs::read_dir(d).into_iter().flatten().flatten())
        .map(|e| e.path())
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy();
            n.starts_with("libamsim_ipc_capi") && n.ends_with(".so")
        })
        .filter_map(|p| Some((std::fs::metadata(&p).ok()?.modified().ok()?, p)))
        .collect();
    found.sort();
    found
        .pop()
        .map(|(_, p)| p)
        .unwrap_or_else(|| panic!("no libamsim_ipc_capi*.so near {}", exe.display()))
}

/// `examples/c/tap.c` built once per test binary.
fn c_tap() -> &'static Path {
    static TAP: OnceLock<PathBuf> = OnceLock::new();
    TAP.get_or_init(|| {
        let lib = capi_library();
        let dir = std::env::temp_dir().join(format!("amsim-ctap-build-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let exe = dir.join("tap");
        let o = Command::new("cc")
            .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-I"])
            .arg(repo().join("ipc/include"))
            .arg(repo().join("examples/c/tap.c"))
            .arg(&lib)
            .arg(format!("-Wl,-rpath,{}", lib.parent().unwrap().display()))
            .arg("-o")
            .arg(&exe)
            .output()
            .expect("running cc");
        assert!(
            o.status.success(),
            "cc examples/c/tap.c: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        common::keep_until_exit(common::Scratch(dir.clone()));
        exe
    })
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

#[test]
fn the_c_tap_reproduces_amsims_csv_byte_for_byte_in_lockstep() {
    let tap = c_tap();
    let name = domain_name("ctap");
    let dir = common::temp_dir("ctap", "lockstep");
    let out = dir.join("out");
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
    let tap_csv = dir.join("tap.csv");
    let t = Command::new(tap).arg(&name).arg(&tap_csv).output().unwrap();
    let (o, text) = finish(run);
    assert!(o.status.success(), "{text}");
    let tap_err = String::from_utf8_lossy(&t.stderr);
    assert!(t.status.success(), "tap.c: {tap_err}");
    assert!(tap_err.contains("10001 rows of 10001"), "{tap_err}");
    let a = std::fs::read(out.join("cngftsm.csv")).unwrap();
    let b = std::fs::read(&tap_csv).unwrap();
    assert_eq!(a.len(), b.len(), "CSV sizes differ");
    assert!(a == b, "the C tap's CSV differs from amsim's");
    let json = run_json(&out);
    assert_eq!(json["taps_at_go"], 1);
    assert_eq!(json["plant"]["telemetry_dropped"], 0);
    assert_domain_clean(&name);
}

#[test]
fn a_realtime_c_tap_sees_rows_and_writes_only_amsims() {
    let tap = c_tap();
    let name = domain_name("ctaprt");
    let dir = common::temp_dir("ctap", "realtime");
    let out = dir.join("out");
    // The calm scenario (no wind): commands held over missed deadlines on a loaded machine
    // are less likely to end the run early. However it ends, the tap is what is tested.
    let mut args = vec![
        "--mode",
        "realtime",
        "--wait-for-taps",
        "1",
        "--watchdog-ms",
        LOADED,
        "--set",
        "simulation.duration=5",
    ];
    let calm: Vec<String> = ["x", "y", "z", "phi", "theta", "psi"]
        .iter()
        .map(|ch| format!("disturbance.{ch}=[]"))
        .collect();
    for c in &calm {
        args.extend(["--set", c.as_str()]);
    }
    let run = amsim_run_domain(&name, &out, &args);
    let tap_csv = dir.join("tap.csv");
    let t = Command::new(tap).arg(&name).arg(&tap_csv).output().unwrap();
    let (o, text) = finish(run);
    // Under heavy load a realtime run may still end early (a diverged law, exit 3, or a
    // command outside the envelope, exit 1); whatever it logged, the tap's rows are among them.
    assert!(matches!(o.status.code(), Some(0 | 1 | 3)), "{text}");
    assert!(out.join("cngftsm.csv").is_file(), "{text}");
    // 0: no row missed; 2: some missed (the loop never waits for a realtime tap).
    assert!(matches!(t.status.code(), Some(0 | 2)), "{t:?}");
    let amsim: std::collections::HashSet<String> =
        rows(&out.join("cngftsm.csv")).into_iter().collect();
    let tapped = rows(&tap_csv);
    assert!(!tapped.is_empty(), "the realtime tap saw no row");
    for r in &tapped {
        assert!(amsim.contains(r), "a tapped row is not in amsim's CSV: {r}");
    }
    assert_domain_clean(&name);
}
