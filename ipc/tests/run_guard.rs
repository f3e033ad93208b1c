//! The `Run` API's cleanup guard: whichever way a run ends — an error, a panic, or dropping it
//! half-way — its node processes are gone and nothing of it is left in /dev/shm, its iceoryx2
//! root or its scratch directory.

mod common;

use amsim_controller::ControllerKind;
use amsim_ipc::spec::Mode;
use amsim_ipc::{IpcError, Role, Run};
use common::*;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// What a test needs to check after the run is gone.
struct Traces {
    pids: Vec<u32>,
    prefix: String,
    scratch: PathBuf,
}

impl Traces {
    fn of(run: &Run) -> Self {
        Self {
            pids: Role::ALL.map(|r| run.pid(r)).to_vec(),
            prefix: run.domain().prefix.clone(),
            scratch: run.scratch_dir().to_path_buf(),
        }
    }

    fn assert_gone(&self) {
        for &pid in &self.pids {
            assert!(pid > 0);
            // SAFETY: signal 0 only checks whether the process exists.
            let r = unsafe { libc::kill(pid as libc::pid_t, 0) };
            assert!(
                r != 0 && std::io::Error::last_os_error().raw_os_error() == Some(libc::ESRCH),
                "node pid {pid} is still there"
            );
        }
        assert!(!self.scratch.exists(), "{} remains", self.scratch.display());
        assert_clean(&self.prefix);
    }
}

/// A "node" that never reports ready: it sleeps until killed. (The hub process, started with
/// the same executable, is the real one.)
fn sleeper(dir: &Path) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let exe = dir.join("never-ready.sh");
    let real = env!("CARGO_BIN_EXE_amsim-ipc-node");
    std::fs::write(
        &exe,
        format!("#!/bin/sh\n[ \"$2\" = hub ] && exec {real} \"$@\"\nexec sleep 120\n"),
    )
    .unwrap();
    std::fs::set_permissions(&exe, std::fs::Permissions::from_mode(0o755)).unwrap();
    exe
}

#[test]
fn a_handshake_timeout_is_its_own_error_and_kills_the_nodes() {
    let out = temp_dir("guard-handshake");
    let mut opts = options(Mode::Lockstep, ControllerKind::Cngftsm, scenario(1.0), &out);
    opts.exe = sleeper(&out);
    opts.handshake_timeout = Duration::from_millis(300);
    let mut run = Run::start(&opts).unwrap();
    let traces = Traces::of(&run);
    match run.handshake() {
        Err(IpcError::Handshake { role, timeout_ms }) => {
            assert_eq!((role, timeout_ms), (Role::Plant, 300));
        }
        other => panic!("expected a handshake timeout, got {other:?}"),
    }
    drop(run);
    traces.assert_gone();
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn a_panic_after_the_handshake_unwinds_through_the_guard() {
    let out = temp_dir("guard-panic");
    let opts = options(
        Mode::Lockstep,
        ControllerKind::Cngftsm,
        scenario(50.0),
        &out,
    );
    let traces = std::sync::Mutex::new(None);
    let unwound = std::panic::catch_unwind(|| {
        let mut run = Run::start(&opts).unwrap();
        run.handshake().unwrap();
        *traces.lock().unwrap() = Some(Traces::of(&run));
        // Every node is ready and waiting for go: the guard must still take them down.
        assert!(std::fs::read_dir(run.scratch_dir()).unwrap().count() >= 2);
        panic!("a bug in the caller");
    });
    assert!(unwound.is_err());
    traces
        .into_inner()
        .unwrap()
        .expect("handshake done")
        .assert_gone();
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn a_finished_run_leaves_nothing_and_its_rows_equal_the_in_process_loop() {
    let out = temp_dir("guard-finish");
    let sc = scenario(0.5);
    let want = reference(&sc, ControllerKind::Cngftsm);
    let opts = options(Mode::Lockstep, ControllerKind::Cngftsm, sc, &out);
    let mut run = Run::start(&opts).unwrap();
    let traces = Traces::of(&run);
    run.handshake().unwrap();
    run.supervise();
    run.stop();
    let outcome = run.finish().unwrap();
    assert!(
        outcome.report.failure.is_none(),
        "{:?}",
        outcome.report.failure
    );
    assert_eq!(outcome.rows.len(), want.len());
    assert_bit_identical_prefix(&outcome.rows, &want, "Run step by step");
    assert_eq!(outcome.report.files_left, 0);
    traces.assert_gone();
    std::fs::remove_dir_all(out).unwrap();
}
