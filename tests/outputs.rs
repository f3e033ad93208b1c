//! The outputs of `amsim simulate` as a user gets them: the streamed CSV of a whole 50 s run
//! parses back to the loop's bits in every column; `--csv-every` and `--no-csv`; a run whose
//! CSV would not fit is refused before it starts; a disk that fills up (a file-size limit,
//! `ulimit -f`) leaves no partial file and names what was not written; a second process is
//! refused an `--out` that a live one holds, with its pid (simulate, run, sweep; sweep merge in tests/sweep.rs);
//! the temporaries of a writer killed with SIGKILL are removed by the next run in that `--out`.

mod common;

use amsim_controller::{simulate, ControllerKind, Scenario};
use common::amsim;
use std::path::Path;
use std::process::Command;

fn temp_dir(name: &str) -> common::Scratch {
    common::temp_dir("outputs", name)
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn every_column_of_a_50_s_run_parses_back_to_the_loops_bits() {
    let dir = temp_dir("roundtrip");
    let out = amsim(&dir, &["simulate", "-c", "cngftsm", "--out", "o"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let rows = amsim::csv::read_file(&dir.join("o/cngftsm.csv")).unwrap();
    let want = simulate(&Scenario::paper(), ControllerKind::Cngftsm).rows;
    assert_eq!(rows.len(), 50_001);
    assert_eq!(rows.len(), want.len());
    for (a, b) in rows.iter().zip(&want) {
        for (i, (x, y)) in a.values().iter().zip(b.values().iter()).enumerate() {
            assert_eq!(
                x.to_bits(),
                y.to_bits(),
                "t = {}, column {}",
                b.t,
                amsim_controller::COLUMNS[i]
            );
        }
    }
    // Nothing but the outputs: no temporary, no lock left.
    let files = names(&dir.join("o"));
    assert!(
        files.iter().all(|f| !f.starts_with('.')),
        "left behind: {files:?}"
    );
    drop(dir);
}

#[test]
fn csv_every_writes_every_nth_row_and_no_csv_none() {
    let dir = temp_dir("every");
    let args = |o: &'static str, extra: &'static [&'static str]| {
        let mut v = vec!["simulate", "--set", "simulation.duration=2", "--out", o];
        v.extend_from_slice(extra);
        v
    };
    let out = amsim(&dir, &args("a", &["--csv-every", "10"]));
    assert!(out.status.success(), "{}", stderr(&out));
    let rows = amsim::csv::read_file(&dir.join("a/cngftsm.csv")).unwrap();
    let mut sc = Scenario::paper();
    sc.simulation.duration = 2.0;
    let all = simulate(&sc, ControllerKind::Cngftsm).rows;
    let want: Vec<_> = all.iter().step_by(10).collect();
    assert_eq!(rows.len(), want.len());
    assert!(rows
        .iter()
        .zip(want)
        .all(|(a, b)| a.values().map(f64::to_bits) == b.values().map(f64::to_bits)));
    let out = amsim(&dir, &args("b", &["--no-csv"]));
    assert!(out.status.success(), "{}", stderr(&out));
    let files = names(&dir.join("b"));
    assert!(files.iter().all(|f| !f.ends_with(".csv")), "{files:?}");
    assert!(files.contains(&"metrics.json".to_string()), "{files:?}");
    assert!(files.contains(&"positions.png".to_string()), "{files:?}");
    // Metrics come from every row either way.
    let a = std::fs::read_to_string(dir.join("a/metrics.json")).unwrap();
    let b = std::fs::read_to_string(dir.join("b/metrics.json")).unwrap();
    assert_eq!(a, b);
    let out = amsim(&dir, &args("c", &["--csv-every", "0"]));
    assert!(!out.status.success());
    drop(dir);
}

#[test]
fn a_run_whose_csv_would_not_fit_is_refused_before_it_starts() {
    let dir = temp_dir("space");
    let free = amsim::atomic::free_bytes(&dir).unwrap();
    // Rows enough for about twice the free space, at a coarse step; within the sample-count
    // limit (so that the free space, not the limit, refuses it): one CSV, or five (`compare`)
    // on a disk with much free space.
    let limit = amsim_controller::limits::MAX_INTERVALS;
    let per_row = 45 * amsim::study::ESTIMATED_CELL_BYTES;
    let (command, rows) = match (2 * free / per_row).max(1_000_000) {
        n if n <= limit => ("simulate", n),
        _ => ("compare", (2 * free / (5 * per_row)).max(1_000_000)),
    };
    assert!(rows <= limit, "{free} bytes free: too much for this test");
    let h = 1.0;
    let duration = format!("simulation.duration={}", rows as f64 * h);
    let out = amsim(
        &dir,
        &[
            command,
            "--set",
            &format!("simulation.h={h}"),
            "--set",
            &duration,
            "--out",
            "o",
        ],
    );
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let e = stderr(&out);
    assert!(e.contains("--no-csv") && e.contains("--csv-every"), "{e}");
    assert!(e.contains("MB free"), "{e}");
    assert!(
        names(&dir.join("o")).is_empty(),
        "{:?}",
        names(&dir.join("o"))
    );
    drop(dir);
}

#[test]
fn a_full_disk_leaves_no_partial_file_and_says_what_was_not_written() {
    let dir = temp_dir("full");
    std::fs::create_dir_all(dir.join("o")).unwrap();
    // A file-size limit of 2 MB (ulimit -f counts 1024-byte blocks): every write beyond it
    // fails with EFBIG, as on a full disk. The 50 s CSV is ≈ 40 MB, the plots fit.
    let exe = env!("CARGO_BIN_EXE_amsim");
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -f 2048 && exec '{exe}' simulate --out o"))
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let e = stderr(&out);
    assert!(e.contains("cngftsm.csv was not written"), "{e}");
    let files = names(&dir.join("o"));
    assert!(!files.contains(&"cngftsm.csv".to_string()), "{files:?}");
    assert!(files.iter().all(|f| !f.starts_with('.')), "left: {files:?}");
    // What fitted was written whole.
    assert!(files.contains(&"metrics.json".to_string()), "{files:?}");
    serde_json::from_str::<serde_json::Value>(
        &std::fs::read_to_string(dir.join("o/metrics.json")).unwrap(),
    )
    .unwrap();
    drop(dir);
}

#[test]
fn an_out_held_by_a_live_run_is_refused_with_its_pid() {
    let dir = temp_dir("lock");
    std::fs::create_dir_all(dir.join("o")).unwrap();
    let mut holder = Command::new("sleep").arg("60").spawn().unwrap();
    std::fs::write(dir.join("o/.amsim.lock"), format!("{}\n", holder.id())).unwrap();
    for args in [
        &["simulate", "--set", "simulation.duration=1", "--out", "o"][..],
        &["run", "--set", "simulation.duration=1", "--out", "o"][..],
        &["sweep", "-n", "1", "--out", "o"][..],
    ] {
        let out = amsim(&dir, args);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {}", stderr(&out));
        let e = stderr(&out);
        assert!(
            e.contains(&format!("pid {}", holder.id())) && e.contains("in use"),
            "{args:?}: {e}"
        );
    }
    assert_eq!(names(&dir.join("o")), [".amsim.lock"]);
    holder.kill().unwrap();
    holder.wait().unwrap();
    // The holder is gone: its lock is stale and the run takes the directory.
    let out = amsim(
        &dir,
        &["simulate", "--set", "simulation.duration=1", "--out", "o"],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(!dir.join("o/.amsim.lock").exists());
    drop(dir);
}

#[test]
fn the_temporaries_of_a_killed_writer_are_removed_by_the_next_run() {
    let dir = temp_dir("killed");
    let o = dir.join("o");
    // A long run: its CSV temporary appears at once and grows for minutes.
    let mut writer = Command::new(env!("CARGO_BIN_EXE_amsim"))
        .current_dir(&dir)
        .args([
            "simulate",
            "--set",
            "simulation.duration=3000",
            "--out",
            "o",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let tag = format!(".tmp-{}", writer.id());
    let temporaries = |o: &Path| -> Vec<String> {
        std::fs::read_dir(o)
            .map(|d| {
                d.flatten()
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .filter(|n| n.contains(&tag))
                    .collect()
            })
            .unwrap_or_default()
    };
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    while temporaries(&o).is_empty() {
        assert!(
            std::time::Instant::now() < deadline,
            "no temporary appeared in {}",
            o.display()
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    writer.kill().unwrap();
    writer.wait().unwrap();
    let left = temporaries(&o);
    assert!(
        !left.is_empty() && o.join(".amsim.lock").exists(),
        "{:?}",
        names(&o)
    );
    let out = amsim(
        &dir,
        &["simulate", "--set", "simulation.duration=1", "--out", "o"],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(temporaries(&o).is_empty(), "{:?}", names(&o));
    let e = stderr(&out);
    assert!(
        e.contains("left by a killed amsim process") && left.iter().all(|n| e.contains(n.as_str())),
        "{e}"
    );
    assert!(
        names(&o).iter().all(|n| !n.starts_with('.')),
        "{:?}",
        names(&o)
    );
    drop(dir);
}
