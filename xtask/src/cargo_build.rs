//! Building the FMU cdylibs with the same cargo that runs the xtask.

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::process::Command;

use amsim_fmu_models::MODELS;

/// Build the cdylib of every model of [`MODELS`] with `profile` into `target_dir`; returns the
/// libraries' paths, in [`MODELS`] order.
pub fn build_cdylibs(root: &Path, target_dir: &Path, profile: &str) -> Result<Vec<PathBuf>> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(root)
        .arg("build")
        .arg("--profile")
        .arg(profile)
        .arg("--target-dir")
        .arg(target_dir);
    for m in MODELS {
        cmd.arg("-p").arg(m.package);
    }
    let status = cmd.status().context("running cargo build")?;
    if !status.success() {
        bail!("cargo build of the FMU libraries failed ({status})");
    }
    let dir = target_dir.join(if profile == "dev" { "debug" } else { profile });
    MODELS
        .iter()
        .map(|m| {
            let lib = dir.join(m.library_file());
            if lib.is_file() {
                Ok(lib)
            } else {
                bail!("cargo build succeeded but {} is missing", lib.display())
            }
        })
        .collect()
}
