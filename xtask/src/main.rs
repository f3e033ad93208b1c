//! `cargo xtask`: project automation.
//!
//! - `cargo xtask fmu [--out DIR] [--target-dir DIR] [--profile NAME] [--target TRIPLE]
//!   [--glibc X.Y | --host-linker]` builds the cdylib of every FMU in
//!   [`amsim_fmu_models::MODELS`] (profile `fmu-release` by default: no debug information,
//!   stripped, build paths remapped) and writes `<modelIdentifier>.fmu` to `DIR` (default
//!   `<target dir>/fmu`), the library in the FMI platform folder of the target (`linux64`,
//!   `win64`, `darwin64`, …). On a glibc Linux target it links against glibc 2.17 with
//!   cargo-zigbuild (`--glibc X.Y` for another, `--host-linker` for the system linker). After
//!   packaging it checks every library (≤ 3 MB, no `.debug_*` section, no absolute build path,
//!   highest `GLIBC_` version within the bound), prints what it found and fails otherwise. It
//!   also writes the system files `amsim_closed_loop.ssp` and `OspSystemStructure.xml`
//!   ([`system`]). The archives are reproducible: sorted entries, deflate, every timestamp
//!   from `SOURCE_DATE_EPOCH` (1980-01-01 if unset).
//! - `cargo xtask fmu --merge A.fmu B.fmu … -o C.fmu` merges builds of one FMU for different
//!   platforms into one archive.
//! - `cargo xtask golden [--out DIR]` writes the golden FMU states of the current interfaces
//!   and their expected row ([`amsim_fmu_models::golden`]) to `DIR` (default
//!   `fmu/models/tests/golden`), after a deliberate interface or state-layout change.

mod cargo_build;
mod check;
mod elf;
mod epoch;
mod golden;
mod package;
mod platform;
mod system;

use anyhow::{bail, Context, Result};
use platform::Platform;
use std::path::PathBuf;

const USAGE: &str = "usage: cargo xtask fmu [--out DIR] [--target-dir DIR] [--profile NAME] [--target TRIPLE] [--glibc X.Y | --host-linker]\n       cargo xtask fmu --merge A.fmu B.fmu ... -o OUT.fmu\n       cargo xtask golden [--out DIR]";

/// The glibc a Linux build links against by default (the oldest cargo-zigbuild and Rust's
/// `x86_64-unknown-linux-gnu` support).
const DEFAULT_GLIBC: &str = "2.17";

#[derive(Debug, PartialEq)]
struct FmuArgs {
    out: Option<PathBuf>,
    target_dir: Option<PathBuf>,
    profile: String,
    target: Option<String>,
    /// `None`: the host linker.
    glibc: Option<String>,
    merge: Vec<PathBuf>,
}

fn parse_fmu_args(args: &[String]) -> Result<FmuArgs> {
    let mut a = FmuArgs {
        out: None,
        target_dir: None,
        profile: "fmu-release".to_string(),
        target: None,
        glibc: Some(DEFAULT_GLIBC.to_string()),
        merge: Vec::new(),
    };
    let mut merging = false;
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        let mut value = |name: &str| {
            it.next()
                .cloned()
                .with_context(|| format!("{name} needs a value\n{USAGE}"))
        };
        match arg.as_str() {
            "--out" | "-o" => a.out = Some(value("--out")?.into()),
            "--target-dir" => a.target_dir = Some(value("--target-dir")?.into()),
            "--profile" => a.profile = value("--profile")?,
            "--target" => a.target = Some(value("--target")?),
            "--glibc" => a.glibc = Some(value("--glibc")?),
            "--host-linker" => a.glibc = None,
            "--merge" => merging = true,
            "-h" | "--help" => {
                println!("{USAGE}");
                std::process::exit(0);
            }
            other if merging && !other.starts_with('-') => a.merge.push(other.into()),
            other => bail!("unknown argument {other:?}\n{USAGE}"),
        }
    }
    if merging && (a.merge.len() < 2 || a.out.is_none()) {
        bail!("--merge needs two or more FMUs and -o OUT.fmu\n{USAGE}");
    }
    if let Some(g) = &a.glibc {
        if elf::parse_glibc(&format!("GLIBC_{g}")).is_none() {
            bail!("--glibc {g:?} is not a version like 2.17");
        }
    }
    Ok(a)
}

fn workspace_root() -> PathBuf {
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    here.parent().map(PathBuf::from).unwrap_or(here)
}

fn fmu(args: &[String]) -> Result<()> {
    let a = parse_fmu_args(args)?;
    let time = epoch::zip_time()?;
    if !a.merge.is_empty() {
        let out = a.out.clone().context("-o OUT.fmu")?;
        let inputs: Vec<&std::path::Path> = a.merge.iter().map(PathBuf::as_path).collect();
        package::merge(&inputs, &out, time)?;
        println!("{}", out.display());
        return Ok(());
    }
    let root = workspace_root();
    let target_dir = a
        .target_dir
        .clone()
        .or_else(|| std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from))
        .unwrap_or_else(|| root.join("target"));
    let target_dir = if target_dir.is_relative() {
        std::env::current_dir()?.join(target_dir)
    } else {
        target_dir
    };
    let triple = match &a.target {
        Some(t) => t.clone(),
        None => platform::host_triple()?,
    };
    let platform = Platform::of(&triple)?;
    let glibc = a.glibc.as_deref().filter(|_| platform.glibc);
    let libs = cargo_build::build_cdylibs(
        &cargo_build::Build {
            root: &root,
            target_dir: &target_dir,
            profile: &a.profile,
            target: a.target.as_deref(),
            glibc,
        },
        &platform,
    )?;
    let out = a.out.unwrap_or_else(|| target_dir.join("fmu"));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    // Without zig the bound is the newest glibc a supported distribution ships (RHEL 9, Debian
    // 12, Ubuntu 22.04: ≤ 2.36); the check still prints what the host linker required.
    let bound =
        elf::parse_glibc(&format!("GLIBC_{}", glibc.unwrap_or("2.36"))).context("glibc bound")?;
    let paths = cargo_build::build_paths(&root);
    let mut failed = Vec::new();
    for (model, lib) in amsim_fmu_models::MODELS.iter().zip(libs) {
        let path = out.join(format!("{}.fmu", model.identifier));
        package::write_fmu(&path, model, &platform, &lib, time)
            .with_context(|| format!("writing {}", path.display()))?;
        println!("{}", path.display());
        let bytes = std::fs::read(&lib)?;
        let name = platform.fmu_path(model.identifier);
        match check::check_library(&name, &bytes, &platform, &paths, &bound) {
            Ok(report) => println!("  {name}: {report}"),
            Err(e) => failed.push(format!("{e:#}")),
        }
    }
    if !failed.is_empty() {
        bail!("FMU library checks failed:\n  {}", failed.join("\n  "));
    }
    for path in system::write_all(&out, time)? {
        println!("{}", path.display());
    }
    Ok(())
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("fmu") => fmu(&args[1..]),
        Some("golden") => golden::run(&args[1..], &workspace_root()),
        _ => bail!("{USAGE}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(a: &[&str]) -> Vec<String> {
        a.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn fmu_arguments() {
        let a = parse_fmu_args(&[]).unwrap();
        assert_eq!(a.profile, "fmu-release");
        assert_eq!(a.glibc.as_deref(), Some("2.17"));
        let a = parse_fmu_args(&args(&[
            "--target",
            "x86_64-pc-windows-msvc",
            "--host-linker",
        ]))
        .unwrap();
        assert_eq!(a.target.as_deref(), Some("x86_64-pc-windows-msvc"));
        assert_eq!(a.glibc, None);
        let a = parse_fmu_args(&args(&["--merge", "a.fmu", "b.fmu", "-o", "c.fmu"])).unwrap();
        assert_eq!(a.merge, [PathBuf::from("a.fmu"), PathBuf::from("b.fmu")]);
        assert_eq!(a.out, Some(PathBuf::from("c.fmu")));
        assert!(parse_fmu_args(&args(&["--merge", "a.fmu", "-o", "c.fmu"])).is_err());
        assert!(parse_fmu_args(&args(&["--merge", "a.fmu", "b.fmu"])).is_err());
        assert!(parse_fmu_args(&args(&["--glibc", "new"])).is_err());
        assert!(parse_fmu_args(&args(&["stray"])).is_err());
    }
}
