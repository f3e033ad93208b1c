//! The packaged FMUs for the end-to-end tests: `$AMSIM_FMU_DIR` if set, otherwise built once
//! per target directory by `cargo xtask fmu` into `<target>/fmu-test/fmus` (the directory and
//! separate build directory the FMU crate's tests use, so the two share one build).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The repository root.
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The cargo target directory of this test run.
pub fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .map(|p| {
            if p.is_relative() {
                repo_root().join(p)
            } else {
                p
            }
        })
        .unwrap_or_else(|| repo_root().join("target"))
}

/// The directory holding `amsim_controller.fmu` and `amsim_plant.fmu`.
pub fn fmu_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        if let Some(d) = std::env::var_os("AMSIM_FMU_DIR") {
            return PathBuf::from(d);
        }
        let out = target_dir().join("fmu-test/fmus");
        let build = target_dir().join("fmu-build");
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let status = Command::new(cargo)
            .current_dir(repo_root())
            .args(["run", "--quiet", "--package", "xtask", "--target-dir"])
            .arg(&build)
            .args(["--", "fmu", "--out"])
            .arg(&out)
            .arg("--target-dir")
            .arg(&build)
            .env_remove("CARGO_TARGET_DIR")
            .status()
            .expect("running cargo xtask fmu");
        assert!(status.success(), "cargo xtask fmu failed: {status}");
        out
    })
}

/// Path of one of our FMUs (`amsim_controller`, `amsim_plant`).
pub fn fmu(name: &str) -> PathBuf {
    let f = fmu_dir().join(format!("{name}.fmu"));
    assert!(f.is_file(), "no {}", f.display());
    f
}

/// The venv Python (created by `scripts/python-env.sh` if missing or its pins changed).
pub fn python() -> PathBuf {
    static PY: OnceLock<PathBuf> = OnceLock::new();
    PY.get_or_init(|| {
        let status = Command::new("bash")
            .arg(repo_root().join("scripts/python-env.sh"))
            .status()
            .expect("running scripts/python-env.sh");
        assert!(status.success(), "scripts/python-env.sh failed");
        repo_root().join(".venv/bin/python")
    })
    .clone()
}

/// Rewrite the zip `src` into `dst`: each entry passes through `edit(name, bytes)`, which
/// returns the new name and bytes or `None` to drop it.
pub fn rewrite_zip(
    src: &Path,
    dst: &Path,
    mut edit: impl FnMut(&str, Vec<u8>) -> Option<(String, Vec<u8>)>,
) {
    use std::io::{Read, Write};
    let mut zin = zip::ZipArchive::new(std::fs::File::open(src).unwrap()).unwrap();
    let mut zout = zip::ZipWriter::new(std::fs::File::create(dst).unwrap());
    let opts = zip::write::SimpleFileOptions::default();
    for i in 0..zin.len() {
        let mut e = zin.by_index(i).unwrap();
        if e.is_dir() {
            continue;
        }
        let name = e.name().to_string();
        let mut bytes = Vec::new();
        e.read_to_end(&mut bytes).unwrap();
        if let Some((n, b)) = edit(&name, bytes) {
            zout.start_file(n, opts).unwrap();
            zout.write_all(&b).unwrap();
        }
    }
    zout.finish().unwrap();
}
