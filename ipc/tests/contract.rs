//! The published contract equals the Rust types: `ipc/include/amsim_ipc.h` (compiled with
//! `cc` into a program that prints every size, alignment and field offset) and
//! `python/amsim_ipc.py` (loaded by the pinned venv's Python, which prints the same from its
//! ctypes structures) agree with `ipc/src/payload.rs` field for field, and so do the type
//! names, the constants, the iceoryx2 version (Cargo.lock) and the Python CSV number format
//! (Rust's `{}`). Reordering a field on either side fails this test.

use amsim_controller::sample::{COLUMNS, NUM_COLUMNS};
use amsim_ipc::orchestrator::domain_file::ICEORYX2_VERSION;
use amsim_ipc::payload::*;
use amsim_ipc::services;
use iceoryx2::prelude::ZeroCopySend;
use std::collections::BTreeMap;
use std::mem::{align_of, offset_of, size_of};
use std::path::{Path, PathBuf};
use std::process::Command;

/// One payload type: Rust name, C typedef, Python class, iceoryx2 type name, size, alignment
/// and its fields with their offsets.
struct Layout {
    c: &'static str,
    py: &'static str,
    type_name: &'static str,
    size: usize,
    align: usize,
    fields: Vec<(&'static str, usize)>,
}

macro_rules! layout {
    ($t:ty, $c:literal, $py:literal, [$($f:ident),* $(,)?]) => {
        Layout {
            c: $c,
            py: $py,
            // SAFETY: type_name only returns a constant.
            type_name: unsafe { <$t as ZeroCopySend>::type_name() },
            size: size_of::<$t>(),
            align: align_of::<$t>(),
            fields: vec![$((stringify!($f), offset_of!($t, $f))),*],
        }
    };
}

fn rust_layouts() -> Vec<Layout> {
    vec![
        layout!(WireCommand, "amsim_wire_command", "WireCommand", [u, virt]),
        layout!(
            MeasurementMsg,
            "amsim_measurement_msg",
            "MeasurementMsg",
            [layout, _pad, k, t, state, force, applied, sent_ns]
        ),
        layout!(
            EstimateMsg,
            "amsim_estimate_msg",
            "EstimateMsg",
            [
                layout,
                _pad,
                k,
                t,
                d_m,
                l,
                meas_sent_ns,
                obs_recv_ns,
                sent_ns
            ]
        ),
        layout!(
            CommandMsg,
            "amsim_command_msg",
            "CommandMsg",
            [
                layout,
                _pad0,
                k,
                t,
                command,
                d_m,
                l,
                ref_pos,
                ref_psi_force_rate,
                force_mode,
                law_diverged,
                _pad,
                desired_angles,
                s,
                chain_ns,
                ctl_recv_ns,
                sent_ns
            ]
        ),
        layout!(
            ControlMsg,
            "amsim_control_msg",
            "ControlMsg",
            [layout, phase, t0_ns]
        ),
        layout!(
            StatusMsg,
            "amsim_status_msg",
            "StatusMsg",
            [
                layout,
                phase,
                done,
                pid,
                cpu,
                fifo,
                stalls,
                stall_longest_ns,
                stall_longest_end_ns
            ]
        ),
        layout!(
            TelemetryMsg,
            "amsim_telemetry_msg",
            "TelemetryMsg",
            [layout, columns, k, row]
        ),
        layout!(
            ProgressMsg,
            "amsim_progress_msg",
            "ProgressMsg",
            [
                layout,
                _pad,
                done,
                deadline_misses,
                late_commands,
                latency_count,
                latency_p50_ns,
                latency_p99_ns,
                latency_p999_ns,
                latency_max_ns,
                updated_ns
            ]
        ),
    ]
}

/// What the Rust side says, as the lines the C and Python probes print:
/// `<type> size <n>`, `<type> align <n>`, `<type>.<field> <offset>`, `<type> name <type name>`
/// (C and Python report under the Rust type's iceoryx2 name, so the three are comparable).
fn expected() -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    for l in rust_layouts() {
        m.insert(format!("{} size", l.type_name), l.size.to_string());
        m.insert(format!("{} align", l.type_name), l.align.to_string());
        for (f, off) in &l.fields {
            m.insert(format!("{}.{f}", l.type_name), off.to_string());
        }
    }
    for (k, v) in constants() {
        m.insert(k, v);
    }
    m
}

/// The protocol constants both sides publish.
fn constants() -> Vec<(String, String)> {
    let mut v = vec![
        ("LAYOUT_VERSION".into(), LAYOUT_VERSION.to_string()),
        ("NUM_COLUMNS".into(), NUM_COLUMNS.to_string()),
        ("ICEORYX2_VERSION".into(), ICEORYX2_VERSION.to_string()),
        ("MEASUREMENT".into(), services::MEASUREMENT.into()),
        ("ESTIMATE".into(), services::ESTIMATE.into()),
        ("COMMAND".into(), services::COMMAND.into()),
        ("CONTROL".into(), services::CONTROL_BOARD.into()),
        ("TELEMETRY".into(), services::TELEMETRY.into()),
        ("PROGRESS".into(), services::PROGRESS_BOARD.into()),
        ("EVENT_DATA".into(), services::DATA.as_value().to_string()),
        (
            "EVENT_CONTROL".into(),
            services::CONTROL.as_value().to_string(),
        ),
        ("BLACKBOARD_KEY".into(), services::KEY.to_string()),
        (
            "PHASE_STARTING".into(),
            (Phase::Starting as u32).to_string(),
        ),
        ("PHASE_READY".into(), (Phase::Ready as u32).to_string()),
        ("PHASE_RUNNING".into(), (Phase::Running as u32).to_string()),
        (
            "PHASE_STOPPING".into(),
            (Phase::Stopping as u32).to_string(),
        ),
        ("PHASE_DONE".into(), (Phase::Done as u32).to_string()),
        ("PHASE_FAILED".into(), (Phase::Failed as u32).to_string()),
    ];
    for r in amsim_ipc::Role::ALL {
        v.push((
            format!("STATUS_{}", r.name().to_uppercase()),
            services::status_name(r),
        ));
    }
    v
}

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .canonicalize()
        .unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("amsim-contract-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn parse(text: &str) -> BTreeMap<String, String> {
    text.lines()
        .filter_map(|l| l.split_once('\t'))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

fn assert_same(got: &BTreeMap<String, String>, what: &str) {
    let want = expected();
    let mut diffs = Vec::new();
    for (k, v) in &want {
        match got.get(k) {
            Some(g) if g == v => {}
            Some(g) => diffs.push(format!("{k}: {what} says {g}, Rust says {v}")),
            None => diffs.push(format!("{k}: missing in {what}")),
        }
    }
    for k in got.keys().filter(|k| !want.contains_key(*k)) {
        diffs.push(format!("{k}: in {what}, not in Rust"));
    }
    assert!(
        diffs.is_empty(),
        "{what} disagrees with ipc/src/payload.rs:\n{}",
        diffs.join("\n")
    );
}

/// A C program that prints the header's layout in the `expected()` form.
fn c_probe() -> String {
    let mut src = String::from(
        "#include <stdio.h>\n#include <stddef.h>\n#include <stdalign.h>\n#include \"amsim_ipc.h\"\n\
         int main(void) {\n",
    );
    for l in rust_layouts() {
        let name = l.type_name;
        let macro_name = match l.c {
            "amsim_wire_command" => "AMSIM_TYPE_WIRE_COMMAND",
            "amsim_measurement_msg" => "AMSIM_TYPE_MEASUREMENT",
            "amsim_estimate_msg" => "AMSIM_TYPE_ESTIMATE",
            "amsim_command_msg" => "AMSIM_TYPE_COMMAND",
            "amsim_control_msg" => "AMSIM_TYPE_CONTROL",
            "amsim_status_msg" => "AMSIM_TYPE_STATUS",
            "amsim_progress_msg" => "AMSIM_TYPE_PROGRESS",
            _ => "AMSIM_TYPE_TELEMETRY",
        };
        // Report under the header's own type-name macro: a wrong name shows as a missing key.
        src.push_str(&format!(
            "  printf(\"%s size\\t%zu\\n\", {macro_name}, sizeof({c}));\n  printf(\"%s align\\t%zu\\n\", {macro_name}, alignof({c}));\n",
            c = l.c
        ));
        for (f, _) in &l.fields {
            src.push_str(&format!(
                "  printf(\"%s.{f}\\t%zu\\n\", {macro_name}, offsetof({c}, {f}));\n",
                c = l.c
            ));
        }
        let _ = name;
    }
    for (k, c) in [
        ("LAYOUT_VERSION", "%u\", AMSIM_LAYOUT_VERSION"),
        ("NUM_COLUMNS", "%d\", AMSIM_NUM_COLUMNS"),
        ("ICEORYX2_VERSION", "%s\", AMSIM_ICEORYX2_VERSION"),
        ("MEASUREMENT", "%s\", AMSIM_SERVICE_MEASUREMENT"),
        ("ESTIMATE", "%s\", AMSIM_SERVICE_ESTIMATE"),
        ("COMMAND", "%s\", AMSIM_SERVICE_COMMAND"),
        ("CONTROL", "%s\", AMSIM_SERVICE_CONTROL"),
        ("TELEMETRY", "%s\", AMSIM_SERVICE_TELEMETRY"),
        ("PROGRESS", "%s\", AMSIM_SERVICE_PROGRESS"),
        ("EVENT_DATA", "%u\", AMSIM_EVENT_DATA"),
        ("EVENT_CONTROL", "%u\", AMSIM_EVENT_CONTROL"),
        ("BLACKBOARD_KEY", "%u\", AMSIM_BLACKBOARD_KEY"),
        ("PHASE_STARTING", "%u\", AMSIM_PHASE_STARTING"),
        ("PHASE_READY", "%u\", AMSIM_PHASE_READY"),
        ("PHASE_RUNNING", "%u\", AMSIM_PHASE_RUNNING"),
        ("PHASE_STOPPING", "%u\", AMSIM_PHASE_STOPPING"),
        ("PHASE_DONE", "%u\", AMSIM_PHASE_DONE"),
        ("PHASE_FAILED", "%u\", AMSIM_PHASE_FAILED"),
        ("STATUS_PLANT", "%s\", AMSIM_SERVICE_STATUS_PLANT"),
        ("STATUS_OBSERVER", "%s\", AMSIM_SERVICE_STATUS_OBSERVER"),
        ("STATUS_CONTROLLER", "%s\", AMSIM_SERVICE_STATUS_CONTROLLER"),
    ] {
        src.push_str(&format!("  printf(\"{k}\\t{c});\n  printf(\"\\n\");\n"));
    }
    src.push_str("  return 0;\n}\n");
    src
}

#[test]
fn the_c_header_matches_the_rust_payloads() {
    let dir = scratch("c");
    let src = dir.join("probe.c");
    std::fs::write(&src, c_probe()).unwrap();
    let exe = dir.join("probe");
    let include = repo_root().join("ipc/include");
    for (compiler, std) in [("cc", "-std=c11"), ("c++", "-std=c++17")] {
        let mut cmd = Command::new(compiler);
        if compiler == "c++" {
            // The header is usable from C++ too (alignof is a keyword there).
            cmd.arg("-x").arg("c++");
        }
        let o = cmd
            .arg(std)
            .arg("-Wall")
            .arg("-Werror")
            .arg("-I")
            .arg(&include)
            .arg(&src)
            .arg("-o")
            .arg(&exe)
            .output()
            .unwrap_or_else(|e| panic!("running {compiler}: {e}"));
        assert!(
            o.status.success(),
            "{compiler} failed:\n{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let out = Command::new(&exe).output().unwrap();
        assert!(out.status.success());
        assert_same(&parse(&String::from_utf8_lossy(&out.stdout)), "amsim_ipc.h");
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// The pinned venv's Python (created by scripts/python-env.sh if missing).
fn python() -> PathBuf {
    let py = repo_root().join(".venv/bin/python");
    if !py.is_file() {
        let status = Command::new("bash")
            .arg(repo_root().join("scripts/python-env.sh"))
            .status()
            .expect("running scripts/python-env.sh");
        assert!(status.success(), "scripts/python-env.sh failed");
    }
    py
}

const PY_PROBE: &str = r#"
import ctypes, sys
sys.path.insert(0, sys.argv[1])
import amsim_ipc as a
classes = [getattr(a, n) for n in sys.argv[2].split(",")]
for c in classes:
    n = c.type_name()
    print(f"{n} size\t{ctypes.sizeof(c)}")
    print(f"{n} align\t{ctypes.alignment(c)}")
    for f in c._fields_:
        print(f"{n}.{f[0]}\t{getattr(c, f[0]).offset}")
for k in ["LAYOUT_VERSION", "NUM_COLUMNS", "ICEORYX2_VERSION", "MEASUREMENT", "ESTIMATE", "COMMAND",
          "CONTROL", "TELEMETRY", "PROGRESS", "EVENT_DATA", "EVENT_CONTROL", "BLACKBOARD_KEY", "PHASE_STARTING",
          "PHASE_READY", "PHASE_RUNNING", "PHASE_STOPPING", "PHASE_DONE", "PHASE_FAILED"]:
    print(f"{k}\t{getattr(a, k)}")
for r in a.ROLES:
    print(f"STATUS_{r.upper()}\t{a.status(r)}")
"#;

#[test]
fn the_python_module_matches_the_rust_payloads() {
    let o = Command::new(python())
        .arg("-c")
        .arg(PY_PROBE)
        .arg(repo_root().join("python"))
        .arg(
            rust_layouts()
                .iter()
                .map(|l| l.py)
                .collect::<Vec<_>>()
                .join(","),
        )
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_same(
        &parse(&String::from_utf8_lossy(&o.stdout)),
        "python/amsim_ipc.py",
    );
}

#[test]
fn the_python_csv_format_is_amsims_and_so_are_its_columns() {
    let values = [
        0.0,
        -0.0,
        1.0,
        -1.5,
        0.1,
        1e-7,
        2.5e-5,
        1e16,
        1e22,
        1.2345678901234567e23,
        9.8,
        1.0 / 3.0,
        -2.0 / 3.0 * 1e-9,
        5e-324,
        f64::MAX,
        f64::MIN_POSITIVE,
        123456.789,
        -(1245589922904105.0 + 0.25), // a tie: std's Display "…105.3", zmij and repr "…105.2"
        0.125,
        2.5,
        1e-310,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    let reprs: Vec<String> = values.iter().map(|v| format!("{v:e}")).collect();
    let script = format!(
        "import sys\nsys.path.insert(0, sys.argv[1])\nimport amsim_ipc as a\n\
         vals = [float(s) for s in {reprs:?}]\n\
         print(a.csv_header())\nprint('\\n'.join(a.format_number(v) for v in vals))\n"
    );
    let o = Command::new(python())
        .arg("-c")
        .arg(script)
        .arg(repo_root().join("python"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(COLUMNS.join(",").as_str()));
    // amsim's CSV spelling (src/csv.rs): zmij's shortest round trip, a trailing `.0` dropped.
    let mut buf = zmij::Buffer::new();
    for (v, got) in values.iter().zip(lines) {
        let s = buf.format(*v);
        let want = s.strip_suffix(".0").unwrap_or(s);
        assert_eq!(got, want, "{v:e}");
    }
}

#[test]
fn the_iceoryx2_version_is_the_one_in_cargo_lock() {
    let lock = std::fs::read_to_string(repo_root().join("Cargo.lock")).unwrap();
    let want = format!("name = \"iceoryx2\"\nversion = \"{ICEORYX2_VERSION}\"");
    assert!(
        lock.contains(&want),
        "Cargo.lock does not pin iceoryx2 {ICEORYX2_VERSION}"
    );
    let pins = std::fs::read_to_string(repo_root().join("scripts/python-env.sh")).unwrap();
    assert!(
        pins.contains(&format!("\"iceoryx2=={ICEORYX2_VERSION}\"")),
        "scripts/python-env.sh does not pin the iceoryx2 wheel {ICEORYX2_VERSION}"
    );
}
