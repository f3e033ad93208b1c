//! The whole `amsim simulate` and `amsim compare`, end to end and taken apart, beside the
//! in-process loop alone; and the CSV number formatters side by side.
//!
//! Run with `cargo bench --bench whole_command` (`-- --quick`: fewer repetitions). Every case
//! runs interleaved with the others (a, b, c, …, a, b, c, …) so that all see the same machine
//! load, and the fastest and median of the repetitions are printed with the load average before
//! and after. docs/performance.md quotes it.
//!
//! - `loop alone`: the CNGFTSM paper run, 50 001 logged steps, rows discarded.
//! - `loop + metrics + decimation`: the same with the streaming metrics and plot decimation
//!   (what the loop thread of `amsim simulate` does besides handing rows to the CSV writer).
//! - `csv format (std | ryu | zmij)`: formatting the 50 001 × 45 numbers of that run into
//!   memory with `std`'s `Display`, `ryu` and `zmij` (the CSV writer's); each is checked to
//!   parse back to the same bits.
//! - `plots`: drawing and encoding the PNGs of one run from its decimated rows.
//! - `simulate in-process (--no-csv)` / `simulate in-process` / `compare in-process`:
//!   `amsim::study::run`, with its own split (loops, CSV tail, reports, plots).
//! - `amsim simulate` / `amsim compare`: the release binary as a user runs it (process start,
//!   scenario, everything written into a temporary `--out`).
//! - `numpy loop (python process)`: issue 12's baseline, `python/baseline/paper_loop.py` (the
//!   same run as a plain Python + NumPy scalar loop with its metrics, no files written) in the
//!   `.venv` Python, skipped with a printed reason when that is missing; the ratios to
//!   `amsim simulate` and to the loop alone are printed after the table.

use amsim::plot_decimate::decimate;
use amsim::scenario_source;
use amsim::study::{self, CsvRows, Options};
use amsim_controller::metrics_stream::MetricsStream;
use amsim_controller::sample::NUM_COLUMNS;
use amsim_controller::{ClosedLoop, ControllerKind, Sample, Scenario};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "?".into())
}

fn rows_of_paper_run() -> Vec<Sample> {
    let mut cl = ClosedLoop::new(&Scenario::paper(), ControllerKind::Cngftsm);
    let mut rows = Vec::with_capacity(cl.rows() as usize);
    while let Some((r, o)) = cl.step_logged() {
        rows.push(r);
        o.expect("no divergence");
    }
    rows
}

fn format_std(rows: &[Sample], out: &mut Vec<u8>) {
    use std::io::Write;
    for r in rows {
        for (i, v) in r.values().iter().enumerate() {
            if i > 0 {
                out.push(b',');
            }
            let _ = write!(out, "{v}");
        }
        out.push(b'\n');
    }
}

fn format_ryu(rows: &[Sample], out: &mut Vec<u8>) {
    let mut b = ryu::Buffer::new();
    for r in rows {
        for (i, v) in r.values().iter().enumerate() {
            if i > 0 {
                out.push(b',');
            }
            let s = b.format(*v).as_bytes();
            out.extend_from_slice(s.strip_suffix(b".0").unwrap_or(s));
        }
        out.push(b'\n');
    }
}

/// As the CSV stream's formatters do: a chunk of rows into a buffer with room to spare, then
/// its bytes handed on (here appended to `out`).
fn format_zmij(rows: &[Sample], out: &mut Vec<u8>) {
    const CHUNK: usize = 2048;
    let mut f = amsim::csv::RowFormatter::new();
    let mut buf = vec![0u8; amsim::csv::room_for(CHUNK)];
    for chunk in rows.chunks(CHUNK) {
        let len = f.format_rows(&mut buf, chunk);
        out.extend_from_slice(&buf[..len]);
    }
}

/// Every cell of `text` parses back to the bits of `rows`.
fn check_round_trip(name: &str, text: &[u8], rows: &[Sample]) {
    let text = std::str::from_utf8(text).expect("UTF-8");
    for (line, r) in text.lines().zip(rows) {
        for (cell, v) in line.split(',').zip(r.values()) {
            let back: f64 = cell.parse().expect("a number");
            assert_eq!(back.to_bits(), v.to_bits(), "{name}: {cell}");
        }
    }
}

struct Case {
    name: &'static str,
    times: Vec<f64>,
    split: Vec<study::Timings>,
    run: Box<dyn FnMut() -> Option<study::Timings>>,
}

fn scratch(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("amsim-bench-whole-{}-{name}", std::process::id()))
}

fn in_process(
    kinds: &'static [ControllerKind],
    csv: CsvRows,
    dir: PathBuf,
) -> impl FnMut() -> Option<study::Timings> {
    let sc = scenario_source::load(None, &[]).expect("paper");
    move || {
        let w = study::run(&dir, &sc, kinds, &Options { csv, plots: true }).expect("runs");
        assert!(w.failed.is_empty());
        Some(w.timings)
    }
}

fn binary(args: &'static [&'static str], dir: PathBuf) -> impl FnMut() -> Option<study::Timings> {
    move || {
        let st = Command::new(env!("CARGO_BIN_EXE_amsim"))
            .args(args)
            .arg("--out")
            .arg(&dir)
            .stdout(std::process::Stdio::null())
            .status()
            .expect("amsim runs");
        assert!(st.success());
        None
    }
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[s.len() / 2]
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let reps = if quick { 3 } else { 9 };
    println!(
        "whole_command: {} repetitions, interleaved; load average before: {}; delay-fit \
         kernel: {}",
        reps,
        load(),
        amsim_kernels::variant()
    );
    let rows = rows_of_paper_run();
    assert_eq!(rows.len(), 50_001);
    let sc = Scenario::paper();
    let ref_pos = sc.reference.at(0.0).pos;
    let cells = (rows.len() * NUM_COLUMNS) as f64;
    {
        // The formatters agree where they should and all round-trip.
        let (mut a, mut b, mut c) = (Vec::new(), Vec::new(), Vec::new());
        format_std(&rows, &mut a);
        format_ryu(&rows, &mut b);
        format_zmij(&rows, &mut c);
        for (n, t) in [("std", &a), ("ryu", &b), ("zmij", &c)] {
            check_round_trip(n, t, &rows);
        }
        let differ = b
            .split(|&x| x == b',' || x == b'\n')
            .zip(c.split(|&x| x == b',' || x == b'\n'))
            .filter(|(x, y)| x != y)
            .count();
        println!(
            "csv bytes of the run: std {} B, ryu {} B, zmij {} B ({:.2} B per cell with the \
             separator); ryu and zmij spell {differ} cells differently",
            a.len(),
            b.len(),
            c.len(),
            c.len() as f64 / cells
        );
    }
    let dirs: Vec<PathBuf> = ["nocsv", "sim", "cmp", "bsim", "bcmp", "plots"]
        .iter()
        .map(|n| scratch(n))
        .collect();
    for d in &dirs {
        std::fs::create_dir_all(d).expect("scratch");
    }
    let decimated = decimate(&rows);
    let mut cases: Vec<Case> = Vec::new();
    let mut add = |name: &'static str, run: Box<dyn FnMut() -> Option<study::Timings>>| {
        cases.push(Case {
            name,
            times: Vec::new(),
            split: Vec::new(),
            run,
        })
    };
    add(
        "loop alone",
        Box::new(|| {
            let mut cl = ClosedLoop::new(&Scenario::paper(), ControllerKind::Cngftsm);
            while let Some(r) = cl.step_logged() {
                let _ = black_box(r);
            }
            None
        }),
    );
    add(
        "loop + metrics + decimation",
        Box::new(move || {
            let mut cl = ClosedLoop::new(&sc, ControllerKind::Cngftsm);
            let mut m = MetricsStream::new(&sc.metrics, ref_pos, sc.simulation.h);
            let mut d = amsim::plot_decimate::Decimator::new(cl.rows());
            while let Some((r, _)) = cl.step_logged() {
                m.push(&r);
                d.push(&r);
            }
            black_box((m.finish(), d.finish()));
            None
        }),
    );
    for (name, f) in [
        ("csv format std", format_std as fn(&[Sample], &mut Vec<u8>)),
        ("csv format ryu", format_ryu),
        ("csv format zmij", format_zmij),
    ] {
        let rows = rows.clone();
        let mut buf = Vec::with_capacity(48 << 20);
        add(
            name,
            Box::new(move || {
                buf.clear();
                f(&rows, &mut buf);
                black_box(&buf);
                None
            }),
        );
    }
    let pdir = dirs[5].clone();
    add(
        "plots (one run)",
        Box::new(move || {
            let runs = [amsim::plots::Run {
                label: "CNGFTSM",
                rows: &decimated,
            }];
            for (_, r) in amsim::plots::write_each(&pdir, &runs, ref_pos) {
                r.expect("drawn");
            }
            None
        }),
    );
    const ONE: &[ControllerKind] = &[ControllerKind::Cngftsm];
    add(
        "simulate in-process --no-csv",
        Box::new(in_process(ONE, CsvRows::None, dirs[0].clone())),
    );
    add(
        "simulate in-process",
        Box::new(in_process(ONE, CsvRows::Every(1), dirs[1].clone())),
    );
    add(
        "compare in-process",
        Box::new(in_process(
            &ControllerKind::ALL,
            CsvRows::Every(1),
            dirs[2].clone(),
        )),
    );
    add(
        "amsim simulate (binary)",
        Box::new(binary(&["simulate", "-c", "cngftsm"], dirs[3].clone())),
    );
    add(
        "amsim compare (binary)",
        Box::new(binary(&["compare"], dirs[4].clone())),
    );
    let numpy_loop_seconds = numpy_baseline::add_case(&mut add);
    for _ in 0..reps {
        for c in &mut cases {
            let t = Instant::now();
            let split = (c.run)();
            c.times.push(t.elapsed().as_secs_f64());
            if let Some(s) = split {
                c.split.push(s);
            }
        }
    }
    println!("load average after: {}", load());
    let base = median(&cases[0].times);
    println!(
        "{:<32} {:>10} {:>10} {:>9}  split (median s: loops, csv tail, reports, plots)",
        "case", "fastest s", "median s", "× loop"
    );
    for c in &cases {
        let min = c.times.iter().copied().fold(f64::INFINITY, f64::min);
        let med = median(&c.times);
        let split = if c.split.is_empty() {
            String::new()
        } else {
            let m =
                |f: fn(&study::Timings) -> f64| median(&c.split.iter().map(f).collect::<Vec<_>>());
            format!(
                "{:.4}, {:.4}, {:.4}, {:.4}",
                m(|t| t.loops),
                m(|t| t.csv_tail),
                m(|t| t.reports),
                m(|t| t.plots)
            )
        };
        let per_cell = if c.name.starts_with("csv format") {
            format!("  ({:.1} ns per number)", med / cells * 1e9)
        } else {
            String::new()
        };
        println!(
            "{:<32} {:>10.4} {:>10.4} {:>9.2}  {split}{per_cell}",
            c.name,
            min,
            med,
            med / base
        );
    }
    numpy_baseline::report(&cases, &numpy_loop_seconds);
    for d in &dirs {
        remove(d);
    }
}

fn remove(d: &Path) {
    let _ = std::fs::remove_dir_all(d);
}

/// Issue 12's NumPy baseline beside the other cases (a separate block: see the module doc).
mod numpy_baseline {
    use super::{median, Case};
    use amsim::study;
    use std::cell::RefCell;
    use std::path::PathBuf;
    use std::process::Command;
    use std::rc::Rc;

    const NAME: &str = "numpy loop (python process)";

    /// Add the case through `add` if the `.venv` Python exists (else say why not); the loop
    /// times the baseline reports of itself are collected in the returned vector.
    pub fn add_case(
        add: &mut impl FnMut(&'static str, Box<dyn FnMut() -> Option<study::Timings>>),
    ) -> Rc<RefCell<Vec<f64>>> {
        let loops = Rc::new(RefCell::new(Vec::new()));
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
        let python = root.join(".venv/bin/python");
        let script = root.join("python/baseline/paper_loop.py");
        if !python.is_file() {
            println!(
                "numpy baseline skipped: {} is missing (bash scripts/python-env.sh creates it)",
                python.display()
            );
            return loops;
        }
        let sink = loops.clone();
        add(
            NAME,
            Box::new(move || {
                let o = Command::new(&python)
                    .arg(&script)
                    .arg("--json")
                    .output()
                    .expect("python runs");
                assert!(
                    o.status.success(),
                    "paper_loop.py: {}",
                    String::from_utf8_lossy(&o.stderr)
                );
                let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
                sink.borrow_mut()
                    .push(v["loop_seconds"].as_f64().expect("loop_seconds"));
                None
            }),
        );
        loops
    }

    /// Print the baseline against `amsim simulate` and against the loop alone (fastest and
    /// median of each).
    pub fn report(cases: &[Case], loops: &RefCell<Vec<f64>>) {
        let stats = |name: &str| {
            cases.iter().find(|c| c.name == name).map(|c| {
                let min = c.times.iter().copied().fold(f64::INFINITY, f64::min);
                (min, median(&c.times))
            })
        };
        let (Some(numpy), Some(sim), Some(rust_loop)) = (
            stats(NAME),
            stats("amsim simulate (binary)"),
            stats("loop alone"),
        ) else {
            return;
        };
        let l = loops.borrow();
        let py_loop = (l.iter().copied().fold(f64::INFINITY, f64::min), median(&l));
        println!(
            "numpy baseline (fastest / median): process {:.3} / {:.3} s, its loop alone \
             {:.3} / {:.3} s; amsim simulate (binary) is {:.1}x / {:.1}x faster than the \
             process, the loop alone {:.0}x / {:.0}x faster than the NumPy loop",
            numpy.0,
            numpy.1,
            py_loop.0,
            py_loop.1,
            numpy.0 / sim.0,
            numpy.1 / sim.1,
            py_loop.0 / rust_loop.0,
            py_loop.1 / rust_loop.1
        );
    }
}
