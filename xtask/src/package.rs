//! Writing one `.fmu`: `modelDescription.xml` and `documentation/index.html` generated from the
//! model's variable table, the shared library as `binaries/linux64/<modelIdentifier>.so`, all in
//! sorted order with fixed timestamps and permissions (byte-for-byte reproducible).

use amsim_fmu_models::FmuModel;
use anyhow::{Context, Result};
use std::io::Write;
use std::path::Path;
use zip::write::SimpleFileOptions;
use zip::CompressionMethod;

/// Write `path` for `model` with the built library `lib`.
pub fn write_fmu(path: &Path, model: &FmuModel, lib: &Path, time: zip::DateTime) -> Result<()> {
    let library = std::fs::read(lib).with_context(|| format!("reading {}", lib.display()))?;
    let mut entries: Vec<(String, Vec<u8>, u32)> = vec![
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
        (
            format!("binaries/linux64/{}.so", model.identifier),
            library,
            0o755,
        ),
    ];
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

#[cfg(test)]
mod tests {
    use super::*;

    fn build(dir: &Path, name: &str, time: zip::DateTime) -> Vec<u8> {
        let lib = dir.join("lib.so");
        std::fs::write(&lib, b"\x7fELF not really a library").unwrap();
        let out = dir.join(name);
        write_fmu(&out, &amsim_fmu_models::MODELS[0], &lib, time).unwrap();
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
                "modelDescription.xml"
            ]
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
}
