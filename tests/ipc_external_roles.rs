//! `amsim run --external observer` and `--external plant` with amsim's own node binary as the
//! outside process (`amsim node ROLE --spec FILE`, the spec named by `domain.json`'s
//! `spec_file`), started by the test against a named domain:
//!
//! - in lockstep the run's CSV equals a normal lockstep run's CSV byte for byte;
//! - killing the external process mid-run is reported naming the external role, the rows
//!   logged until then are kept, and nothing of the domain is left in /dev/shm or under
//!   `$TMPDIR/amsim-iceoryx2` (only this test's own prefix is looked at).

mod common;

use common::ipc::{
    amsim_run_domain, assert_domain_clean, domain_name, finish, run_json, wait_for_domain_file,
    wait_for_rows,
};
use std::path::Path;
use std::process::{Command, Stdio};

/// A generous watchdog: the machine is shared and loaded.
const LOADED: &str = "10000";

/// Rows of a CSV (header dropped).
fn rows(path: &Path) -> usize {
    std::fs::read_to_string(path).unwrap().lines().count() - 1
}

/// `amsim node ROLE --spec FILE` for the run whose domain file is `dom`.
fn external_node(role: &str, dom: &serde_json::Value) -> Command {
    let spec = dom["spec_file"]
        .as_str()
        .expect("domain.json names the spec");
    assert!(Path::new(spec).is_absolute(), "{spec}");
    let mut c = Command::new(env!("CARGO_BIN_EXE_amsim"));
    c.args(["node", role, "--spec", spec]);
    c
}

fn the_csv_equals_a_normal_runs(role: &str) {
    let name = domain_name(&format!("x{role}"));
    let dir = common::temp_dir("extroles", role);
    let short = ["--set", "simulation.duration=5", "--watchdog-ms", LOADED];
    let reference = dir.join("ref");
    let o = Command::new(env!("CARGO_BIN_EXE_amsim"))
        .args(["run", "-o"])
        .arg(&reference)
        .args(short)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let out = dir.join("ext");
    let mut args = vec!["--external", role];
    args.extend(short);
    let mut run = amsim_run_domain(&name, &out, &args);
    let dom = wait_for_domain_file(&out, &mut run);
    assert_eq!(dom["external"], role);
    let node = external_node(role, &dom).output().unwrap();
    let (o, text) = finish(run);
    assert!(
        node.status.success(),
        "external {role}: {}",
        String::from_utf8_lossy(&node.stderr)
    );
    assert!(o.status.success(), "{text}");
    assert!(
        text.contains(&format!("waiting for the external {role}")),
        "{text}"
    );
    let a = std::fs::read(reference.join("cngftsm.csv")).unwrap();
    let b = std::fs::read(out.join("cngftsm.csv")).unwrap();
    assert_eq!(rows(&reference.join("cngftsm.csv")), 5_001);
    assert_eq!(a.len(), b.len(), "CSV sizes differ");
    assert!(
        a == b,
        "the CSV with an external {role} differs from a normal run's"
    );
    let json = run_json(&out);
    assert_eq!(json["external"], role);
    assert!(json["failure"].is_null(), "{}", json["failure"]);
    assert_eq!(json["rows"], 5_001);
    let ext = json["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|n| n["node"] == role)
        .unwrap();
    assert_eq!(ext["external"], true);
    assert_eq!(ext["samples_done"], 5_001);
    assert_domain_clean(&name);
}

#[test]
fn an_external_amsim_observer_gives_the_csv_of_a_normal_lockstep_run() {
    the_csv_equals_a_normal_runs("observer");
}

#[test]
fn an_external_amsim_plant_gives_the_csv_of_a_normal_lockstep_run() {
    the_csv_equals_a_normal_runs("plant");
}

fn killing_it_is_reported_naming_it(role: &str) {
    let name = domain_name(&format!("k{role}"));
    let dir = common::temp_dir("extkill", role);
    let out = dir.join("out");
    let mut run = amsim_run_domain(&name, &out, &["--external", role, "--watchdog-ms", LOADED]);
    let dom = wait_for_domain_file(&out, &mut run);
    let mut node = external_node(role, &dom)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for_rows(&out, &mut run, 300);
    let pid = node.id();
    node.kill().unwrap(); // SIGKILL
    node.wait().unwrap();
    let (o, text) = finish(run);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(
        text.contains(&format!("node `{role}` (pid {pid}) (external) died")),
        "{text}"
    );
    let json = run_json(&out);
    assert_eq!(json["failure"]["node"], role);
    let n = rows(&out.join("cngftsm.csv"));
    assert!((300..50_001).contains(&n), "{n} rows");
    assert_eq!(json["rows"], n as u64);
    assert_domain_clean(&name);
}

#[test]
fn killing_an_external_observer_is_reported_naming_it_and_keeps_the_rows() {
    killing_it_is_reported_naming_it("observer");
}

#[test]
fn killing_an_external_plant_is_reported_naming_it_and_keeps_the_rows() {
    killing_it_is_reported_naming_it("plant");
}
