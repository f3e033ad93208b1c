//! Writing one `.fmu`: `modelDescription.xml` and `documentation/index.html` generated from the
//! model's variable table, the `model.png` icon, the shared library as `binaries/<platform>/<modelIdentifier>.<ext>`,
//! all in sorted order with fixed timestamps and permissions (byte-for-byte reproducible); and
//! merging the archives of one model built on several platforms into one.

use crate::platform::Platform;
use amsim_fmu_models::FmuModel;
use anyhow::{bail, Context, Result};
use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::path::Path;
use zip::write::SimpleFileOptions;
use zip::CompressionMethod;

/// One archive entry: name, bytes, Unix mode.
pub type Entry = (String, Vec<u8>, u32);

/// The entries of the FMU of `model` besides its libraries.
pub fn model_entries(model: &FmuModel) -> Vec<Entry> {
    vec![
        (
            "modelDescription.xml".into(),
            (model.model_description)().into_bytes(),
            0o644,
        ),
        (
            "documentation/index.html".into(),
            model.documentation().into_bytes(),
            0o644,
        ),
        ("model.png".into(), model.icon.to_vec(), 0o644),
    ]
}

/// Write `path` for `model` with the built library `lib` for `platform`.
pub fn write_fmu(
    path: &Path,
    model: &FmuModel,
    platform: &Platform,
    lib: &Path,
    time: zip::DateTime,
) -> Result<()> {
    let library = std::fs::read(lib).with_context(|| format!("reading {}", lib.display()))?;
    let mut entries = model_entries(model);
    entries.push((platform.fmu_path(model.identifier), library, 0o755));
    write_entries(path, entries, time)
}

/// Write the archive `path` of `entries` (sorted here), through a temporary file.
pub fn write_entries(path: &Path, mut entries: Vec<Entry>, time: zip::DateTime) -> Result<()> {
    entries.sort_by(|a, b| a.0.cmp(&b.0));
    let tmp = path.with_extension("fmu.tmp");
    let file =
        std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let mut dirs: Vec<String> = Vec::new();
    for (name, bytes, mode) in &entries {
        // Directory entries first, in order, so unpackers create them with fixed metadata.
        let mut prefix = String::new();
        for part in name
            .split('/')
            .collect::<Vec<_>>()
            .split_last()
            .map(|x| x.1)
            .unwrap_or(&[])
        {
            prefix.push_str(part);
            prefix.push('/');
            if !dirs.contains(&prefix) {
                let opts = SimpleFileOptions::default()
                    .last_modified_time(time)
                    .unix_permissions(0o755);
                zip.add_directory(prefix.clone(), opts)?;
                dirs.push(prefix.clone());
            }
        }
        let opts = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Deflated)
            .last_modified_time(time)
            .unix_permissions(*mode);
        zip.start_file(name.as_str(), opts)?;
        zip.write_all(bytes)?;
    }
    zip.finish()?;
    std::fs::rename(&tmp, path).with_context(|| format!("renaming to {}", path.display()))?;
    Ok(())
}

/// The file entries of the archive at `path` (directories left out).
pub fn read_entries(path: &Path) -> Result<Vec<Entry>> {
    let file = std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let mut z = zip::ZipArchive::new(file)
        .with_context(|| format!("{} is not a ZIP archive", path.display()))?;
    let mut out = Vec::new();
    for i in 0..z.len() {
        let mut f = z.by_index(i)?;
        if f.is_dir() {
            continue;
        }
        let mut bytes = Vec::new();
        f.read_to_end(&mut bytes)?;
        let mode = f.unix_mode().map_or(0o644, |m| m & 0o777);
        out.push((f.name().to_string(), bytes, mode));
    }
    Ok(out)
}

/// Merge the FMUs `inputs` (one model, built for different platforms) into `out`: every
/// non-binary entry must be the same in all of them (same model description, so the same
/// GUID), and no platform library may come from two inputs with different bytes.
pub fn merge(inputs: &[&Path], out: &Path, time: zip::DateTime) -> Result<()> {
    if inputs.len() < 2 {
        bail!("--merge needs at least two FMUs, got {}", inputs.len());
    }
    let mut merged: BTreeMap<String, (Vec<u8>, u32, &Path)> = BTreeMap::new();
    let mut first_common: Option<(Vec<String>, &Path)> = None;
    for &input in inputs {
        let entries = read_entries(input)?;
        if !entries.iter().any(|e| e.0 == "modelDescription.xml") {
            bail!(
                "{} has no modelDescription.xml: not an FMU",
                input.display()
            );
        }
        let common: Vec<String> = entries
            .iter()
            .filter(|e| !e.0.starts_with("binaries/"))
            .map(|e| e.0.clone())
            .collect();
        match &first_common {
            None => first_common = Some((common, input)),
            Some((names, from)) if *names != common => bail!(
                "{} and {} hold different files outside binaries/ ({names:?} vs {common:?})",
                from.display(),
                input.display()
            ),
            Some(_) => {}
        }
        for (name, bytes, mode) in entries {
            match merged.get(&name) {
                Some((old, _, from)) if *old != bytes => {
                    let what = if name.starts_with("binaries/") {
                        "two builds of the same platform library"
                    } else if name == "modelDescription.xml" {
                        "different model descriptions (another model, interface or version)"
                    } else {
                        "different contents"
                    };
                    bail!(
                        "{name}: {} and {} hold {what}",
                        from.display(),
                        input.display()
                    );
                }
                Some(_) => {}
                None => {
                    merged.insert(name, (bytes, mode, input));
                }
            }
        }
    }
    let entries = merged
        .into_iter()
        .map(|(name, (bytes, mode, _))| (name, bytes, mode))
        .collect();
    write_entries(out, entries, time)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn build(dir: &Path, name: &str, time: zip::DateTime) -> Vec<u8> {
        let lib = dir.join("lib.so");
        std::fs::write(&lib, b"\x7fELF not really a library").unwrap();
        let out = dir.join(name);
        let linux = Platform::of("x86_64-unknown-linux-gnu").unwrap();
        write_fmu(&out, &amsim_fmu_models::MODELS[0], &linux, &lib, time).unwrap();
        std::fs::read(out).unwrap()
    }

    #[test]
    fn archives_are_reproducible_sorted_and_complete() {
        let dir = std::env::temp_dir().join(format!("amsim-xtask-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let t = zip::DateTime::from_date_and_time(2024, 5, 6, 7, 8, 10).unwrap();
        let a = build(&dir, "a.fmu", t);
        let b = build(&dir, "b.fmu", t);
        assert_eq!(a, b, "two builds from the same inputs differ");
        let other = zip::DateTime::from_date_and_time(2025, 1, 1, 0, 0, 0).unwrap();
        assert_ne!(
            a,
            build(&dir, "c.fmu", other),
            "the timestamp is not taken from the input"
        );

        let mut z = zip::ZipArchive::new(std::io::Cursor::new(a)).unwrap();
        let names: Vec<String> = (0..z.len())
            .map(|i| z.by_index(i).unwrap().name().to_string())
            .collect();
        assert_eq!(
            names,
            [
                "binaries/",
                "binaries/linux64/",
                "binaries/linux64/amsim_controller.so",
                "documentation/",
                "documentation/index.html",
                "model.png",
                "modelDescription.xml"
            ]
        );
        let icon = std::io::Read::bytes(z.by_name("model.png").unwrap())
            .collect::<Result<Vec<u8>, _>>()
            .unwrap();
        assert!(
            icon.starts_with(b"\x89PNG\r\n\x1a\n"),
            "model.png is not a PNG"
        );
        for i in 0..z.len() {
            let f = z.by_index(i).unwrap();
            assert_eq!(f.last_modified(), Some(t), "{}", f.name());
        }
        let html = std::io::read_to_string(z.by_name("documentation/index.html").unwrap()).unwrap();
        use amsim_fmi2::VariableTable;
        for v in amsim_fmu_models::ControllerFmu::variables() {
            assert!(
                html.contains(&format!("<code>{}</code>", v.name)),
                "{} undocumented",
                v.name
            );
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn platform_builds_merge_into_one_archive() {
        let dir = std::env::temp_dir().join(format!("amsim-xtask-merge-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let t = zip::DateTime::from_date_and_time(2024, 5, 6, 7, 8, 10).unwrap();
        let model = &amsim_fmu_models::MODELS[0];
        let one = |triple: &str, bytes: &[u8], name: &str| {
            let lib = dir.join(format!("{name}.lib"));
            std::fs::write(&lib, bytes).unwrap();
            let out = dir.join(name);
            write_fmu(&out, model, &Platform::of(triple).unwrap(), &lib, t).unwrap();
            out
        };
        let linux = one("x86_64-unknown-linux-gnu", b"\x7fELF linux", "linux.fmu");
        let win = one("x86_64-pc-windows-msvc", b"MZ windows", "win.fmu");
        let mac = one("aarch64-apple-darwin", b"\xcf\xfa mac", "mac.fmu");
        let out = dir.join("all.fmu");
        merge(&[&linux, &win, &mac], &out, t).unwrap();
        let entries = read_entries(&out).unwrap();
        let names: Vec<&str> = entries.iter().map(|e| e.0.as_str()).collect();
        assert_eq!(
            names,
            [
                "binaries/aarch64-darwin/amsim_controller.dylib",
                "binaries/linux64/amsim_controller.so",
                "binaries/win64/amsim_controller.dll",
                "documentation/index.html",
                "model.png",
                "modelDescription.xml"
            ]
        );
        let lib = |n: &str| entries.iter().find(|e| e.0 == n).unwrap().1.clone();
        assert_eq!(lib("binaries/win64/amsim_controller.dll"), b"MZ windows");
        assert_eq!(
            lib("binaries/linux64/amsim_controller.so"),
            b"\x7fELF linux"
        );
        // The merge is reproducible and the same whatever the input order.
        let again = dir.join("again.fmu");
        merge(&[&mac, &win, &linux], &again, t).unwrap();
        assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&again).unwrap());
        // Merging an archive with itself is allowed (identical bytes).
        merge(&[&linux, &linux], &dir.join("same.fmu"), t).unwrap();
        // Two different builds of one platform, or two different models, are refused.
        let linux2 = one("x86_64-unknown-linux-gnu", b"\x7fELF other", "linux2.fmu");
        let e = merge(&[&linux, &linux2], &dir.join("x.fmu"), t).unwrap_err();
        assert!(
            e.to_string()
                .contains("two builds of the same platform library"),
            "{e}"
        );
        let lib = dir.join("p.lib");
        std::fs::write(&lib, b"MZ").unwrap();
        let plant = dir.join("plant.fmu");
        let win_p = Platform::of("x86_64-pc-windows-msvc").unwrap();
        write_fmu(&plant, &amsim_fmu_models::MODELS[1], &win_p, &lib, t).unwrap();
        let e = merge(&[&linux, &plant], &dir.join("y.fmu"), t).unwrap_err();
        assert!(e.to_string().contains("different"), "{e}");
        assert!(merge(&[&linux], &dir.join("z.fmu"), t).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
