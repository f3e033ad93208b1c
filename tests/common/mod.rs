//! Helpers shared by the end-to-end tests of the `amsim` binary: run it in a directory, and a
//! fresh scratch directory per test.

#![allow(dead_code)]

pub mod fmus;
pub mod ipc;

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Run the `amsim` binary with `args` in `dir`.
pub fn amsim(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_amsim"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("amsim runs")
}

/// A fresh, empty scratch directory `amsim-<suite>-<name>-<pid>` under the system temp dir,
/// removed when the returned guard is dropped (also when the test fails).
pub fn temp_dir(suite: &str, name: &str) -> Scratch {
    let d = std::env::temp_dir().join(format!("amsim-{suite}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    Scratch(d)
}

/// A test's scratch directory: a path that removes its directory when dropped.
#[derive(Debug)]
pub struct Scratch(pub PathBuf);

impl std::ops::Deref for Scratch {
    type Target = PathBuf;
    fn deref(&self) -> &PathBuf {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<OsStr> for Scratch {
    fn as_ref(&self) -> &OsStr {
        self.0.as_os_str()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Run the `amsim` binary with `args` in `dir`, with the array-task variables of Slurm and
/// HyperQueue removed from its environment and `env` added.
pub fn amsim_env(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_amsim"))
        .args(args)
        .current_dir(dir)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("HQ_TASK_ID")
        .envs(env.iter().copied())
        .output()
        .expect("amsim runs")
}

/// A sweep cheap enough to run several times: 10 trials, CNGFTSM and IBC, 3 s runs judged from
/// 2 s, winds strong enough that IBC diverges in some trials (so `inf` and `diverged_at` go
/// through the merge too).
pub const SMALL_SWEEP: &[&str] = &[
    "sweep",
    "--trials",
    "10",
    "--seed",
    "5",
    "--controllers",
    "cngftsm,ibc",
    "--set",
    "simulation.duration=3",
    "--set",
    "metrics.stable_late_start=2",
    "--disturbance",
    "0.9:1.6",
];

/// Outputs of a complete sweep that must be the same bytes, sharded and merged or not.
pub const SAME_OUTPUTS: [&str; 5] = [
    "sweep.csv",
    "summary.csv",
    "scenario.toml",
    "success.png",
    "errors_vs_factors.png",
];

/// stdout of a successful `out`, or a panic with its stderr.
pub fn ok(out: &Output, what: &str) -> String {
    assert!(
        out.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The printed table: stdout without its last line (the timing line).
pub fn printed_table(stdout: &str) -> String {
    let lines: Vec<&str> = stdout.lines().collect();
    assert!(lines.len() > 4, "{stdout}");
    lines[..lines.len() - 1].join("\n")
}

/// Assert that the complete-sweep outputs of `a` and `b` are the same bytes.
pub fn assert_same_outputs(a: &Path, b: &Path, what: &str) {
    for f in SAME_OUTPUTS {
        let (x, y) = (std::fs::read(a.join(f)), std::fs::read(b.join(f)));
        assert!(
            x.is_ok() && y.is_ok() && x.unwrap() == y.unwrap(),
            "{what}: {f} of {} and {} differ (or one is missing)",
            a.display(),
            b.display()
        );
    }
}

/// Keep `dir` for the rest of the test binary (a fixture shared by its tests) and remove it
/// when the binary exits (statics are never dropped).
pub fn keep_until_exit(dir: Scratch) -> PathBuf {
    static DIRS: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());
    extern "C" fn remove_all() {
        // Runs once, at exit, after every test; a poisoned lock still holds the paths.
        let dirs = DIRS.lock().unwrap_or_else(|e| e.into_inner());
        for d in dirs.iter() {
            let _ = std::fs::remove_dir_all(d);
        }
    }
    let path = dir.0.clone();
    std::mem::forget(dir);
    let mut dirs = DIRS.lock().unwrap_or_else(|e| e.into_inner());
    if dirs.is_empty() {
        // SAFETY: `remove_all` is a plain `extern "C" fn()` that does not unwind (it ignores
        // every error).
        unsafe { libc::atexit(remove_all) };
    }
    dirs.push(path.clone());
    path
}
