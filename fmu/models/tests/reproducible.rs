//! Packaging is reproducible with a date: two runs of `cargo xtask fmu` with one
//! `SOURCE_DATE_EPOCH` write byte-identical archives (FMUs and system files) whose model
//! descriptions carry that date as `generationDateAndTime` and whose entries carry it as their
//! timestamp.

mod support;

use std::io::Read;
use std::path::Path;
use std::process::Command;
use support::{repo_root, scratch, target_dir};

const EPOCH: &str = "1704067200"; // 2024-01-01T00:00:00Z

fn package(out: &Path) {
    let build = target_dir().join("fmu-build");
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = Command::new(cargo)
        .current_dir(repo_root())
        .args(["run", "--quiet", "--package", "xtask", "--target-dir"])
        .arg(&build)
        .args(["--", "fmu", "--out"])
        .arg(out)
        .arg("--target-dir")
        .arg(&build)
        .env_remove("CARGO_TARGET_DIR")
        .env("SOURCE_DATE_EPOCH", EPOCH)
        .status()
        .expect("running cargo xtask fmu");
    assert!(status.success(), "cargo xtask fmu failed: {status}");
}

#[test]
fn two_packagings_with_one_source_date_epoch_are_byte_identical() {
    let (a, b) = (scratch("reproducible-a"), scratch("reproducible-b"));
    package(&a);
    package(&b);
    let mut names: Vec<String> = std::fs::read_dir(&a)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert!(
        names.contains(&"amsim_controller.fmu".to_string()),
        "{names:?}"
    );
    for name in &names {
        let (x, y) = (
            std::fs::read(a.join(name)).unwrap(),
            std::fs::read(b.join(name)).unwrap(),
        );
        assert!(x == y, "{name} differs between two packagings");
    }
    for m in amsim_fmu_models::MODELS {
        let file = std::fs::File::open(a.join(format!("{}.fmu", m.identifier))).unwrap();
        let mut z = zip::ZipArchive::new(file).unwrap();
        let mut xml = String::new();
        z.by_name("modelDescription.xml")
            .unwrap()
            .read_to_string(&mut xml)
            .unwrap();
        assert!(
            xml.contains(r#"generationDateAndTime="2024-01-01T00:00:00Z""#),
            "{}: no date from SOURCE_DATE_EPOCH",
            m.identifier
        );
        let entry = z.by_name("model.png").unwrap();
        let t = entry.last_modified().unwrap();
        assert_eq!(
            (t.year(), t.month(), t.day()),
            (2024, 1, 1),
            "{}",
            m.identifier
        );
    }
}
