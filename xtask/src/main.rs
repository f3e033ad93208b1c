//! `cargo xtask`: project automation.
//!
//! - `cargo xtask fmu [--out DIR] [--target-dir DIR] [--profile NAME]` builds the cdylib of
//!   every FMU in [`amsim_fmu_models::MODELS`] (release by default) and writes
//!   `<modelIdentifier>.fmu` to `DIR` (default `<target dir>/fmu`). The archives are
//!   reproducible: sorted entries, deflate, every timestamp from `SOURCE_DATE_EPOCH`
//!   (1980-01-01 if unset).
//! - `cargo xtask golden [--out DIR]` writes the golden FMU states of the current interfaces
//!   and their expected row ([`amsim_fmu_models::golden`]) to `DIR` (default
//!   `fmu/models/tests/golden`), after a deliberate interface or state-layout change.

mod cargo_build;
mod epoch;
mod golden;
mod package;

use anyhow::{bail, Context, Result};
use std::path::PathBuf;

const USAGE: &str = "usage: cargo xtask fmu [--out DIR] [--target-dir DIR] [--profile NAME]\n       cargo xtask golden [--out DIR]";

struct FmuArgs {
    out: Option<PathBuf>,
    target_dir: Option<PathBuf>,
    profile: String,
}

fn parse_fmu_args(args: &[String]) -> Result<FmuArgs> {
    let mut a = FmuArgs {
        out: None,
        target_dir: None,
        profile: "release".to_string(),
    };
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        let mut value = |name: &str| {
            it.next()
                .cloned()
                .with_context(|| format!("{name} needs a value\n{USAGE}"))
        };
        match arg.as_str() {
            "--out" => a.out = Some(value("--out")?.into()),
            "--target-dir" => a.target_dir = Some(value("--target-dir")?.into()),
            "--profile" => a.profile = value("--profile")?,
            "-h" | "--help" => {
                println!("{USAGE}");
                std::process::exit(0);
            }
            other => bail!("unknown argument {other:?}\n{USAGE}"),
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
    let libs = cargo_build::build_cdylibs(&root, &target_dir, &a.profile)?;
    let out = a.out.unwrap_or_else(|| target_dir.join("fmu"));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let time = epoch::zip_time()?;
    for (model, lib) in amsim_fmu_models::MODELS.iter().zip(libs) {
        let path = out.join(format!("{}.fmu", model.identifier));
        package::write_fmu(&path, model, &lib, time)
            .with_context(|| format!("writing {}", path.display()))?;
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
