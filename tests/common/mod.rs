//! Helpers shared by the end-to-end tests of the `amsim` binary: run it in a directory, and a
//! fresh scratch directory per test.

#![allow(dead_code)]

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

/// A fresh, empty scratch directory `amsim-<suite>-<name>-<pid>` under the system temp dir.
pub fn temp_dir(suite: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("amsim-{suite}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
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
