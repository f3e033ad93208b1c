//! What a run is: mode, timing, CPU placement — the specification the orchestrator
//! writes to `spec.json` and every node reads.

use crate::domain::Domain;
use crate::error::{IpcError, Result};
use amsim_controller::{ControllerKind, Scenario};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// How the loop is paced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// As fast as possible; each sample waits for its predecessor; bit-identical to the
    /// in-process loop.
    Lockstep,
    /// The plant is the clock (absolute deadlines); late commands are not waited for.
    Realtime,
}

impl Mode {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Lockstep => "lockstep",
            Mode::Realtime => "realtime",
        }
    }
}

/// Realtime pacing and watchdog times, ns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Timing {
    /// Wall-clock period of one sample in realtime mode, ns (default 1 ms = 1 kHz).
    pub period_ns: u64,
    /// How long after a sample's release the plant waits for its command, ns
    /// (default half a period).
    pub deadline_ns: u64,
    /// Silence after which a node declares its upstream dead, ns (1 s lockstep, 100 ms
    /// realtime by default).
    pub watchdog_ns: u64,
}

impl Timing {
    /// The defaults of `mode`.
    pub fn default_for(mode: Mode) -> Self {
        Self {
            period_ns: 1_000_000,
            deadline_ns: 500_000,
            watchdog_ns: match mode {
                Mode::Lockstep => 1_000_000_000,
                Mode::Realtime => 100_000_000,
            },
        }
    }
}

/// Per-role CPU placement and scheduling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Placement {
    /// CPU of each role (indexed by [`crate::role::Role::index`]), `None` = let the scheduler decide.
    pub cpu: [Option<usize>; 3],
    /// SCHED_FIFO priority for the nodes, if requested.
    pub fifo: Option<i32>,
}

/// Everything a node needs to know about its run (written by the orchestrator as JSON).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunSpec {
    /// The iceoryx2 domain of the run.
    pub domain: Domain,
    /// Pacing mode.
    pub mode: Mode,
    /// The control law.
    pub controller: ControllerKind,
    /// Timing.
    pub timing: Timing,
    /// CPU placement.
    pub placement: Placement,
    /// The scenario, as complete TOML (parsed back by each node).
    pub scenario_toml: String,
    /// Where the plant writes its binary log.
    pub log_path: PathBuf,
    /// Where the plant writes its timing report (JSON).
    pub report_path: PathBuf,
}

impl RunSpec {
    /// The scenario of the run. Fails if it does not parse.
    pub fn scenario(&self) -> Result<Scenario> {
        Scenario::parse(&self.scenario_toml, "<run spec>", &[])
            .map_err(|source| IpcError::Scenario { source })
    }

    /// Read a spec written by [`RunSpec::write`].
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| IpcError::io(format!("reading {}", path.display()), e))?;
        serde_json::from_str(&text).map_err(|e| IpcError::json(format!("{}", path.display()), e))
    }

    /// Write as JSON to `path`.
    pub fn write(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| IpcError::json("serializing the run spec", e))?;
        std::fs::write(path, text)
            .map_err(|e| IpcError::io(format!("writing {}", path.display()), e))
    }
}

/// `scenario` as the TOML of [`RunSpec::scenario_toml`], checked to read back to the same
/// scenario (every node parses it).
pub fn scenario_toml(scenario: &Scenario) -> Result<String> {
    let text = scenario.to_toml();
    let reparsed = Scenario::parse(&text, "<run spec>", &[])
        .map_err(|e| IpcError::Spec(format!("the scenario does not survive TOML: {e}")))?;
    if &reparsed != scenario {
        return Err(IpcError::Spec(
            "the scenario changes when written as TOML and read back".into(),
        ));
    }
    Ok(text)
}
