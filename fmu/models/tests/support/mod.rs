//! Shared helpers of the FMU integration tests: locate (or build, once per test binary) the two
//! packaged FMUs, find the venv Python, load FMUs through the `fmi` crate, and run the
//! Gauss-Seidel closed loop of MODEL.md §7 over them.
#![allow(dead_code)]

use amsim_controller::sample::{Sample, COLUMNS, NUM_COLUMNS};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::FmiImport;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, OnceLock};

/// The repository root.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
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

/// A fresh scratch directory under the target directory.
pub fn scratch(name: &str) -> PathBuf {
    let d = target_dir().join("fmu-test").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The directory holding the `.fmu` of every model of `MODELS`: `$AMSIM_FMU_DIR` if set,
/// otherwise built here by `cargo xtask fmu` with a separate target directory (so the nested
/// cargo never waits for the lock of the cargo running the tests).
pub fn fmu_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        if let Some(d) = std::env::var_os("AMSIM_FMU_DIR") {
            let d = PathBuf::from(d);
            for m in amsim_fmu_models::MODELS {
                let f = d.join(format!("{}.fmu", m.identifier));
                assert!(
                    f.is_file(),
                    "AMSIM_FMU_DIR={}: no {}",
                    d.display(),
                    f.display()
                );
            }
            return d;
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

/// Path of one FMU.
pub fn fmu(name: &str) -> PathBuf {
    fmu_dir().join(format!("{name}.fmu"))
}

/// The venv Python with the pinned FMI tools (created by `scripts/python-env.sh` if missing).
pub fn python() -> PathBuf {
    static PY: OnceLock<PathBuf> = OnceLock::new();
    PY.get_or_init(|| {
        let py = repo_root().join(".venv/bin/python");
        if !py.is_file() {
            let status = Command::new("bash")
                .arg(repo_root().join("scripts/python-env.sh"))
                .status()
                .expect("running scripts/python-env.sh");
            assert!(status.success(), "scripts/python-env.sh failed");
        }
        py
    })
    .clone()
}

/// An imported FMU with its value references by name.
pub struct Fmu {
    /// The import (unpacked archive, loaded library).
    pub import: Fmi2Import,
    /// Value reference of every variable.
    pub vr: HashMap<String, u32>,
}

impl Fmu {
    /// Import `name`.fmu.
    pub fn load(name: &str) -> Self {
        let import: Fmi2Import = fmi::import::from_path(fmu(name)).expect("importing the FMU");
        let vr = import
            .model_description()
            .model_variables
            .variables
            .iter()
            .map(|v| (v.name.clone(), v.value_reference))
            .collect();
        Self { import, vr }
    }

    /// Value references of `names`.
    pub fn vrs(&self, names: &[&str]) -> Vec<u32> {
        names.iter().map(|n| self.vr[*n]).collect()
    }

    /// A new instance, initialized with the String parameters `strings` set first.
    pub fn start(&self, name: &str, strings: &[(&str, &str)]) -> InstanceCS {
        let mut inst = self
            .import
            .instantiate_cs(name, false, true)
            .expect("instantiate");
        for (k, v) in strings {
            let c = std::ffi::CString::new(*v).unwrap();
            Common::set_string(&mut inst, &[self.vr[*k]], &[c]).expect("set parameter");
        }
        Common::setup_experiment(&mut inst, None, 0.0, Some(50.0)).unwrap();
        Common::enter_initialization_mode(&mut inst).unwrap();
        Common::exit_initialization_mode(&mut inst).unwrap();
        inst
    }
}

/// Names of the 12 state variables.
pub const STATE: [&str; 12] = [
    "x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r",
];

/// The Gauss-Seidel wiring of one plant and one controller instance.
pub struct Loop {
    /// Plant instance.
    pub plant: InstanceCS,
    /// Controller instance.
    pub ctl: InstanceCS,
    plant_cols: Vec<(usize, u32)>,
    ctl_cols: Vec<(usize, u32)>,
    plant_state_vr: Vec<u32>,
    ctl_state_vr: Vec<u32>,
    ctl_u_vr: Vec<u32>,
    plant_u_vr: Vec<u32>,
    fx: (usize, u32),
    /// Sample period.
    pub h: f64,
    /// Next sample index.
    pub k: u64,
}

impl Loop {
    /// Wire fresh instances of `plant` and `ctl` with law `kind`.
    pub fn new(plant: &Fmu, ctl: &Fmu, kind: &str) -> Self {
        let p = plant.start(&format!("plant_{kind}"), &[]);
        let c = ctl.start(&format!("controller_{kind}"), &[("controller", kind)]);
        Self::wire(plant, ctl, p, c)
    }

    /// Wire existing instances.
    pub fn wire(plant: &Fmu, ctl: &Fmu, p: InstanceCS, c: InstanceCS) -> Self {
        let mut plant_cols = Vec::new();
        let mut ctl_cols = Vec::new();
        let mut fx = (0, 0);
        for (i, col) in COLUMNS.iter().enumerate() {
            if *col == "t" {
                continue;
            }
            if *col == "Fx_thrust" {
                fx = (i, plant.vr[*col]);
            } else if let Some(&vr) = plant.vr.get(*col).filter(|_| !col.starts_with('U')) {
                plant_cols.push((i, vr));
            } else {
                let vr = *ctl
                    .vr
                    .get(*col)
                    .unwrap_or_else(|| panic!("no FMU has column {col}"));
                ctl_cols.push((i, vr));
            }
        }
        Self {
            plant: p,
            ctl: c,
            plant_cols,
            ctl_cols,
            plant_state_vr: plant.vrs(&STATE),
            ctl_state_vr: ctl.vrs(&STATE),
            ctl_u_vr: ctl.vrs(&["U1", "U2", "U3", "U4"]),
            plant_u_vr: plant.vrs(&["U1", "U2", "U3", "U4"]),
            fx,
            h: 0.001,
            k: 0,
        }
    }

    /// Exchange values at the current sample and return its row (no step).
    pub fn exchange(&mut self) -> Sample {
        let mut v = [0.0; NUM_COLUMNS];
        v[0] = self.k as f64 * self.h;
        let mut x = [0.0; 12];
        Common::get_real(&mut self.plant, &self.plant_state_vr, &mut x).unwrap();
        Common::set_real(&mut self.ctl, &self.ctl_state_vr, &x).unwrap();
        let mut u = [0.0; 4];
        Common::get_real(&mut self.ctl, &self.ctl_u_vr, &mut u).unwrap();
        Common::set_real(&mut self.plant, &self.plant_u_vr, &u).unwrap();
        for (cols, inst) in [
            (&self.plant_cols, &mut self.plant),
            (&self.ctl_cols, &mut self.ctl),
        ] {
            let vrs: Vec<u32> = cols.iter().map(|c| c.1).collect();
            let mut out = vec![0.0; vrs.len()];
            Common::get_real(inst, &vrs, &mut out).unwrap();
            for ((i, _), val) in cols.iter().zip(out) {
                v[*i] = val;
            }
        }
        let mut f = [0.0];
        Common::get_real(&mut self.plant, &[self.fx.1], &mut f).unwrap();
        v[self.fx.0] = f[0];
        Sample::from_values(&v)
    }

    /// Step both FMUs from the current sample.
    pub fn step(&mut self) {
        let t = self.k as f64 * self.h;
        CoSimulation::do_step(&self.plant, t, self.h, true).expect("plant step");
        CoSimulation::do_step(&self.ctl, t, self.h, true).expect("controller step");
        self.k += 1;
    }

    /// Rows from the current sample through sample `last` (stepping between them).
    pub fn run_to(&mut self, last: u64) -> Vec<Sample> {
        let mut rows = Vec::new();
        loop {
            rows.push(self.exchange());
            if self.k == last {
                return rows;
            }
            self.step();
        }
    }
}

/// The first difference between two row sets, compared bit for bit.
pub fn first_difference(got: &[Sample], want: &[Sample]) -> Option<String> {
    if got.len() != want.len() {
        return Some(format!("{} rows, expected {}", got.len(), want.len()));
    }
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        for (i, (a, b)) in g.values().iter().zip(w.values()).enumerate() {
            if a.to_bits() != b.to_bits() {
                return Some(format!(
                    "row {k} (t = {}), column {}: FMU {a:?}, in-process {b:?}",
                    w.t, COLUMNS[i]
                ));
            }
        }
    }
    None
}

/// Serialize test-binary-wide use of the process-global logger proxy and similar.
pub fn lock() -> std::sync::MutexGuard<'static, ()> {
    static L: Mutex<()> = Mutex::new(());
    L.lock().unwrap_or_else(|e| e.into_inner())
}
