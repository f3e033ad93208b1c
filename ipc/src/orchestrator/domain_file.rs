//! `DIR/domain.json`: everything an outside process needs to join a run — the iceoryx2
//! prefix and root path, the service names, the layout version and the iceoryx2 version —
//! written (and announced on stderr) once the services exist, before go.

use crate::domain::Domain;
use crate::error::{IpcError, Result};
use crate::payload::LAYOUT_VERSION;
use crate::role::Role;
use crate::services::{
    self, COMMAND, CONTROL_BOARD, ESTIMATE, MEASUREMENT, PROGRESS_BOARD, TELEMETRY,
};
use crate::spec::RunSpec;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The iceoryx2 version amsim is built with (interoperates with the same version only; the
/// Python wheel `iceoryx2==0.10.0` is pinned to match, `ipc/tests/contract.rs` checks
/// Cargo.lock).
pub const ICEORYX2_VERSION: &str = "0.10.0";

/// File name of the domain file in the run's output directory.
pub const DOMAIN_FILE: &str = "domain.json";

/// The contents of `domain.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DomainFile {
    /// The domain name (`--domain`), `null` for a unique domain.
    pub name: Option<String>,
    /// `config.global.prefix`.
    pub prefix: String,
    /// `config.global.root_path` (with a trailing `/`).
    pub root_path: String,
    /// iceoryx2 service type: `ipc`.
    pub service_type: String,
    /// The iceoryx2 version of amsim ([`ICEORYX2_VERSION`]).
    pub iceoryx2_version: String,
    /// [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// The orchestrator's pid.
    pub owner_pid: u32,
    /// `lockstep` or `realtime`.
    pub mode: String,
    /// The role played by an outside process, if any.
    pub external: Option<Role>,
    /// Taps the run waits for before go.
    pub wait_for_taps: usize,
    /// Sample period h, s.
    pub sample_time: f64,
    /// Samples of a complete run (N + 1).
    pub samples: u64,
    /// The node watchdog, ms.
    pub watchdog_ms: u64,
    /// Service names: `measurement`, `estimate`, `command`, `control`, `telemetry`, `progress`,
    /// `status/<role>`, and `<service>/wake` for the three loop services.
    pub services: BTreeMap<String, String>,
    /// The run's scenario as TOML (plant parameters, references).
    pub scenario_toml: String,
    /// The run spec amsim's own nodes read: `amsim node ROLE --spec FILE` plays the external
    /// role with amsim's node (an external amsim plant also writes the log amsim collects).
    #[serde(default)]
    pub spec_file: String,
}

impl DomainFile {
    /// The domain file of the run `spec` (written at `spec_file`) in `domain`.
    pub fn new(
        spec: &RunSpec,
        spec_file: &Path,
        domain: &Domain,
        external: Option<Role>,
        taps: usize,
    ) -> Self {
        let mut services = BTreeMap::new();
        for (key, name) in [
            ("measurement", MEASUREMENT),
            ("estimate", ESTIMATE),
            ("command", COMMAND),
        ] {
            services.insert(key.to_string(), name.to_string());
            services.insert(format!("{key}/wake"), services::wake_name(name));
        }
        services.insert("control".into(), CONTROL_BOARD.into());
        services.insert("telemetry".into(), TELEMETRY.into());
        services.insert("progress".into(), PROGRESS_BOARD.into());
        for r in Role::ALL {
            services.insert(format!("status/{r}"), services::status_name(r));
        }
        let scenario = spec.scenario().ok();
        let mut root_path = domain.root.display().to_string();
        if !root_path.ends_with('/') {
            root_path.push('/');
        }
        Self {
            name: domain.name.clone(),
            prefix: domain.prefix.clone(),
            root_path,
            service_type: "ipc".into(),
            iceoryx2_version: ICEORYX2_VERSION.into(),
            layout_version: LAYOUT_VERSION,
            owner_pid: std::process::id(),
            mode: spec.mode.name().into(),
            external,
            wait_for_taps: taps,
            sample_time: scenario.as_ref().map_or(0.0, |s| s.simulation.h),
            samples: scenario.as_ref().map_or(0, |s| s.intervals() + 1),
            watchdog_ms: spec.timing.watchdog_ns / 1_000_000,
            services,
            scenario_toml: spec.scenario_toml.clone(),
            spec_file: spec_file.display().to_string(),
        }
    }

    /// Write it to `dir/domain.json`.
    pub fn write(&self, dir: &Path) -> Result<PathBuf> {
        let path = dir.join(DOMAIN_FILE);
        self.write_to(&path)?;
        Ok(path)
    }

    /// Write it to `path` (through a temporary file, so a reader never sees half).
    pub fn write_to(&self, path: &Path) -> Result<()> {
        self.write_mode(path, 0o666)
    }

    /// Write it to `path` as [`Self::write_to`] does, owner-only (mode 0600: the copy next to
    /// a named domain's owner file, docs/ipc-protocol.md "Permissions").
    pub fn write_private(&self, path: &Path) -> Result<()> {
        self.write_mode(path, 0o600)
    }

    fn write_mode(&self, path: &Path, mode: u32) -> Result<()> {
        use std::io::Write;
        use std::os::unix::fs::OpenOptionsExt;
        // Unique per write, not only per process: two runs of one process (threads, tests)
        // may write the same directory's domain.json at once.
        static WRITES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let n = WRITES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(format!(".{}-{n}.tmp", std::process::id()));
        let tmp = PathBuf::from(tmp);
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| IpcError::json("serializing domain.json", e))?;
        let _ = std::fs::remove_file(&tmp);
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .mode(mode)
            .open(&tmp)
            .and_then(|mut f| f.write_all((text + "\n").as_bytes()))
            .and_then(|()| std::fs::rename(&tmp, path))
            .map_err(|e| IpcError::io(format!("writing {}", path.display()), e))
    }

    /// The one-line announcement on stderr.
    pub fn announce(&self, path: &Path) -> String {
        let ext = self
            .external
            .map(|r| format!("; waiting for the external {r}"))
            .unwrap_or_default();
        let taps = if self.wait_for_taps > 0 {
            format!("; waiting for {} tap(s)", self.wait_for_taps)
        } else {
            String::new()
        };
        format!(
            "amsim run: domain {} (prefix {}, root {}, layout version {}, iceoryx2 {}) in {}{ext}{taps}",
            self.name.as_deref().unwrap_or("(unique)"),
            self.prefix,
            self.root_path,
            self.layout_version,
            self.iceoryx2_version,
            path.display()
        )
    }
}
