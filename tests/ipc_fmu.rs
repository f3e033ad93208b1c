//! Imported FMUs as the nodes of `amsim run` (docs/fmu-import.md, "As a node"): amsim's own
//! controller and plant FMUs in the nodes give CSVs byte-identical to the native run; the PD
//! law exported by pythonfmu flies as the controller node (lockstep: byte-identical to
//! `amsim simulate --controller-fmu`; realtime: completes or is reported); a controller FMU
//! that aborts, returns fmi2Error or blocks in fmi2DoStep, and a plant FMU that aborts, blocks
//! or refuses a step, is reported by the orchestrator naming the FMU and the call, and the run
//! leaves no shared memory of its domain, no scratch directory and no
//! unpacked FMU behind.

mod common;

use common::fmus::{c_controller_fmu, c_plant_fmu, fmu, pythonfmu_pd};
use common::ipc::{domain_name, run_json, shm_files_of};
use common::temp_dir;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `TMPDIR` of the runs of domain `name`: where the domain's root and any unpacked FMU
/// outside the run's scratch directory would go. Short: the domain's socket paths under it
/// must fit in `sun_path`.
fn tmp_of(name: &str) -> PathBuf {
    PathBuf::from(format!("/tmp/{name}"))
}

/// `amsim run --domain NAME -o OUT EXTRA…` in `dir` with `TMPDIR` [`tmp_of`] `name`.
fn run(dir: &Path, name: &str, out: &str, extra: &[&str]) -> Output {
    let tmp = tmp_of(name);
    std::fs::create_dir_all(&tmp).unwrap();
    Command::new(env!("CARGO_BIN_EXE_amsim"))
        .args(["run", "-q", "--domain", name, "-o", out])
        .args(extra)
        .current_dir(dir)
        .env("TMPDIR", &tmp)
        .output()
        .expect("amsim run starts")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn ok(o: &Output, what: &str) {
    assert!(o.status.success(), "{what}: {}", text(o));
}

/// Nothing of the run is left: no /dev/shm file of its domain, no root of it under its
/// `TMPDIR`, no scratch directory in `dir/out`, no unpacked FMU in its `TMPDIR`.
fn assert_clean(dir: &Path, name: &str, out: &str) {
    let shm = shm_files_of(name);
    assert!(shm.is_empty(), "left in /dev/shm: {shm:?}");
    let tmp = tmp_of(name);
    let root = tmp.join("amsim-iceoryx2");
    for f in [format!("amsim-{name}"), format!("amsim-{name}.owner")] {
        assert!(!root.join(&f).exists(), "{f} remains in {}", root.display());
    }
    let left: Vec<String> = std::fs::read_dir(&tmp)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("amsim-fmu"))
        .collect();
    assert!(
        left.is_empty(),
        "unpacked FMUs left in {}: {left:?}",
        tmp.display()
    );
    if let Ok(rd) = std::fs::read_dir(dir.join(out)) {
        let scratch: Vec<String> = rd
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with(".amsim-run"))
            .collect();
        assert!(scratch.is_empty(), "scratch directories left: {scratch:?}");
    }
}

/// Removes a test's `TMPDIR` when dropped.
struct TmpOf(PathBuf);

impl Drop for TmpOf {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[test]
fn our_fmus_in_the_nodes_give_the_native_run_csv_byte_for_byte() {
    let dir = temp_dir("ipc-fmu", "ours");
    let ctl = fmu("amsim_controller");
    let plant = fmu("amsim_plant");
    let short = ["--set", "simulation.duration=2"];
    let name = domain_name("fo");
    let _tmp = TmpOf(tmp_of(&name));
    let native = run(&dir, &name, "n", &[&["-c", "cngftsm"], &short[..]].concat());
    ok(&native, "native run");
    let want = std::fs::read(dir.join("n/cngftsm.csv")).unwrap();
    assert_eq!(want.iter().filter(|&&b| b == b'\n').count(), 2002);
    for (out, args, csv) in [
        (
            "c",
            vec!["--controller-fmu", ctl.to_str().unwrap()],
            "amsim_controller.csv",
        ),
        (
            "p",
            vec!["-c", "cngftsm", "--plant-fmu", plant.to_str().unwrap()],
            "cngftsm.csv",
        ),
        (
            "b",
            vec![
                "--controller-fmu",
                ctl.to_str().unwrap(),
                "--plant-fmu",
                plant.to_str().unwrap(),
            ],
            "amsim_controller.csv",
        ),
    ] {
        let o = run(&dir, &name, out, &[&args[..], &short[..]].concat());
        ok(&o, &format!("run {args:?}"));
        let got = std::fs::read(dir.join(out).join(csv)).unwrap();
        assert!(
            got == want,
            "run {args:?}: {csv} differs from the native run's"
        );
        let report = run_json(&dir.join(out));
        let has = |role: &str| !report["fmus"][role].is_null();
        assert_eq!(
            (has("controller"), has("plant")),
            (
                args.contains(&"--controller-fmu"),
                args.contains(&"--plant-fmu")
            ),
            "run.json names the FMUs the nodes ran: {}",
            report["fmus"]
        );
        assert_clean(&dir, &name, out);
    }
}

#[test]
fn the_pythonfmu_pd_law_flies_as_the_controller_node() {
    let dir = temp_dir("ipc-fmu", "pd");
    let pd = pythonfmu_pd(&dir);
    let mut args: Vec<String> = [
        "--controller-fmu",
        pd.to_str().unwrap(),
        "--fmu-param",
        "kp_pos=6",
    ]
    .map(String::from)
    .to_vec();
    // The paper's take-off without its wind (a PD law has no disturbance rejection).
    for c in ["x", "y", "z", "phi", "theta", "psi"] {
        args.extend(["--set".to_string(), format!("disturbance.{c}=[]")]);
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let two = ["--set", "simulation.duration=2"];
    // In process: the FMU master, amsim's observer beside the FMU.
    let mut sim = vec!["simulate", "-q", "-o", "s"];
    sim.extend_from_slice(&args);
    sim.extend_from_slice(&two);
    ok(&common::amsim(&dir, &sim), "simulate with the PD FMU");
    let want = std::fs::read(dir.join("s/PdController.csv")).unwrap();
    // Lockstep: the same numbers through three processes.
    let name = domain_name("fp");
    let _tmp = TmpOf(tmp_of(&name));
    let o = run(&dir, &name, "l", &[&args[..], &two[..]].concat());
    ok(&o, "lockstep run with the PD FMU");
    let got = std::fs::read(dir.join("l/PdController.csv")).unwrap();
    assert!(
        got == want,
        "the lockstep run's CSV differs from simulate's"
    );
    // amsim's observer stays: its estimates are logged (the PD FMU has no estimator).
    let text_csv = String::from_utf8(got).unwrap();
    let header: Vec<&str> = text_csv.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "Dhat_z_m").unwrap();
    let last: f64 = text_csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .nth(col)
        .unwrap()
        .parse()
        .unwrap();
    assert!(last.is_finite(), "Dhat_z_m = {last}");
    assert_clean(&dir, &name, "l");
    // Realtime, 5 s at 1 kHz on a loaded machine: it completes, or it is reported as a node
    // failure (never a hang, never a crash of the orchestrator), and cleans up either way.
    let o = run(
        &dir,
        &name,
        "r",
        &[
            &args[..],
            &["--mode", "realtime", "--set", "simulation.duration=5"][..],
        ]
        .concat(),
    );
    let t = text(&o);
    match o.status.code() {
        Some(0) => {
            let report = run_json(&dir.join("r"));
            assert_eq!(report["plant"]["rows_logged"], 5001, "{t}");
        }
        Some(1) => assert!(t.contains("error: node `"), "{t}"),
        other => panic!("realtime run ended with {other:?}: {t}"),
    }
    assert!(dir.join("r/PdController.csv").is_file(), "{t}");
    assert_clean(&dir, &name, "r");
}

/// Run the FMU `fmu_path` as the `role` node (`controller` or `plant`) for 1 s lockstep with
/// the further arguments `extra`: the run fails (exit 1), the orchestrator's error line about
/// that node contains every `wants`, and nothing is left behind.
fn node_fails_naming(
    dir: &Path,
    tag: &str,
    role: &str,
    fmu_path: &Path,
    extra: &[&str],
    wants: &[&str],
) {
    let name = domain_name(tag);
    let _tmp = TmpOf(tmp_of(&name));
    let flag = format!("--{role}-fmu");
    let mut args = vec![
        flag.as_str(),
        fmu_path.to_str().unwrap(),
        "--set",
        "simulation.duration=1",
    ];
    args.extend(extra);
    let o = run(dir, &name, "o", &args);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "{t}");
    let line = t
        .lines()
        .find(|l| l.starts_with(&format!("error: node `{role}`")))
        .unwrap_or_else(|| panic!("no orchestrator error naming the {role} node: {t}"));
    for w in wants {
        assert!(line.contains(w), "missing `{w}` in `{line}`");
    }
    assert_clean(dir, &name, "o");
}

#[test]
fn an_fmu_that_aborts_in_the_controller_node_is_reported_and_the_run_cleans_up() {
    let dir = temp_dir("ipc-fmu", "abort");
    let f = c_controller_fmu(&dir, "aborter", "abort();");
    node_fails_naming(
        &dir,
        "fa",
        "controller",
        &f,
        &[],
        &[
            "FMU `aborter` crashed in fmi2DoStep (SIGABRT)",
            "at sample 0",
        ],
    );
}

#[test]
fn an_fmu_that_returns_fmi2error_in_the_controller_node_is_reported() {
    let dir = temp_dir("ipc-fmu", "error");
    let f = c_controller_fmu(&dir, "failer", "return 3;");
    node_fails_naming(
        &dir,
        "fe",
        "controller",
        &f,
        &[],
        &["FMU `failer`: fmi2DoStep(t = 0", "returned fmi2Error"],
    );
}

#[test]
fn an_fmu_that_blocks_in_the_controller_node_is_reported_when_stopped() {
    let dir = temp_dir("ipc-fmu", "block");
    let f = c_controller_fmu(&dir, "blocker", "for (;;) pause(); return 0;");
    node_fails_naming(
        &dir,
        "fb",
        "controller",
        &f,
        &[],
        &["stopped answering", "FMU `blocker` blocked in fmi2DoStep"],
    );
}

#[test]
fn a_plant_fmu_that_aborts_in_the_plant_node_is_reported_and_the_run_cleans_up() {
    let dir = temp_dir("ipc-fmu", "plant-abort");
    let f = c_plant_fmu(&dir, "plant_aborter", "abort();");
    node_fails_naming(
        &dir,
        "pa",
        "plant",
        &f,
        &[],
        &["FMU `plant_aborter` crashed in fmi2DoStep (SIGABRT)"],
    );
}

#[test]
fn a_plant_fmu_that_blocks_in_the_plant_node_is_reported_when_stopped() {
    let dir = temp_dir("ipc-fmu", "plant-block");
    let f = c_plant_fmu(&dir, "plant_blocker", "for (;;) pause(); return 0;");
    node_fails_naming(
        &dir,
        "pb",
        "plant",
        &f,
        &[],
        &[
            "stopped answering",
            "FMU `plant_blocker` blocked in fmi2DoStep",
        ],
    );
}

#[test]
fn a_plant_fmu_that_refuses_a_step_in_the_plant_node_is_reported() {
    let dir = temp_dir("ipc-fmu", "refuse");
    // An absurd roll inertia: the plant FMU's state turns non-finite in the first step and it
    // refuses the step (fmi2Discard).
    node_fails_naming(
        &dir,
        "fr",
        "plant",
        &fmu("amsim_plant"),
        &["--fmu-param", "plant.ix=1e-300"],
        &["FMU `amsim_plant`: fmi2DoStep(t = 0, h = 0.001) returned fmi2Discard"],
    );
    // The row of the sample before the refused step is kept.
    let csv = std::fs::read_to_string(dir.join("o/cngftsm.csv")).unwrap();
    assert_eq!(csv.lines().count(), 2, "{csv}");
}

#[test]
fn our_controller_fmu_flies_realtime_through_skipped_samples() {
    // Realtime on a loaded machine: the controller node skips stale estimates, and amsim's
    // controller FMU refuses a step whose communication point is not its own time — the node
    // steps it over the skipped samples (inputs held) so that it never sees a gap.
    let dir = temp_dir("ipc-fmu", "rt");
    let name = domain_name("ft");
    let _tmp = TmpOf(tmp_of(&name));
    let ctl = fmu("amsim_controller");
    let o = run(
        &dir,
        &name,
        "o",
        &[
            "--mode",
            "realtime",
            "--controller-fmu",
            ctl.to_str().unwrap(),
            "--set",
            "simulation.duration=3",
        ],
    );
    let t = text(&o);
    assert!(!t.contains("currentCommunicationPoint"), "{t}");
    match o.status.code() {
        Some(0) => assert_eq!(
            run_json(&dir.join("o"))["plant"]["rows_logged"],
            3001,
            "{t}"
        ),
        Some(1) => assert!(t.contains("error: node `"), "{t}"),
        other => panic!("realtime run ended with {other:?}: {t}"),
    }
    assert_clean(&dir, &name, "o");
}

#[test]
fn a_killed_fmu_run_is_recovered_under_the_fmus_name() {
    let dir = temp_dir("ipc-fmu", "recover");
    let name = domain_name("fk");
    let tmp = TmpOf(tmp_of(&name));
    std::fs::create_dir_all(&tmp.0).unwrap();
    let ctl = fmu("amsim_controller");
    let plant = fmu("amsim_plant");
    let out = dir.join("o");
    std::fs::create_dir_all(&out).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_amsim"))
        .args(["run", "-q", "--domain", &name, "-o"])
        .arg(&out)
        .args(["--controller-fmu", ctl.to_str().unwrap()])
        .args(["--plant-fmu", plant.to_str().unwrap()])
        .args(["--set", "simulation.duration=600"])
        .env("TMPDIR", &tmp.0)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Killed whatever happens (a panic in the wait must not leave a 600 s run going).
    let waited = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        common::ipc::wait_for_rows(&out, &mut child, 200)
    }));
    // SIGKILL of the orchestrator: its nodes get SIGTERM, and the plant node — most of its time
    // inside its FMU's fmi2DoStep — stops after the call and flushes its log.
    child.kill().unwrap();
    if let Err(p) = waited {
        let _ = child.wait();
        std::panic::resume_unwind(p);
    }
    child.wait().unwrap();
    let o = run(&dir, &name, "o", &["--recover", "o"]);
    ok(&o, "--recover");
    let report = run_json(&out);
    assert_eq!(report["recovered"], true, "{report}");
    assert_eq!(report["fmus"]["csv_name"], "amsim_controller", "{report}");
    let csv = std::fs::read_to_string(out.join("amsim_controller.csv")).unwrap();
    assert!(csv.lines().count() > 200, "{} lines", csv.lines().count());
    let plant_report = &report["plant"];
    assert!(
        plant_report.is_object(),
        "the plant node flushed and wrote its report: {report}"
    );
    // The recovery removed the scratch directory with the unpacked FMU; the dead run's shared
    // memory goes at the next run's start (stale domains of dead runs are removed).
    let o = run(&dir, &name, "n", &["--set", "simulation.duration=0.1"]);
    ok(&o, "the next run");
    assert_clean(&dir, &name, "o");
}
