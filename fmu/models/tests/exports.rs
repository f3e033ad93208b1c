//! Every shared library of [`MODELS`] exports all 34 `fmi2*` functions (one missing symbol
//! makes fmpy fail to load and libcosim crash) and reports the FMI version and platform; the
//! list and the `fmu/export/*` crates agree.

mod support;

use amsim_fmi2::export::FUNCTIONS;
use amsim_fmu_models::MODELS;
use fmi::traits::FmiImport;
use std::ffi::{c_char, CStr};

#[test]
fn every_fmi2_function_is_exported_by_every_library() {
    for name in MODELS.iter().map(|m| m.identifier) {
        let fmu = support::Fmu::load(name);
        let path = fmu
            .import
            .archive_path()
            .join(fmu.import.shared_lib_path(name).expect("library path"));
        // SAFETY: loading our own FMU library, which has no initialisers with preconditions.
        let lib = unsafe { libloading::Library::new(&path) }.expect("dlopen");
        for f in FUNCTIONS {
            // SAFETY: only the symbol's presence is checked here.
            let sym = unsafe { lib.get::<*const ()>(f.as_bytes()) };
            assert!(sym.is_ok(), "{name}: {f} is not exported");
        }
        // SAFETY: both take no arguments and return a static C string.
        unsafe {
            let version = lib
                .get::<unsafe extern "C" fn() -> *const c_char>(b"fmi2GetVersion")
                .unwrap();
            assert_eq!(CStr::from_ptr(version()).to_str().unwrap(), "2.0");
            let platform = lib
                .get::<unsafe extern "C" fn() -> *const c_char>(b"fmi2GetTypesPlatform")
                .unwrap();
            assert_eq!(CStr::from_ptr(platform()).to_str().unwrap(), "default");
        }
    }
}

/// `fmu/export/<folder>/` holds exactly one cdylib crate per entry of [`MODELS`], named as the
/// entry says and exporting that model (so a new folder without an entry, or an entry without
/// its folder, fails here instead of being silently left out of `cargo xtask fmu`).
#[test]
fn the_model_list_and_the_export_crates_agree() {
    let export = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../export");
    let mut folders: Vec<String> = std::fs::read_dir(&export)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.path().join("Cargo.toml").is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    folders.sort();
    let mut listed: Vec<String> = MODELS.iter().map(|m| m.folder.to_string()).collect();
    listed.sort();
    assert_eq!(folders, listed, "fmu/export/* and MODELS differ");
    for m in MODELS {
        let dir = export.join(m.folder);
        let manifest: toml::Table =
            toml::from_str(&std::fs::read_to_string(dir.join("Cargo.toml")).unwrap()).unwrap();
        assert_eq!(
            manifest["package"]["name"].as_str(),
            Some(m.package),
            "{}",
            m.folder
        );
        let lib = std::fs::read_to_string(dir.join("src/lib.rs")).unwrap();
        let model = m.identifier.trim_start_matches("amsim_");
        assert!(
            lib.contains("export_fmi2!(") && lib.to_lowercase().contains(&format!("{model}fmu)")),
            "{}: src/lib.rs does not export the {} model",
            m.folder,
            m.identifier
        );
    }
}
