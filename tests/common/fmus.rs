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

/// A minimal FMI 2.0 CS controller FMU in C, `<dir>/<name>.fmu`: outputs U1 … U4 (all 1.0),
/// no inputs, and `fmi2DoStep` with the C body `do_step` (e.g. `abort();` — as a Rust FMU does
/// when a panic cannot unwind out of `extern "C"` — or `return 3;`, fmi2Error).
pub fn c_controller_fmu(dir: &Path, name: &str, do_step: &str) -> PathBuf {
    c_fmu(dir, name, &[], &["U1", "U2", "U3", "U4"], do_step)
}

/// A minimal FMI 2.0 CS plant FMU in C, `<dir>/<name>.fmu`: inputs U1 … U4, outputs the
/// states `x … r` (all 1.0), and `fmi2DoStep` with the C body `do_step`.
pub fn c_plant_fmu(dir: &Path, name: &str, do_step: &str) -> PathBuf {
    let states = amsim_plant::STATE_NAMES;
    c_fmu(dir, name, &["U1", "U2", "U3", "U4"], &states, do_step)
}

/// A minimal FMI 2.0 CS FMU in C, `<dir>/<name>.fmu`, with Real `inputs` (start 0, ignored)
/// and `outputs` (all 1.0), value references in that order, and `fmi2DoStep` with the C body
/// `do_step`.
fn c_fmu(dir: &Path, name: &str, inputs: &[&str], outputs: &[&str], do_step: &str) -> PathBuf {
    use std::io::Write;
    let c = format!(
        r#"
#include <stdlib.h>
#include <stddef.h>
#include <unistd.h>
typedef void *C;
static int instance;
C fmi2Instantiate(const char *n, int t, const char *g, const char *r, const void *f, int v, int l) {{ return &instance; }}
void fmi2FreeInstance(C c) {{}}
int fmi2SetupExperiment(C c, int a, double b, double s, int d, double e) {{ return 0; }}
int fmi2EnterInitializationMode(C c) {{ return 0; }}
int fmi2ExitInitializationMode(C c) {{ return 0; }}
int fmi2Terminate(C c) {{ return 0; }}
int fmi2SetReal(C c, const unsigned *vr, size_t n, const double *v) {{ return 0; }}
int fmi2GetReal(C c, const unsigned *vr, size_t n, double *v) {{ for (size_t i = 0; i < n; i++) v[i] = 1.0; return 0; }}
int fmi2SetInteger(C c, const unsigned *vr, size_t n, const int *v) {{ return 0; }}
int fmi2GetInteger(C c, const unsigned *vr, size_t n, int *v) {{ return 0; }}
int fmi2SetBoolean(C c, const unsigned *vr, size_t n, const int *v) {{ return 0; }}
int fmi2GetBoolean(C c, const unsigned *vr, size_t n, int *v) {{ return 0; }}
int fmi2SetString(C c, const unsigned *vr, size_t n, const char *const *v) {{ return 0; }}
int fmi2DoStep(C c, double t, double h, int x) {{ {do_step} }}
"#
    );
    let src = dir.join(format!("{name}.c"));
    let lib = dir.join(format!("{name}.so"));
    std::fs::write(&src, c).unwrap();
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let o = Command::new(cc)
        .args(["-shared", "-fPIC", "-o"])
        .arg(&lib)
        .arg(&src)
        .output()
        .expect("a C compiler");
    assert!(
        o.status.success(),
        "cc: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let mut xml = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="{name}" guid="{{0}}">
  <CoSimulation modelIdentifier="{name}" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>"#
    );
    for (i, u) in inputs.iter().enumerate() {
        xml += &format!(
            "\n    <ScalarVariable name=\"{u}\" valueReference=\"{i}\" causality=\"input\" variability=\"continuous\"><Real start=\"0\"/></ScalarVariable>"
        );
    }
    for (i, y) in outputs.iter().enumerate() {
        let vr = inputs.len() + i;
        xml += &format!(
            "\n    <ScalarVariable name=\"{y}\" valueReference=\"{vr}\" causality=\"output\"><Real/></ScalarVariable>"
        );
    }
    xml += "\n  </ModelVariables>\n</fmiModelDescription>\n";
    let fmu_path = dir.join(format!("{name}.fmu"));
    let mut z = zip::ZipWriter::new(std::fs::File::create(&fmu_path).unwrap());
    let opts = zip::write::SimpleFileOptions::default();
    z.start_file("modelDescription.xml", opts).unwrap();
    z.write_all(xml.as_bytes()).unwrap();
    z.start_file(format!("binaries/linux64/{name}.so"), opts)
        .unwrap();
    z.write_all(&std::fs::read(&lib).unwrap()).unwrap();
    z.finish().unwrap();
    fmu_path
}

/// The PD law of tests/fmu_py/pd_controller.py built by pythonfmu (a different exporter) into
/// `<dir>/PdController.fmu`.
pub fn pythonfmu_pd(dir: &Path) -> PathBuf {
    let py = python();
    let src = repo_root().join("tests/fmu_py/pd_controller.py");
    let o = Command::new(py.parent().unwrap().join("pythonfmu"))
        .args(["build", "-f"])
        .arg(&src)
        .arg("-d")
        .arg(dir)
        .current_dir(dir)
        .output()
        .expect("pythonfmu runs");
    assert!(
        o.status.success(),
        "pythonfmu build: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    dir.join("PdController.fmu")
}
