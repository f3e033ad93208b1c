//! End to end: `amsim bench ipc --quick` runs every transport and the chain, and each produced
//! a plausible result (percentiles positive and ordered, iteration counts as planned, CSV and
//! plots written, no shared memory left behind). No timing thresholds: speed is reported,
//! never asserted.

use amsim_ipcbench::plan;
use amsim_ipcbench::spec::{Scenario, Transport};
use std::collections::BTreeSet;
use std::process::Command;

/// The shared-memory files of the iceoryx2 domains that process `pid` created (every domain
/// of amsim is named `amsim<pid>x…`, see `amsim_ipc::Domain::unique`): only this test's own
/// run, never another amsim run on the machine.
fn shm_files_of(pid: u32) -> BTreeSet<String> {
    let stem = format!("amsim{pid}x");
    std::fs::read_dir("/dev/shm")
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&stem))
        .collect()
}

#[test]
fn quick_benchmark_measures_every_transport_plausibly() {
    let out = std::env::temp_dir().join(format!("amsim-bench-ipc-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let child = Command::new(env!("CARGO_BIN_EXE_amsim"))
        .args(["bench", "ipc", "--quick", "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("amsim runs");
    let bench_pid = child.id();
    let run = child.wait_with_output().expect("amsim runs");
    let stdout = String::from_utf8_lossy(&run.stdout);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        run.status.success(),
        "amsim bench ipc failed\n{stdout}\n{stderr}"
    );
    assert!(stdout.contains("one-hop latency"), "{stdout}");

    let csv = std::fs::read_to_string(out.join("runs.csv")).expect("runs.csv written");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("column {name}"))
    };
    let planned = plan::cases(true, &[]);
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    assert_eq!(rows.len(), planned.len(), "one row per planned case");

    let mut ok_scenarios = BTreeSet::new();
    for (row, case) in rows.iter().zip(&planned) {
        assert_eq!(row[col("scenario")], case.scenario.name());
        assert_eq!(row[col("size_bytes")], case.size.to_string());
        let status = row[col("status")].as_str();
        let udp_too_big = case.scenario == Scenario::PingPong(Transport::Udp)
            && Transport::Udp.not_applicable(case.size).is_some();
        if udp_too_big {
            assert_eq!(status, "n/a", "{row:?}");
            assert!(row[col("reason")].contains("UDP"), "{row:?}");
            continue;
        }
        assert_eq!(status, "ok", "{} failed: {row:?}", case.label());
        assert_eq!(row[col("iterations")], case.iterations.to_string());
        let v = |name: &str| -> u64 {
            row[col(name)]
                .parse()
                .unwrap_or_else(|_| panic!("{name} in {row:?}"))
        };
        let ladder = [
            "rtt_min_ns",
            "rtt_p50_ns",
            "rtt_p90_ns",
            "rtt_p99_ns",
            "rtt_p999_ns",
            "rtt_p9999_ns",
            "rtt_max_ns",
        ]
        .map(v);
        assert!(ladder[0] > 0, "{row:?}");
        assert!(
            ladder.windows(2).all(|w| w[0] <= w[1]),
            "percentiles out of order: {row:?}"
        );
        let ow50 = v("oneway_p50_ns");
        assert!(ow50 > 0 && ow50 <= v("oneway_max_ns"), "{row:?}");
        assert!(
            v("oneway_p50_ns") <= v("rtt_max_ns"),
            "one way longer than any round trip: {row:?}"
        );
        let cpu: f64 = row[col("cpu_bench_ns_per_msg")].parse().unwrap();
        assert!(cpu > 0.0, "{row:?}");
        if case.scenario == Scenario::Chain {
            assert!(
                v("hop1_p50_ns") > 0 && v("hop2_p50_ns") > 0 && v("hop3_p50_ns") > 0,
                "{row:?}"
            );
        }
        if let Scenario::PingPong(t) = case.scenario {
            if !t.is_iceoryx() {
                assert!(
                    v("serde_p50_ns") > 0,
                    "sockets time their serialization: {row:?}"
                );
            }
        }
        let load: f64 = row[col("loadavg_1m")].parse().unwrap();
        assert!(load >= 0.0);
        ok_scenarios.insert(case.scenario.name().to_string());
    }
    for t in Transport::ALL {
        assert!(ok_scenarios.contains(t.name()), "{t} produced no result");
    }
    assert!(ok_scenarios.contains("chain"));
    for f in [
        "latency_vs_size.png",
        "cdf_b2b.png",
        "cdf_paced.png",
        "machine.json",
        "table.txt",
    ] {
        let len = std::fs::metadata(out.join(f)).map(|m| m.len()).unwrap_or(0);
        assert!(len > 0, "{f} missing");
    }
    let left = shm_files_of(bench_pid);
    assert!(left.is_empty(), "shared memory left behind: {left:?}");
    let _ = std::fs::remove_dir_all(&out);
}
