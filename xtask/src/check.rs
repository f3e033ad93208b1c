//! The packaging checks of a built FMU library: small (≤ [`MAX_LIBRARY_BYTES`]), stripped (no
//! `.debug_*` section), free of absolute build paths (the workspace, cargo's home), and, for a
//! glibc target, needing no newer `GLIBC_` symbol version than the bound. `cargo xtask fmu`
//! prints what it found and fails if any check does.

use crate::elf;
use crate::platform::Platform;
use anyhow::{bail, Result};

/// The largest library accepted, bytes (3 MB).
pub const MAX_LIBRARY_BYTES: usize = 3_000_000;

/// What the checks found in one library.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Report {
    /// Size, bytes.
    pub bytes: usize,
    /// The highest `GLIBC_` version required (glibc ELF targets), e.g. `2.17`.
    pub glibc: Option<String>,
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{:.2} MB (limit {:.0} MB), no debug sections, no build paths",
            self.bytes as f64 / 1e6,
            MAX_LIBRARY_BYTES as f64 / 1e6
        )?;
        if let Some(g) = &self.glibc {
            write!(f, ", highest symbol version GLIBC_{g}")?;
        }
        Ok(())
    }
}

fn version_text(v: &[u32]) -> String {
    v.iter().map(u32::to_string).collect::<Vec<_>>().join(".")
}

/// Check the library `bytes` built for `platform`: `build_paths` must not occur in it, and on a
/// glibc target no required version may exceed `max_glibc` (e.g. `[2, 17]`).
pub fn check_library(
    name: &str,
    bytes: &[u8],
    platform: &Platform,
    build_paths: &[String],
    max_glibc: &[u32],
) -> Result<Report> {
    let mut problems = Vec::new();
    if bytes.len() > MAX_LIBRARY_BYTES {
        problems.push(format!(
            "{} bytes, more than the {MAX_LIBRARY_BYTES} allowed",
            bytes.len()
        ));
    }
    for p in build_paths.iter().filter(|p| p.len() > 1) {
        let n = count(bytes, p.as_bytes());
        if n > 0 {
            problems.push(format!("{n} absolute build paths ({p})"));
        }
    }
    let mut glibc = None;
    if platform.elf {
        let facts = elf::inspect(bytes)?;
        let debug = facts.debug_sections();
        if !debug.is_empty() {
            problems.push(format!("debug sections {debug:?}"));
        }
        if platform.glibc {
            match facts.max_glibc() {
                Some(v) => {
                    if v.as_slice() > max_glibc {
                        problems.push(format!(
                            "needs GLIBC_{}, newer than the bound {}",
                            version_text(&v),
                            version_text(max_glibc)
                        ));
                    }
                    glibc = Some(version_text(&v));
                }
                None => glibc = Some("(none)".to_string()),
            }
        }
    }
    if !problems.is_empty() {
        bail!("{name}: {}", problems.join("; "));
    }
    Ok(Report {
        bytes: bytes.len(),
        glibc,
    })
}

fn count(hay: &[u8], needle: &[u8]) -> usize {
    if needle.is_empty() || hay.len() < needle.len() {
        return 0;
    }
    hay.windows(needle.len()).filter(|w| *w == needle).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn linux() -> Platform {
        Platform::of("x86_64-unknown-linux-gnu").unwrap()
    }

    #[test]
    fn oversized_and_path_carrying_libraries_fail() {
        let win = Platform::of("x86_64-pc-windows-msvc").unwrap();
        let small = b"MZ small /opt/x".to_vec();
        let r = check_library("a.dll", &small, &win, &["/work/amsim".into()], &[2, 17]).unwrap();
        assert_eq!(r.bytes, small.len());
        let mut with_path = small.clone();
        with_path.extend_from_slice(b" /work/amsim/src/lib.rs /work/amsim/x");
        let e = check_library("a.dll", &with_path, &win, &["/work/amsim".into()], &[2, 17])
            .unwrap_err();
        assert!(e.to_string().contains("2 absolute build paths"), "{e}");
        let big = vec![0u8; MAX_LIBRARY_BYTES + 1];
        let e = check_library("a.dll", &big, &win, &[], &[2, 17]).unwrap_err();
        assert!(e.to_string().contains("more than the 3000000"), "{e}");
    }

    #[test]
    fn the_glibc_bound_and_debug_sections_are_checked_on_a_real_elf() {
        // The machine's libc: an ELF with GLIBC_ version needs (from ld.so) and no debug info.
        let Some(bytes) = ["/lib/x86_64-linux-gnu/libc.so.6", "/lib64/libc.so.6"]
            .iter()
            .find_map(|p| std::fs::read(p).ok())
        else {
            return;
        };
        let e = check_library("libc", &bytes, &linux(), &[], &[1, 0]).unwrap_err();
        assert!(e.to_string().contains("newer than the bound 1.0"), "{e}");
        let facts = elf::inspect(&bytes).unwrap();
        if facts.debug_sections().is_empty() && bytes.len() <= MAX_LIBRARY_BYTES {
            let r = check_library("libc", &bytes, &linux(), &[], &[99]).unwrap();
            assert!(r.glibc.is_some());
        }
    }
}
