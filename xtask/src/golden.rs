//! `cargo xtask golden [--out DIR]`: write the golden FMU states of the current interfaces
//! and their expected row (default `fmu/models/tests/golden`), printing each path. The blobs
//! of earlier interfaces are never rewritten: they are history the FMUs must keep reading.

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

const USAGE: &str = "usage: cargo xtask golden [--out DIR]";

/// The output directory named by `args` (default `<root>/fmu/models/tests/golden`).
pub fn out_dir(args: &[String], root: &Path) -> Result<PathBuf> {
    match args {
        [] => Ok(root.join("fmu/models/tests/golden")),
        [flag, dir] if flag == "--out" => Ok(PathBuf::from(dir)),
        _ => bail!("unexpected arguments {args:?}\n{USAGE}"),
    }
}

/// Write the files into `dir`; returns their paths.
pub fn write(dir: &Path) -> Result<Vec<PathBuf>> {
    let files = amsim_fmu_models::golden::files().context("running the FMUs in process")?;
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    files
        .into_iter()
        .map(|(name, bytes)| {
            let path = dir.join(name);
            std::fs::write(&path, bytes).with_context(|| format!("writing {}", path.display()))?;
            Ok(path)
        })
        .collect()
}

/// The command.
pub fn run(args: &[String], root: &Path) -> Result<()> {
    for path in write(&out_dir(args, root)?)? {
        println!("{}", path.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arguments() {
        let root = Path::new("/r");
        assert_eq!(
            out_dir(&[], root).unwrap(),
            Path::new("/r/fmu/models/tests/golden")
        );
        let a = ["--out".to_string(), "/tmp/g".to_string()];
        assert_eq!(out_dir(&a, root).unwrap(), Path::new("/tmp/g"));
        assert!(out_dir(&["--bogus".to_string()], root).is_err());
    }
}
