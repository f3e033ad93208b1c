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
