//! The plant node checks every command against the envelope (docs/ipc-protocol.md, "Command
//! envelope"). With a torque limit below what CNGFTSM commands in the first second of the
//! wall scenario (U2–U4 start at 0), policy `stop` ends the run at the first sample over the
//! limit — the sample the in-process run predicts — as the failure of the controller node
//! (not "CNGFTSM diverged"), with the rows before it written; policy `clamp` flies the run
//! with every torque input clamped and counts them.

mod common;

use amsim_controller::{simulate, ControllerKind, Sample, Scenario};
use common::ipc::run_json;

/// The options of the runs: the wall scenario's first second.
const SCENARIO: [&str; 4] = ["--scenario", "wall", "--set", "simulation.duration=1"];

/// The largest of |U2|, |U3|, |U4| of a row.
fn torque(r: &Sample) -> f64 {
    r.U2.abs().max(r.U3.abs()).max(r.U4.abs())
}

/// The wall scenario's first second, CNGFTSM: a torque limit at 90 % of its largest torque
/// input and the first sample whose torque input is above it.
fn limit_and_first_sample() -> (f64, usize) {
    let text = amsim_controller::scenario::embedded("wall").unwrap();
    let sc = Scenario::parse(text, "wall", &["simulation.duration=1".to_string()]).unwrap();
    let rows = simulate(&sc, ControllerKind::Cngftsm).rows;
    let max = rows.iter().map(torque).fold(0.0, f64::max);
    let limit = 0.9 * max;
    let k = rows.iter().position(|r| torque(r) > limit).unwrap();
    assert!(k > 0, "the first command is already over the limit");
    (limit, k)
}

/// `amsim run` into `dir/run` with `extra` options and the scenario of the tests.
fn run(dir: &std::path::Path, extra: &[&str]) -> (std::process::Output, std::path::PathBuf) {
    let out = dir.join("run");
    let mut args = vec!["run", "-o", out.to_str().unwrap()];
    args.extend(extra);
    args.extend(SCENARIO);
    (common::amsim(dir, &args), out)
}

#[test]
fn a_command_outside_the_envelope_stops_the_run_naming_the_controller_node_and_the_sample() {
    let (limit, k) = limit_and_first_sample();
    let dir = common::temp_dir("ipc-envelope", "stop");
    let (o, out) = run(&dir, &["--max-torque", &limit.to_string()]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("node `controller`"), "{stderr}");
    assert!(stderr.contains(&format!("at sample {k}")), "{stderr}");
    assert!(stderr.contains("outside the envelope"), "{stderr}");
    assert!(!stderr.contains("diverged"), "{stderr}");
    let json = run_json(&out);
    assert_eq!(json["failure"]["node"], "controller", "{json}");
    assert_eq!(json["failure"]["at_sample"], k as u64);
    assert_eq!(json["plant"]["bad_command"]["sample"], k as u64);
    assert_eq!(json["plant"]["bad_command"]["limit"], limit);
    // The rows before the refused command are written.
    let rows = amsim::csv::read_file(&out.join("cngftsm.csv")).unwrap();
    assert_eq!(rows.len(), k);
    assert!(rows.iter().all(|r| torque(r) <= limit));
}

#[test]
fn the_clamp_policy_flies_clamped_commands_and_counts_them() {
    let (limit, k) = limit_and_first_sample();
    let dir = common::temp_dir("ipc-envelope", "clamp");
    let limit_arg = limit.to_string();
    let (o, out) = run(
        &dir,
        &["--max-torque", &limit_arg, "--bad-command", "clamp"],
    );
    let stdout = common::ok(&o, "a clamped run");
    assert!(stdout.contains("commands clamped"), "{stdout}");
    let json = run_json(&out);
    let clamped = json["plant"]["commands_clamped"].as_u64().unwrap();
    assert!(clamped >= 1, "{json}");
    assert_eq!(json["plant"]["first_clamped_sample"], k as u64);
    let rows = amsim::csv::read_file(&out.join("cngftsm.csv")).unwrap();
    assert_eq!(rows.len(), 1001);
    // The logged torque inputs are what the plant applied: never above the limit, at the
    // limit in every clamped sample.
    assert!(rows.iter().all(|r| torque(r) <= limit));
    assert_eq!(torque(&rows[k]), limit);
    let at_limit = rows.iter().filter(|r| torque(r) == limit).count() as u64;
    assert_eq!(at_limit, clamped);
}

#[test]
fn bad_envelope_options_are_refused() {
    let dir = common::temp_dir("ipc-envelope", "bad");
    for arg in ["--max-thrust=0", "--max-torque=-1", "--max-thrust=nan"] {
        let o = common::amsim(&dir, &["run", arg]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{arg}: {stderr}");
        let flag = arg.split('=').next().unwrap();
        assert!(
            stderr.contains(flag) && stderr.contains("finite number > 0"),
            "{stderr}"
        );
    }
}
