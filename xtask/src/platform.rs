//! Rust target triples → the FMI 2.0 platform folder under `binaries/` and the file names of
//! the shared library (as cargo writes it, and as the FMU must hold it:
//! `<modelIdentifier>.<so|dll|dylib>`).

use anyhow::{bail, Result};

/// Where one target's build goes in an FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Platform {
    /// The folder under `binaries/`: FMI 2.0's `linux64`, `win64`, `darwin64`, `linux32`,
    /// `win32`; `aarch64-linux` and `aarch64-darwin` for ARM64 (FMI 2.0 names none; these are
    /// FMI 3.0's, which fmpy also reads for FMI 2.0 archives).
    pub folder: &'static str,
    /// The library's extension, without the dot.
    pub extension: &'static str,
    /// Whether cargo prefixes the library with `lib` on this target.
    pub lib_prefix: bool,
    /// Whether the library is ELF (the GLIBC and section checks apply).
    pub elf: bool,
    /// Whether it links against glibc (then its `GLIBC_` versions are bounded).
    pub glibc: bool,
}

impl Platform {
    /// The platform of Rust target `triple` (`x86_64-unknown-linux-gnu`, …).
    pub fn of(triple: &str) -> Result<Self> {
        let arch = triple.split('-').next().unwrap_or("");
        let (os_linux, os_windows, os_darwin) = (
            triple.contains("-linux-"),
            triple.contains("-windows-"),
            triple.contains("-apple-darwin"),
        );
        let p = |folder, extension, lib_prefix, elf, glibc| Platform {
            folder,
            extension,
            lib_prefix,
            elf,
            glibc,
        };
        let gnu = triple.ends_with("-gnu") || triple.contains("-gnu.");
        Ok(match (arch, os_linux, os_windows, os_darwin) {
            ("x86_64", true, _, _) => p("linux64", "so", true, true, gnu),
            ("i686" | "i586", true, _, _) => p("linux32", "so", true, true, gnu),
            ("aarch64", true, _, _) => p("aarch64-linux", "so", true, true, gnu),
            ("x86_64", _, true, _) => p("win64", "dll", false, false, false),
            ("i686" | "i586", _, true, _) => p("win32", "dll", false, false, false),
            ("x86_64", _, _, true) => p("darwin64", "dylib", true, false, false),
            ("aarch64", _, _, true) => p("aarch64-darwin", "dylib", true, false, false),
            _ => bail!(
                "no FMI platform folder for target {triple:?} (known: x86_64/i686/aarch64 Linux, x86_64/i686 Windows, x86_64/aarch64 macOS)"
            ),
        })
    }

    /// The library cargo builds for cdylib package `package`.
    pub fn cargo_file(&self, package: &str) -> String {
        let stem = package.replace('-', "_");
        let prefix = if self.lib_prefix { "lib" } else { "" };
        format!("{prefix}{stem}.{}", self.extension)
    }

    /// The library's path inside the FMU for model `identifier`.
    pub fn fmu_path(&self, identifier: &str) -> String {
        format!("binaries/{}/{identifier}.{}", self.folder, self.extension)
    }
}

/// The host's target triple (the one `rustc -vV` reports).
pub fn host_triple() -> Result<String> {
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let out = std::process::Command::new(rustc).arg("-vV").output()?;
    let text = String::from_utf8_lossy(&out.stdout);
    match text.lines().find_map(|l| l.strip_prefix("host: ")) {
        Some(h) => Ok(h.trim().to_string()),
        None => bail!("rustc -vV reported no host triple"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folders_follow_fmi_2_naming() {
        let cases = [
            (
                "x86_64-unknown-linux-gnu",
                "binaries/linux64/m.so",
                "libamsim_fmu_x.so",
            ),
            (
                "x86_64-unknown-linux-gnu.2.17",
                "binaries/linux64/m.so",
                "libamsim_fmu_x.so",
            ),
            (
                "x86_64-unknown-linux-musl",
                "binaries/linux64/m.so",
                "libamsim_fmu_x.so",
            ),
            (
                "i686-unknown-linux-gnu",
                "binaries/linux32/m.so",
                "libamsim_fmu_x.so",
            ),
            (
                "aarch64-unknown-linux-gnu",
                "binaries/aarch64-linux/m.so",
                "libamsim_fmu_x.so",
            ),
            (
                "x86_64-pc-windows-msvc",
                "binaries/win64/m.dll",
                "amsim_fmu_x.dll",
            ),
            (
                "x86_64-pc-windows-gnu",
                "binaries/win64/m.dll",
                "amsim_fmu_x.dll",
            ),
            (
                "i686-pc-windows-msvc",
                "binaries/win32/m.dll",
                "amsim_fmu_x.dll",
            ),
            (
                "x86_64-apple-darwin",
                "binaries/darwin64/m.dylib",
                "libamsim_fmu_x.dylib",
            ),
            (
                "aarch64-apple-darwin",
                "binaries/aarch64-darwin/m.dylib",
                "libamsim_fmu_x.dylib",
            ),
        ];
        for (triple, path, file) in cases {
            let p = Platform::of(triple).unwrap();
            assert_eq!(p.fmu_path("m"), path, "{triple}");
            assert_eq!(p.cargo_file("amsim-fmu-x"), file, "{triple}");
        }
        assert!(Platform::of("x86_64-unknown-linux-gnu").unwrap().glibc);
        assert!(!Platform::of("x86_64-unknown-linux-musl").unwrap().glibc);
        assert!(!Platform::of("x86_64-pc-windows-msvc").unwrap().elf);
        let e = Platform::of("riscv64gc-unknown-linux-gnu").unwrap_err();
        assert!(e.to_string().contains("riscv64gc"), "{e}");
    }
}
