//! Building the FMU cdylibs with the same cargo that runs the xtask: profile `fmu-release` by
//! default (release without debug information, stripped), absolute build paths remapped
//! (`--remap-path-prefix` of the workspace and of cargo's home), and — for a glibc Linux target
//! with `--glibc X.Y` — linked by `cargo zigbuild` against glibc X.Y, with zig from the
//! `ziglang` PyPI package of the project's venv.

use crate::platform::Platform;
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::process::Command;

use amsim_fmu_models::MODELS;

/// How to build.
#[derive(Debug, Clone)]
pub struct Build<'a> {
    /// The workspace root.
    pub root: &'a Path,
    /// Cargo's target directory.
    pub target_dir: &'a Path,
    /// The cargo profile.
    pub profile: &'a str,
    /// The Rust target (`None`: the host's).
    pub target: Option<&'a str>,
    /// Link against this glibc (`"2.17"`) with cargo-zigbuild.
    pub glibc: Option<&'a str>,
}

/// cargo's home (`$CARGO_HOME`, else `~/.cargo`).
pub fn cargo_home() -> Option<PathBuf> {
    std::env::var_os("CARGO_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cargo")))
}

/// The absolute paths a build could embed, which the libraries must not contain.
pub fn build_paths(root: &Path) -> Vec<String> {
    let mut v = vec![root.display().to_string()];
    if let Some(h) = cargo_home() {
        v.push(h.display().to_string());
    }
    v
}

fn rustflags(root: &Path) -> String {
    let mut flags: Vec<String> = std::env::var("RUSTFLAGS")
        .ok()
        .map(|f| f.split_whitespace().map(str::to_string).collect())
        .unwrap_or_default();
    flags.push(format!("--remap-path-prefix={}=amsim", root.display()));
    if let Some(h) = cargo_home() {
        flags.push(format!("--remap-path-prefix={}=cargo", h.display()));
    }
    flags.join(" ")
}

/// The Python that has the `ziglang` package: `$CARGO_ZIGBUILD_PYTHON_PATH`, else the venv's
/// (`scripts/python-env.sh` pins ziglang).
fn zig_python(root: &Path) -> Result<PathBuf> {
    let py = std::env::var_os("CARGO_ZIGBUILD_PYTHON_PATH")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join(".venv/bin/python"));
    if !py.is_file() {
        let status = Command::new("bash")
            .arg(root.join("scripts/python-env.sh"))
            .status()
            .context("running scripts/python-env.sh")?;
        if !status.success() {
            bail!("scripts/python-env.sh failed ({status})");
        }
    }
    let runs = || {
        Command::new(&py)
            .args(["-m", "ziglang", "version"])
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if !runs() && std::env::var_os("CARGO_ZIGBUILD_PYTHON_PATH").is_none() {
        // The venv predates the ziglang pin: let the script install what is missing.
        let status = Command::new("bash")
            .arg(root.join("scripts/python-env.sh"))
            .status()
            .context("running scripts/python-env.sh")?;
        if !status.success() {
            bail!("scripts/python-env.sh failed ({status})");
        }
    }
    if !runs() {
        bail!(
            "{} -m ziglang does not run: run `bash scripts/python-env.sh` (it pins ziglang), or build with --host-linker",
            py.display()
        );
    }
    Ok(py)
}

/// Install cargo-zigbuild from crates.io if `cargo zigbuild` is not available.
fn ensure_zigbuild(cargo: &std::ffi::OsStr) -> Result<()> {
    // (`cargo zigbuild --version` is not a valid invocation; `--help` is.)
    let have = Command::new(cargo)
        .args(["zigbuild", "--help"])
        .output()
        .is_ok_and(|o| o.status.success());
    if have {
        return Ok(());
    }
    eprintln!("xtask: installing cargo-zigbuild {ZIGBUILD_VERSION} (once)");
    let status = Command::new(cargo)
        .args([
            "install",
            "--locked",
            "cargo-zigbuild",
            "--version",
            ZIGBUILD_VERSION,
        ])
        .status()
        .context("running cargo install cargo-zigbuild")?;
    if !status.success() {
        bail!("cargo install cargo-zigbuild failed ({status}); or build with --host-linker");
    }
    Ok(())
}

/// The cargo-zigbuild release the packaging step installs.
pub const ZIGBUILD_VERSION: &str = "0.25.0";

/// Build the cdylib of every model of [`MODELS`]; returns the libraries' paths, in [`MODELS`]
/// order.
pub fn build_cdylibs(b: &Build, platform: &Platform) -> Result<Vec<PathBuf>> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(&cargo);
    cmd.current_dir(b.root);
    let mut triple = b.target.map(str::to_string);
    match b.glibc {
        Some(g) => {
            if !platform.glibc {
                bail!("--glibc applies to glibc Linux targets only");
            }
            ensure_zigbuild(&cargo)?;
            cmd.env("CARGO_ZIGBUILD_PYTHON_PATH", zig_python(b.root)?);
            let base = triple.clone().unwrap_or(crate::platform::host_triple()?);
            let base = base.split(".2.").next().unwrap_or(&base).to_string();
            cmd.arg("zigbuild")
                .arg("--target")
                .arg(format!("{base}.{g}"));
            triple = Some(base);
        }
        None => {
            cmd.arg("build");
            if let Some(t) = &triple {
                cmd.arg("--target").arg(t);
            }
        }
    }
    cmd.arg("--profile")
        .arg(b.profile)
        .arg("--target-dir")
        .arg(b.target_dir)
        .env("RUSTFLAGS", rustflags(b.root));
    for m in MODELS {
        cmd.arg("-p").arg(m.package);
    }
    let status = cmd.status().context("running cargo build")?;
    if !status.success() {
        bail!("cargo build of the FMU libraries failed ({status})");
    }
    let mut dir = b.target_dir.to_path_buf();
    if let Some(t) = &triple {
        dir.push(t);
    }
    dir.push(if b.profile == "dev" {
        "debug"
    } else {
        b.profile
    });
    MODELS
        .iter()
        .map(|m| {
            let lib = dir.join(platform.cargo_file(m.package));
            if lib.is_file() {
                Ok(lib)
            } else {
                bail!("cargo build succeeded but {} is missing", lib.display())
            }
        })
        .collect()
}
