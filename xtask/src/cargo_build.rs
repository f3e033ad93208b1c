//! Building the FMU cdylibs with the same cargo that runs the xtask.

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The cdylib packages, in [`crate::package::SPECS`] order.
pub const PACKAGES: [&str; 2] = ["amsim-fmu-controller", "amsim-fmu-plant"];

/// Build both cdylibs with `profile` into `target_dir`; returns the libraries' paths.
pub fn build_cdylibs(root: &Path, target_dir: &Path, profile: &str) -> Result<Vec<PathBuf>> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(root)
        .arg("build")
        .arg("--profile")
        .arg(profile)
        .arg("--target-dir")
        .arg(target_dir);
    for p in PACKAGES {
        cmd.arg("-p").arg(p);
    }
    let status = cmd.status().context("running cargo build")?;
    if !status.success() {
        bail!("cargo build of the FMU libraries failed ({status})");
    }
    let dir = target_dir.join(if profile == "dev" { "debug" } else { profile });
    PACKAGES
        .iter()
        .map(|p| {
            let lib = dir.join(format!("lib{}.so", p.replace('-', "_")));
            if lib.is_file() {
                Ok(lib)
            } else {
                bail!("cargo build succeeded but {} is missing", lib.display())
            }
        })
        .collect()
}
