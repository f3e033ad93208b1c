//! Helpers shared by the end-to-end tests: run options, the in-process reference, bit-exact
//! comparison, locating node processes, and checking that a run left no files behind.

#![allow(dead_code)]

use amsim_controller::sample::Sample;
use amsim_controller::{simulate, ControllerKind, Scenario};
use amsim_ipc::domain::Domain;
use amsim_ipc::spec::{Mode, Placement, Timing};
use amsim_ipc::Role;
use amsim_ipc::RunOptions;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A fresh, empty scratch directory for one test.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("amsim-ipc-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The paper scenario shortened to `duration` s.
pub fn scenario(duration: f64) -> Scenario {
    let over = [format!("simulation.duration={duration}")];
    Scenario::parse(amsim_controller::scenario::PAPER_TOML, "paper", &over).unwrap()
}

/// The paper scenario without its wind, shortened to `duration` s: the same take-off to
/// (0, 1, 1), but gentle enough (tilt ≤ 0.7 rad instead of 1.46) that a burst of held commands
/// on a loaded machine rarely makes it diverge. Realtime tests use it; in-process, a 100 ms
/// hold at t = 0, 0.1 or 0.3 s keeps it on its set-point, while in the paper scenario a 30 ms
/// hold at t = 0.3 s already runs away (`realtime.rs` pins both).
pub fn calm_scenario(duration: f64) -> Scenario {
    let mut over = vec![format!("simulation.duration={duration}")];
    for ch in ["x", "y", "z", "phi", "theta", "psi"] {
        over.push(format!("disturbance.{ch}=[]"));
    }
    Scenario::parse(amsim_controller::scenario::PAPER_TOML, "paper", &over).unwrap()
}

/// Watchdog of the realtime tests: a whole-VM stall of a few hundred ms (seen on this shared
/// machine under load) must not end a run whose subject is not the watchdog's default.
pub const TEST_REALTIME_WATCHDOG_NS: u64 = 2_000_000_000;

/// Options for a run of `kind` in `mode` writing scratch files under `out`.
pub fn options(mode: Mode, kind: ControllerKind, sc: Scenario, out: &Path) -> RunOptions {
    RunOptions {
        mode,
        controller: kind,
        scenario: sc,
        out_dir: out.to_path_buf(),
        timing: Timing {
            watchdog_ns: match mode {
                Mode::Realtime => TEST_REALTIME_WATCHDOG_NS,
                Mode::Lockstep => Timing::default_for(mode).watchdog_ns,
            },
            ..Timing::default_for(mode)
        },
        // All nodes on one core (the fastest placement here, see docs/ipc.md); realtime runs
        // under SCHED_FIFO where permitted so other engineers' builds do not starve them.
        placement: Placement {
            cpu: [Some(amsim_ipc::sched::available_cpus() - 1); 3],
            fifo: (mode == Mode::Realtime).then_some(10),
        },
        exe: PathBuf::from(env!("CARGO_BIN_EXE_amsim-ipc-node")),
        handshake_timeout: Duration::from_secs(30),
        service: Default::default(),
        envelope: None,
        fmus: Default::default(),
    }
}

/// The in-process reference rows.
pub fn reference(sc: &Scenario, kind: ControllerKind) -> Vec<Sample> {
    simulate(sc, kind).rows
}

/// Assert `got` equals the first `got.len()` rows of `want`, bit for bit.
pub fn assert_bit_identical_prefix(got: &[Sample], want: &[Sample], what: &str) {
    assert!(
        got.len() <= want.len(),
        "{what}: {} rows > {}",
        got.len(),
        want.len()
    );
    for (i, (a, b)) in got.iter().zip(want).enumerate() {
        let (a, b) = (a.values(), b.values());
        for (j, (x, y)) in a.iter().zip(b.iter()).enumerate() {
            assert!(
                x.to_bits() == y.to_bits(),
                "{what}: row {i} column {}: {x:e} != {y:e}",
                amsim_controller::COLUMNS[j]
            );
        }
    }
}

/// Files of the domain with `prefix` still in /dev/shm or its iceoryx2 root.
pub fn leftovers(prefix: &str) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir("/dev/shm")
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(prefix))
        .map(|e| e.path())
        .collect();
    let root = std::env::temp_dir()
        .join("amsim-iceoryx2")
        .join(prefix.trim_end_matches('_'));
    if root.exists() {
        out.push(root);
    }
    out
}

/// The pid of the node process `role` whose command line mentions `marker` (the test's own
/// scratch directory), waiting up to 30 s for it to appear.
pub fn find_node(role: Role, marker: &Path) -> u32 {
    let marker = marker.to_string_lossy().into_owned();
    let start = std::time::Instant::now();
    while start.elapsed() < Duration::from_secs(30) {
        for e in std::fs::read_dir("/proc").unwrap().flatten() {
            let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
                continue;
            };
            let Ok(cmd) = std::fs::read(format!("/proc/{pid}/cmdline")) else {
                continue;
            };
            let args: Vec<String> = cmd
                .split(|b| *b == 0)
                .map(|a| String::from_utf8_lossy(a).into_owned())
                .collect();
            if args.len() >= 5
                && args[1] == "node"
                && args[2] == role.name()
                && args[4].contains(&marker)
            {
                return pid;
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    panic!("node {role} of {marker} not found");
}

/// Wait until the plant log under `out` holds at least `bytes` bytes (the run is under way);
/// gives up early when `finished()` says the run already ended.
pub fn wait_for_log(out: &Path, bytes: u64, finished: impl Fn() -> bool) {
    let start = std::time::Instant::now();
    while start.elapsed() < Duration::from_secs(60) && !finished() {
        for e in std::fs::read_dir(out).unwrap().flatten() {
            let log = e.path().join("plant.log");
            if std::fs::metadata(&log).is_ok_and(|m| m.len() >= bytes) {
                return;
            }
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    if !finished() {
        panic!("the plant log under {} never grew", out.display());
    }
}

/// Serialises the tests that need the machine to themselves (realtime pacing, watchdogs).
pub fn serial() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

/// Send `signal` to `pid`.
pub fn signal(pid: u32, signal: i32) {
    // SAFETY: kill has no memory-safety preconditions; pid is a node this test started.
    assert_eq!(unsafe { libc::kill(pid as libc::pid_t, signal) }, 0);
}

/// A domain-independent check used by several tests.
pub fn assert_clean(prefix: &str) {
    let left = leftovers(prefix);
    assert!(left.is_empty(), "files of the run remain: {left:?}");
    let _ = Domain::unique();
}
