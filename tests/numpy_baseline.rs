//! A second, independent implementation of docs/MODEL.md against amsim: the plain Python +
//! NumPy loop `python/baseline/paper_loop.py` (written from the specification, not from the
//! Rust; it is also issue 12's speed baseline in `benches/whole_command.rs`) flies the paper
//! scenario with CNGFTSM + ESO, and its trajectory and metrics are compared with
//! `amsim simulate -c cngftsm`'s.
//!
//! The two use different maths libraries (Python's `math` is the platform libm, amsim's is the
//! `libm` crate) and a different summation order in the ESO's matrix exponential, so they are
//! not bit-identical: the difference starts at one ulp in a sine or an entry of Φ. Measured on
//! the 501 compared rows of the 50 s run, the worst column differs by 8·10⁻¹³ of its own
//! largest magnitude (the pitch channel's L̂_θ and q, in the approach transient at 0.8 s; the
//! loop is contracting after it, so nothing grows over the 50 s); at h = 2 ms with 3 RK4
//! substeps, 2·10⁻¹¹. The tolerance is 10⁻⁹ of each column's largest magnitude: 50–1000× that,
//! for a machine with another libm, and far below any modelling difference — the negative
//! control changes one gain by 0.1 % and must exceed it by orders of magnitude. The metrics
//! must print the same digits as `amsim simulate`'s tables.
//!
//! The approach transient is what amplifies the last ulp (from 10⁻¹⁶ at the first samples to
//! the numbers above by 0.8 s). With other gains it amplifies more: η1 = −25 with the position
//! λ = 12 reaches 3·10⁻⁶ by 0.8 s, growing from 10⁻¹⁶ like the others (not a model
//! difference, which would show from the second sample). So the tolerance holds for the
//! scenarios compared here, not for any scenario.

mod common;

use common::fmus::{python, repo_root};
use common::temp_dir;
use std::path::Path;
use std::process::{Command, Output};

/// Compare every `EVERY`-th sample (501 rows of the 50 s run).
const EVERY: usize = 100;

/// Per column: allowed |amsim − numpy| as a fraction of the column's largest |value|.
const REL_TOL: f64 = 1e-9;

/// A CSV with a header line: the column names and the rows.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .expect("a header line")
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|c| {
                    c.parse()
                        .unwrap_or_else(|_| panic!("{}: {c:?}", path.display()))
                })
                .collect()
        })
        .collect();
    (header, rows)
}

/// The baseline with `args`, from the repository root.
fn baseline(args: &[&str]) -> Output {
    Command::new(python())
        .arg(repo_root().join("python/baseline/paper_loop.py"))
        .args(args)
        .output()
        .expect("python runs")
}

/// Run the baseline dumping every `EVERY`-th row to `csv`; its JSON report (metrics).
fn run_baseline(csv: &Path, extra: &[&str]) -> serde_json::Value {
    let every = EVERY.to_string();
    let mut args = vec![
        "--json",
        "--dump",
        csv.to_str().unwrap(),
        "--dump-every",
        &every,
    ];
    args.extend_from_slice(extra);
    let o = baseline(&args);
    assert!(
        o.status.success(),
        "paper_loop.py failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).expect("the baseline's JSON")
}

/// For each column of `b` that `a` has too: max |a − b| / max |a| (over the rows), worst first.
fn column_differences(
    (ha, ra): &(Vec<String>, Vec<Vec<f64>>),
    (hb, rb): &(Vec<String>, Vec<Vec<f64>>),
) -> Vec<(String, f64)> {
    assert_eq!(ra.len(), rb.len(), "row counts");
    let mut out: Vec<(String, f64)> = hb
        .iter()
        .enumerate()
        .map(|(jb, name)| {
            let ja = ha
                .iter()
                .position(|n| n == name)
                .unwrap_or_else(|| panic!("amsim's CSV has no column {name}"));
            let scale = ra.iter().map(|r| r[ja].abs()).fold(0.0, f64::max);
            let diff = ra
                .iter()
                .zip(rb)
                .map(|(a, b)| (a[ja] - b[jb]).abs())
                .fold(0.0, f64::max);
            let rel = if scale > 0.0 {
                diff / scale
            } else if diff == 0.0 {
                0.0
            } else {
                f64::INFINITY
            };
            (name.clone(), rel)
        })
        .collect();
    out.sort_by(|a, b| b.1.total_cmp(&a.1));
    out
}

/// `v` at a JSON pointer, as f64.
fn num(v: &serde_json::Value, pointer: &str) -> f64 {
    v.pointer(pointer)
        .and_then(serde_json::Value::as_f64)
        .unwrap_or_else(|| panic!("no number at {pointer}"))
}

/// Run `amsim simulate -c cngftsm` with `sets` (each `--set`) into `out`, every `EVERY`-th
/// row to its CSV.
fn run_amsim(out: &Path, sets: &[&str]) -> (Vec<String>, Vec<Vec<f64>>) {
    let every = EVERY.to_string();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_amsim"));
    cmd.args([
        "simulate",
        "-c",
        "cngftsm",
        "--quiet",
        "--csv-every",
        &every,
    ]);
    for s in sets {
        cmd.args(["--set", s]);
    }
    let o = cmd.arg("--out").arg(out).output().expect("amsim runs");
    assert!(
        o.status.success(),
        "amsim simulate: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    read_csv(&out.join("cngftsm.csv"))
}

/// Both trajectories have the same sample times, bit for bit, and every column agrees within
/// [`REL_TOL`] of its scale.
fn assert_trajectories_agree(
    what: &str,
    amsim: &(Vec<String>, Vec<Vec<f64>>),
    numpy: &(Vec<String>, Vec<Vec<f64>>),
) {
    assert_eq!(numpy.0.len(), 43, "MODEL.md §9's 43 columns");
    assert_eq!(amsim.1.len(), numpy.1.len(), "{what}: row counts");
    for (a, b) in amsim.1.iter().zip(&numpy.1) {
        assert_eq!(a[0].to_bits(), b[0].to_bits(), "{what}: t");
    }
    let diffs = column_differences(amsim, numpy);
    eprintln!(
        "{what}: worst columns (max |amsim − numpy| / max |amsim|): {:?}",
        &diffs[..5]
    );
    for (name, rel) in &diffs {
        assert!(
            *rel <= REL_TOL,
            "{what}, column {name}: amsim and the NumPy loop differ by {rel:e} of its scale \
             (> {REL_TOL:e})"
        );
    }
}

#[test]
fn numpy_baseline_agrees_with_amsim_simulate_on_trajectory_and_metrics() {
    let dir = temp_dir("numpy-baseline", "agree");
    let out = dir.join("amsim");
    let amsim_csv = run_amsim(&out, &[]);
    let py_csv_path = dir.join("numpy.csv");
    let py = run_baseline(&py_csv_path, &[]);
    let py_csv = read_csv(&py_csv_path);
    assert_eq!(num(&py, "/rows"), 50_001.0);
    assert_eq!(py_csv.1.len(), 501);
    assert_trajectories_agree("paper", &amsim_csv, &py_csv);

    // The metrics: the digits `amsim simulate` prints, from its metrics.json.
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    let am = m.pointer("/controllers/cngftsm/metrics").expect("metrics");
    let pm = &py["metrics"];
    // (amsim pointer, baseline pointer, digits printed)
    let printed: &[(&str, &str, usize)] = &[
        ("/figure10_y/convergence", "/figure10_y/convergence", 3),
        (
            "/figure10_y/anti_interference",
            "/figure10_y/anti_interference",
            5,
        ),
        ("/figure10_y/stability", "/figure10_y/stability", 5),
        (
            "/figure10_y/anti_interference_late",
            "/figure10_y/anti_interference_late",
            5,
        ),
        (
            "/figure10_y/stability_late",
            "/figure10_y/stability_late",
            5,
        ),
        ("/rho_max/approach", "/rho_max/approach", 4),
        ("/rho_max/tracking", "/rho_max/tracking", 4),
        ("/rho_max/stable_late", "/rho_max/stable_late", 4),
        ("/force/settle_time", "/force/settle_time", 3),
        ("/force/max_error_stable", "/force/max_error_stable", 4),
        (
            "/observer/max_error_d_stable_late/2",
            "/observer/max_error_d_stable_late/2",
            4,
        ),
        ("/observer/delay_d/2", "/observer/delay_d/2", 3),
    ];
    for &(a, b, digits) in printed {
        let (va, vb) = (num(am, a), num(pm, b));
        assert_eq!(
            format!("{va:.digits$}"),
            format!("{vb:.digits$}"),
            "{a}: amsim {va}, numpy {vb}"
        );
    }
    // Beyond the printed digits: sample-time metrics (settle times, delays) are the same
    // sample; the others agree like the trajectories do.
    for band in ["0", "1"] {
        for ch in ["x", "y", "z", "xyz"] {
            let band_value = num(am, &format!("/settle/{band}/band"));
            let a = num(am, &format!("/settle/{band}/{ch}"));
            let b = num(pm, &format!("/settle/{band_value}/{ch}"));
            assert_eq!(a, b, "settle time of {ch} into ±{band_value} m");
        }
    }
    for i in 0..3 {
        for key in ["delay_d", "delay_l"] {
            let p = format!("/observer/{key}/{i}");
            assert_eq!(num(am, &p), num(pm, &p), "{p}");
        }
        for key in ["max_error_d_stable_late", "max_error_l_stable_late"] {
            let p = format!("/observer/{key}/{i}");
            let (a, b) = (num(am, &p), num(pm, &p));
            assert!((a - b).abs() <= 1e-9 * a.abs(), "{p}: {a} vs {b}");
        }
    }
    for p in [
        "/figure10_y/anti_interference",
        "/figure10_y/stability",
        "/rho_max/approach",
        "/rho_max/tracking",
        "/rho_max/stable",
        "/rho_max/stable_late",
        "/force/max_error_tracking",
        "/force/max_error_stable",
        "/force/max_error_stable_late",
    ] {
        let (a, b) = (num(am, p), num(pm, p));
        assert!((a - b).abs() <= 1e-9 * a.abs(), "{p}: {a} vs {b}");
    }

    // Negative control: the tolerance tells models apart. λ of the position law 0.1 % higher
    // (10 → 10.01) must push some column far beyond it.
    let other_path = dir.join("numpy-lambda.csv");
    run_baseline(&other_path, &["--set", "cngftsm.position.lambda=10.01"]);
    let other = column_differences(&amsim_csv, &read_csv(&other_path));
    eprintln!("with lambda = 10.01, worst columns: {:?}", &other[..3]);
    assert!(
        other[0].1 > 1e3 * REL_TOL,
        "a 0.1 % gain change stays within the tolerance: {:?}",
        &other[..3]
    );
}

#[test]
fn numpy_baseline_refuses_what_it_does_not_implement() {
    for (set, names) in [
        ("options.switching=\"sign\"", "options.switching"),
        ("contact.enabled=true", "contact.enabled"),
        ("mismatch.mass=1.1", "mismatch.mass"),
        ("simulation.h=-1", "simulation.h"),
    ] {
        let o = baseline(&["--set", set]);
        assert_eq!(o.status.code(), Some(1), "{set}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(names), "{set}: {err}");
        assert!(o.stdout.is_empty(), "{set}: nothing runs");
    }
    // A destabilised law (attitude γ negative) diverges within 0.1 s: exit 1 naming the time.
    let o = baseline(&[
        "--set",
        "simulation.duration=1",
        "--set",
        "cngftsm.attitude.gamma=-80",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("the run diverged at t = "));
    let o = baseline(&["--scenario", "/nonexistent/scenario.toml"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent/scenario.toml"));
}

/// Another sample period and RK4 substeps: the ESO's discretisation (Φ, Γ depend on h) and the
/// substep times are checked too (h = 2 ms, 3 substeps, 20 s: 10 001 samples, every 100th).
/// Measured: 2·10⁻¹¹ of the scale at worst (p), under the same tolerance.
#[test]
fn numpy_baseline_agrees_at_another_sample_period_with_substeps() {
    let dir = temp_dir("numpy-baseline", "h2ms");
    let sets = [
        "simulation.h=0.002",
        "simulation.substeps=3",
        "simulation.duration=20",
    ];
    let amsim_csv = run_amsim(&dir.join("amsim"), &sets);
    let py_csv_path = dir.join("numpy.csv");
    let mut extra = Vec::new();
    for s in &sets {
        extra.extend(["--set", s]);
    }
    let py = run_baseline(&py_csv_path, &extra);
    assert_eq!(num(&py, "/rows"), 10_001.0);
    let py_csv = read_csv(&py_csv_path);
    assert_eq!(py_csv.1.len(), 101);
    assert_trajectories_agree("h = 2 ms, 3 substeps", &amsim_csv, &py_csv);
}
