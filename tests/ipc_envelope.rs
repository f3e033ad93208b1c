//! The plant node checks every command against the envelope (docs/ipc-protocol.md, "Command
//! envelope"). With a thrust limit below what CNGFTSM commands during take-off, policy
//! `stop` ends the run at the first sample over the limit — the sample the in-process run
//! predicts — as the failure of the controller node (not "CNGFTSM diverged"), with the rows
//! before it written; policy `clamp` flies the run with every U1 clamped and counts them.

mod common;

use amsim_controller::{simulate, ControllerKind, Scenario};
use common::ipc::run_json;

/// The paper scenario's first second, CNGFTSM: a thrust limit at 90 % of its largest U1 and
/// the first sample whose U1 is above it.
fn limit_and_first_sample() -> (f64, usize) {
    let sc = Scenario::parse(
        amsim_controller::scenario::PAPER_TOML,
        "paper",
        &["simulation.duration=1".to_string()],
    )
    .unwrap();
    let rows = simulate(&sc, ControllerKind::Cngftsm).rows;
    let max = rows.iter().map(|r| r.U1.abs()).fold(0.0, f64::max);
    let limit = 0.9 * max;
    let k = rows.iter().position(|r| r.U1.abs() > limit).unwrap();
    assert!(k > 0, "the first command is already over the limit");
    (limit, k)
}

#[test]
fn a_command_outside_the_envelope_stops_the_run_naming_the_controller_node_and_the_sample() {
    let (limit, k) = limit_and_first_sample();
    let dir = common::temp_dir("ipc-envelope", "stop");
    let out = dir.join("run");
    let o = common::amsim(
        &dir,
        &[
            "run",
            "--set",
            "simulation.duration=1",
            "--max-thrust",
            &limit.to_string(),
            "-o",
            out.to_str().unwrap(),
        ],
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("node `controller`"), "{stderr}");
    assert!(stderr.contains(&format!("at sample {k}")), "{stderr}");
    assert!(
        stderr.contains("U1 = ") && stderr.contains("envelope"),
        "{stderr}"
    );
    assert!(!stderr.contains("diverged"), "{stderr}");
    let json = run_json(&out);
    assert_eq!(json["failure"]["node"], "controller", "{json}");
    assert_eq!(json["failure"]["at_sample"], k as u64);
    assert_eq!(json["plant"]["bad_command"]["sample"], k as u64);
    assert_eq!(json["plant"]["bad_command"]["input"], "U1");
    // The rows before the refused command are written, and they are the in-process run's.
    let rows = amsim::csv::read_file(&out.join("cngftsm.csv")).unwrap();
    assert_eq!(rows.len(), k);
    assert!(rows.iter().all(|r| r.U1.abs() <= limit));
}

#[test]
fn the_clamp_policy_flies_clamped_commands_and_counts_them() {
    let (limit, k) = limit_and_first_sample();
    let dir = common::temp_dir("ipc-envelope", "clamp");
    let out = dir.join("run");
    let o = common::amsim(
        &dir,
        &[
            "run",
            "--set",
            "simulation.duration=1",
            "--max-thrust",
            &limit.to_string(),
            "--bad-command",
            "clamp",
            "-o",
            out.to_str().unwrap(),
        ],
    );
    let stdout = common::ok(&o, "a clamped run");
    assert!(stdout.contains("commands clamped"), "{stdout}");
    let json = run_json(&out);
    let clamped = json["plant"]["commands_clamped"].as_u64().unwrap();
    assert!(clamped >= 1, "{json}");
    assert_eq!(json["plant"]["first_clamped_sample"], k as u64);
    let rows = amsim::csv::read_file(&out.join("cngftsm.csv")).unwrap();
    assert_eq!(rows.len(), 1001);
    // The logged U1 is what the plant applied: never above the limit, at the limit where the
    // law asked for more.
    assert!(rows.iter().all(|r| r.U1.abs() <= limit));
    assert_eq!(rows[k].U1, limit);
    assert_eq!(
        rows.iter().filter(|r| r.U1 == limit).count() as u64,
        clamped
    );
}

#[test]
fn bad_envelope_options_are_refused() {
    let dir = common::temp_dir("ipc-envelope", "bad");
    for (flag, value) in [
        ("--max-thrust", "0"),
        ("--max-torque", "-1"),
        ("--max-thrust", "nan"),
    ] {
        let o = common::amsim(&dir, &["run", flag, value]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{flag} {value}: {stderr}");
        assert!(
            stderr.contains(flag) && stderr.contains("finite number > 0"),
            "{stderr}"
        );
    }
}
