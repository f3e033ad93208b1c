//! End-to-end tests of the `amsim` binary: outputs, bit-identical CSVs, errors, exit codes.

use amsim_controller::{simulate, ControllerKind, Scenario};

mod common;

use common::amsim;

fn temp_dir(name: &str) -> common::Scratch {
    common::temp_dir("cli", name)
}

#[test]
fn no_arguments_runs_the_comparison_and_writes_out() {
    let dir = temp_dir("compare");
    let out = amsim(&dir, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    for label in ["CNGFTSM", "GFTSM", "CNSM", "CPID", "IBC"] {
        assert!(stdout.contains(label), "table lists {label}:\n{stdout}");
    }
    let o = dir.join("out");
    for name in ["cngftsm", "gftsm", "cnsm", "cpid", "ibc"] {
        let rows = amsim::csv::read_file(&o.join(format!("{name}.csv"))).unwrap();
        assert_eq!(rows.len(), 50_001, "{name}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o.join("metrics.json")).unwrap()).unwrap();
    assert!(
        json["controllers"]["cngftsm"]["metrics"]["rho_max"]["approach"]
            .as_f64()
            .unwrap()
            < 0.1
    );
    for png in [
        "positions.png",
        "attitudes.png",
        "force.png",
        "disturbance.png",
        "yz_plane.png",
    ] {
        let bytes = std::fs::read(o.join(png)).unwrap_or_else(|e| panic!("{png}: {e}"));
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{png}");
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn simulate_csv_is_bit_identical_to_the_in_process_loop() {
    let dir = temp_dir("simulate");
    let out = amsim(
        &dir,
        &[
            "simulate",
            "--controller",
            "cpid",
            "--set",
            "simulation.duration=15",
            "--out",
            "o",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows = amsim::csv::read_file(&dir.join("o/cpid.csv")).unwrap();
    let mut sc = Scenario::paper();
    sc.simulation.duration = 15.0;
    let expect = simulate(&sc, ControllerKind::Cpid).rows;
    assert_eq!(rows.len(), expect.len());
    for (a, b) in rows.iter().zip(&expect) {
        for (x, y) in a.values().iter().zip(b.values().iter()) {
            assert_eq!(x.to_bits(), y.to_bits(), "t = {}", b.t);
        }
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn scenario_show_prints_the_embedded_paper_scenario() {
    let dir = temp_dir("show");
    let out = amsim(&dir, &["scenario", "show"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(
        Scenario::parse(&text, "stdout", &[]).unwrap(),
        Scenario::paper()
    );
    let bad = amsim(&dir, &["scenario", "show", "moon"]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("paper"));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn the_wall_scenario_is_shown_and_simulated_with_the_contact_columns() {
    let dir = temp_dir("wall");
    let out = amsim(&dir, &["scenario", "show", "wall"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(
        Scenario::parse(&text, "stdout", &[]).unwrap(),
        Scenario::wall()
    );
    let run = amsim(
        &dir,
        &[
            "simulate",
            "--controller",
            "cngftsm",
            "--scenario",
            "wall",
            "--set",
            "simulation.duration=20",
            "--out",
            "o",
        ],
    );
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    // Phased references: the contact table, not the paper's stage tables.
    let printed = String::from_utf8(run.stdout).unwrap();
    assert!(printed.contains("Contact ("), "{printed}");
    assert!(printed.contains("do not apply"), "{printed}");
    assert!(!printed.contains("Figure 10 indices on y"), "{printed}");
    let csv = std::fs::read_to_string(dir.join("o/cngftsm.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert_eq!(&header[header.len() - 2..], ["F_meas", "F_contact"]);
    let fc = header.iter().position(|c| *c == "F_contact").unwrap();
    let last: Vec<f64> = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(
        (last[fc] - 5.0).abs() < 0.1,
        "F_contact at 20 s: {}",
        last[fc]
    );
    assert!(dir.join("o/contact_force.png").exists());
    let metrics = std::fs::read_to_string(dir.join("o/metrics.json")).unwrap();
    assert!(metrics.contains("\"contact\""));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_bad_scenario_file_is_rejected_with_file_line_and_key() {
    let dir = temp_dir("bad");
    std::fs::write(
        dir.join("mine.toml"),
        "[simulation]\nduration = 5.0\n\n[cngftsm.position]\nq = 2\n",
    )
    .unwrap();
    let out = amsim(&dir, &["simulate", "--scenario", "mine.toml"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("mine.toml") && err.contains("line 5") && err.contains("q = 2"),
        "{err}"
    );
    assert!(
        !dir.join("out").exists(),
        "nothing written for a rejected scenario"
    );
    let out = amsim(&dir, &["simulate", "--set", "options.angle_inversion=acos"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--set options.angle_inversion=acos"), "{err}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_diverging_run_exits_3_and_keeps_its_rows() {
    let dir = temp_dir("diverge");
    // An attitude gain far beyond what a 1 ms sampled loop can carry: the discrete loop is
    // unstable and the state overflows within a fraction of a second.
    let out = amsim(
        &dir,
        &[
            "simulate",
            "--set",
            "cngftsm.attitude.gamma=1e6",
            "--set",
            "simulation.duration=5",
            "--out",
            "o",
        ],
    );
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("diverged at t = ") && err.contains("non-finite"),
        "{err}"
    );
    let rows = amsim::csv::read_file(&dir.join("o/cngftsm.csv")).unwrap();
    assert!(!rows.is_empty() && rows.len() < 5001, "{} rows", rows.len());
    std::fs::remove_dir_all(dir).unwrap();
}
