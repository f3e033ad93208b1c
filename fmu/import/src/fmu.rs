//! An FMU on disk made usable: unpacked into a temporary directory (removed when the [`Fmu`]
//! is dropped), its description parsed and its `binaries/linux64` library loaded.

use crate::api::Api;
use crate::description::ModelDescription;
use crate::error::ImportError;
use std::path::{Path, PathBuf};

/// The FMI 2.0 platform folder of this build.
pub const PLATFORM: &str = "linux64";

/// An unpacked, loaded FMU. Instances ([`crate::Instance`]) borrow it.
#[derive(Debug)]
pub struct Fmu {
    /// The `.fmu` file.
    path: PathBuf,
    /// The parsed description.
    description: ModelDescription,
    /// The resolved functions (valid while `_library` is loaded).
    api: Api,
    /// The loaded library; dropped before the directory.
    _library: libloading::Library,
    /// The unpacked archive.
    dir: tempfile::TempDir,
}

impl Fmu {
    /// Unpack the FMU at `path` (into the system's temporary directory), parse its
    /// description and load its linux64 library.
    pub fn open(path: &Path) -> Result<Self, ImportError> {
        Self::open_in(path, &std::env::temp_dir())
    }

    /// [`Self::open`], unpacking into a new directory under `parent` (e.g. a run's scratch
    /// directory, removed by whoever owns it even if this process is killed).
    pub fn open_in(path: &Path, parent: &Path) -> Result<Self, ImportError> {
        let file = std::fs::File::open(path).map_err(|source| ImportError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let not_fmu = |reason: String| ImportError::NotAnFmu {
            path: path.to_path_buf(),
            reason,
        };
        let mut zip =
            zip::ZipArchive::new(file).map_err(|e| not_fmu(format!("not a zip archive ({e})")))?;
        if zip.index_for_name("modelDescription.xml").is_none() {
            return Err(not_fmu("the archive has no modelDescription.xml".into()));
        }
        let dir = tempfile::Builder::new()
            .prefix("amsim-fmu-")
            .tempdir_in(parent)
            .map_err(|e| ImportError::Unpack {
                path: path.to_path_buf(),
                reason: format!("cannot create a temporary directory: {e}"),
            })?;
        zip.extract(dir.path()).map_err(|e| ImportError::Unpack {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        let xml =
            std::fs::read_to_string(dir.path().join("modelDescription.xml")).map_err(|e| {
                ImportError::Description {
                    path: path.to_path_buf(),
                    reason: e.to_string(),
                }
            })?;
        let description = ModelDescription::parse(path, &xml)?;
        let id = &description.co_simulation.model_identifier;
        let rel = format!("binaries/{PLATFORM}/{id}.so");
        let lib_path = dir.path().join(&rel);
        if !lib_path.is_file() {
            let found: Vec<String> = std::fs::read_dir(dir.path().join("binaries"))
                .map(|rd| {
                    rd.filter_map(|e| e.ok())
                        .map(|e| e.file_name().to_string_lossy().into_owned())
                        .collect()
                })
                .unwrap_or_default();
            return Err(ImportError::NoBinary {
                path: path.to_path_buf(),
                model: description.model_name.clone(),
                expected: rel,
                found: if found.is_empty() {
                    "no binaries/ folder".into()
                } else {
                    let mut f = found;
                    f.sort();
                    format!("binaries/{{{}}}", f.join(", "))
                },
            });
        }
        let library = load(&lib_path, &description.model_name)?;
        let api = Api::resolve(&library, &description.model_name)?;
        Ok(Self {
            path: path.to_path_buf(),
            description,
            api,
            _library: library,
            dir,
        })
    }

    /// The `.fmu` file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The description.
    pub fn description(&self) -> &ModelDescription {
        &self.description
    }

    /// `modelName`.
    pub fn model_name(&self) -> &str {
        &self.description.model_name
    }

    /// The functions.
    pub(crate) fn api(&self) -> &Api {
        &self.api
    }

    /// The `file://` URI of the unpacked `resources/` folder.
    pub fn resource_uri(&self) -> String {
        format!("file://{}/resources/", self.dir.path().display())
    }
}

/// Load the library with its symbols local (`RTLD_LOCAL`, so two FMUs never see each
/// other's). A library that calls the Python C API without linking libpython (an FMU exported
/// by `pythonfmu`, which expects its host to provide the interpreter) gets libpython loaded
/// first with `RTLD_GLOBAL`: the one of `$AMSIM_FMU_PYTHON`, else of `python3` on `PATH`.
fn load(lib_path: &Path, model: &str) -> Result<libloading::Library, ImportError> {
    use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};
    let err = |what: String, e: libloading::Error| ImportError::Load {
        model: model.to_string(),
        what,
        reason: e.to_string(),
    };
    let bytes = std::fs::read(lib_path).unwrap_or_default();
    let has = |needle: &[u8]| bytes.windows(needle.len()).any(|w| w == needle);
    if has(b"Py_Initialize") && !has(b"libpython3") {
        load_libpython(model)?;
    }
    // SAFETY: loading a library runs its initialisers; an FMU's library is code the user chose
    // to run, as any FMI importer does.
    let lib = unsafe { Library::open(Some(lib_path), RTLD_NOW | RTLD_LOCAL) }
        .map_err(|e| err(lib_path.display().to_string(), e))?;
    Ok(lib.into())
}

/// Load libpython with `RTLD_GLOBAL` once per process (never unloaded: an interpreter cannot be
/// unloaded safely).
fn load_libpython(model: &str) -> Result<(), ImportError> {
    use libloading::os::unix::{Library, RTLD_GLOBAL, RTLD_NOW};
    static LOADED: std::sync::OnceLock<Result<PathBuf, String>> = std::sync::OnceLock::new();
    let r = LOADED.get_or_init(|| {
        let python = std::env::var_os("AMSIM_FMU_PYTHON").unwrap_or_else(|| "python3".into());
        let out = std::process::Command::new(&python)
            .args([
                "-c",
                "import os, sysconfig as s; print(os.path.join(s.get_config_var('LIBDIR') or '', \
                 s.get_config_var('INSTSONAME') or s.get_config_var('LDLIBRARY') or ''))",
            ])
            .output()
            .map_err(|e| format!("cannot run {}: {e}", python.to_string_lossy()))?;
        let path = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
        if !out.status.success() || !path.is_file() {
            return Err(format!(
                "{} names no shared libpython ({}); set AMSIM_FMU_PYTHON to a Python built \
                 with --enable-shared",
                python.to_string_lossy(),
                path.display()
            ));
        }
        // SAFETY: libpython's initialisers are those of any program embedding Python.
        let lib = unsafe { Library::open(Some(&path), RTLD_NOW | RTLD_GLOBAL) }
            .map_err(|e| format!("cannot load {}: {e}", path.display()))?;
        std::mem::forget(lib);
        tracing::debug!(libpython = %path.display(), "loaded with RTLD_GLOBAL for a Python FMU");
        Ok(path)
    });
    r.as_ref().map(|_| ()).map_err(|reason| ImportError::Load {
        model: model.to_string(),
        what: "libpython (the FMU calls the Python C API and expects its host to provide it)"
            .into(),
        reason: reason.clone(),
    })
}
