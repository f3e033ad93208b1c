//! `amsim sweep` end to end: a tiny sweep writes a well-formed `sweep.csv` (drawn factors in
//! their ranges, plausible metrics), a `summary.csv` consistent with it, the plots, and the
//! same seed reproduces the same files. Wall-clock time is not asserted (shared machine).

use std::collections::HashMap;
use std::path::PathBuf;

mod common;

use common::amsim;

fn temp_dir(name: &str) -> PathBuf {
    common::temp_dir("sweep", name)
}

fn table(text: &str) -> Vec<HashMap<String, String>> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), header.len(), "{l}");
            header
                .iter()
                .zip(cells)
                .map(|(h, c)| (h.to_string(), c.to_string()))
                .collect()
        })
        .collect()
}

fn num(row: &HashMap<String, String>, key: &str) -> f64 {
    let v = &row[key];
    match v.as_str() {
        "inf" => f64::INFINITY,
        _ => v.parse().unwrap_or_else(|_| panic!("{key} = {v}")),
    }
}

const ARGS: &[&str] = &[
    "sweep",
    "--trials",
    "3",
    "--seed",
    "42",
    "--controllers",
    "cngftsm,cpid",
    "--set",
    "simulation.duration=22",
    "--threads",
    "2",
];

#[test]
fn a_tiny_sweep_writes_well_formed_plausible_outputs_and_reproduces() {
    let dir = temp_dir("tiny");
    let mut args = ARGS.to_vec();
    args.extend(["--out", "a"]);
    let out = amsim(&dir, &args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("CNGFTSM") && stdout.contains("CPID"),
        "{stdout}"
    );
    assert!(
        stdout.contains("6 runs (3 trials x 2 controllers)"),
        "{stdout}"
    );

    let a = dir.join("a");
    let sweep = std::fs::read_to_string(a.join("sweep.csv")).unwrap();
    let rows = table(&sweep);
    assert_eq!(rows.len(), 6);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(num(r, "trial") as usize, i / 2);
        assert_eq!(r["controller"], ["cngftsm", "cpid"][i % 2]);
        assert!((0.8..=1.2).contains(&num(r, "disturbance_factor")));
        assert!((0.95..=1.05).contains(&num(r, "mass_factor")));
        assert!((0.8..=1.2).contains(&num(r, "inertia_factor")));
        assert_eq!(num(r, "attitude_noise_bound"), 0.03);
        for k in [
            "rho_approach",
            "rho_tracking",
            "rho_stable",
            "position_error",
            "force_error",
        ] {
            assert!(num(r, k) >= 0.0, "{k}");
        }
        let success = r["success"] == "true";
        let diverged = r["diverged"] == "true";
        assert!(!(success && diverged));
        if success {
            assert!(num(r, "rho_stable") <= 0.1 && r["force_in_band"] == "true");
        }
        if !diverged {
            // position_error is max y–z error = ρ·L over the same window.
            assert!((num(r, "position_error") - 0.2 * num(r, "rho_stable")).abs() < 1e-12);
        }
    }
    // Both controllers fly the same conditions in a trial.
    assert_eq!(rows[0]["mass_factor"], rows[1]["mass_factor"]);
    assert_eq!(rows[0]["noise_seed"], rows[1]["noise_seed"]);
    assert_ne!(rows[0]["mass_factor"], rows[2]["mass_factor"]);
    // CNGFTSM holds y–z within centimetres in these mild conditions (the paper's claim).
    assert!(rows
        .iter()
        .filter(|r| r["controller"] == "cngftsm")
        .any(|r| num(r, "position_error") < 0.02));

    // A row is reproduced in-process from its printed values.
    let r = &rows[0];
    let over: Vec<String> = [
        ("mismatch.disturbance", "disturbance_factor"),
        ("mismatch.mass", "mass_factor"),
        ("mismatch.inertia", "inertia_factor"),
        ("sensors.seed", "noise_seed"),
        ("sensors.attitude_bound", "attitude_noise_bound"),
        ("sensors.position_sigma", "position_noise_sigma"),
    ]
    .iter()
    .map(|(k, c)| format!("{k}={}", r[*c]))
    .chain([
        "sensors.attitude=uniform".to_string(),
        "simulation.duration=22".to_string(),
    ])
    .collect();
    let sc =
        amsim_controller::Scenario::parse(amsim_controller::scenario::PAPER_TOML, "paper", &over)
            .unwrap();
    let stats = amsim::sweep::run_one(&sc, amsim_controller::ControllerKind::Cngftsm);
    assert_eq!(format!("{}", stats.force_error), r["force_error"]);
    assert_eq!(format!("{}", stats.position_error), r["position_error"]);
    assert_eq!(stats.success().to_string(), r["success"]);

    let summary = table(&std::fs::read_to_string(a.join("summary.csv")).unwrap());
    assert_eq!(summary.len(), 2);
    for s in &summary {
        let mine: Vec<_> = rows
            .iter()
            .filter(|r| r["controller"] == s["controller"])
            .collect();
        assert_eq!(num(s, "trials") as usize, mine.len());
        let ok = mine.iter().filter(|r| r["success"] == "true").count();
        assert_eq!(num(s, "successes") as usize, ok);
        assert_eq!(num(s, "success_rate"), ok as f64 / 3.0);
        let max = mine
            .iter()
            .map(|r| num(r, "force_error"))
            .fold(0.0, f64::max);
        assert_eq!(num(s, "force_error_max"), max);
        assert!(num(s, "force_error_p50") <= num(s, "force_error_p90"));
    }
    for png in ["success.png", "errors_vs_factors.png"] {
        let bytes = std::fs::read(a.join(png)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 5000, "{png}");
    }

    // Same seed: the same files; another seed: other draws.
    let mut again = ARGS.to_vec();
    again.extend(["--out", "b"]);
    assert!(amsim(&dir, &again).status.success());
    for f in ["sweep.csv", "summary.csv"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(dir.join("b").join(f)).unwrap(),
            "{f}"
        );
    }
    let mut other: Vec<&str> = ARGS
        .iter()
        .map(|a| if *a == "42" { "43" } else { a })
        .collect();
    other.extend(["--out", "c"]);
    assert!(amsim(&dir, &other).status.success());
    assert_ne!(
        sweep,
        std::fs::read_to_string(dir.join("c/sweep.csv")).unwrap()
    );
}

#[test]
fn bad_sweep_arguments_are_rejected() {
    let dir = temp_dir("bad");
    for args in [
        &["sweep", "--trials", "0"][..],
        &["sweep", "--mass", "1.2:0.8"],
        &["sweep", "--controllers", "pid"],
        &["sweep", "--set", "mismatch.mass=0"],
        &["sweep", "--set", "simulation.duration=15"],
    ] {
        let out = amsim(&dir, args);
        assert!(!out.status.success(), "{args:?} accepted");
        assert!(!String::from_utf8_lossy(&out.stderr).is_empty());
    }
}
