//! Recovering the rows of a run whose orchestrator died (SIGKILL, a crash, a power cut of the
//! process): its scratch directory `<out>/.amsim-run-<prefix>/` stays behind with the plant's
//! binary log (the plant node, told by `PR_SET_PDEATHSIG`, flushed it and wrote its report).
//! [`leftovers`] finds such directories (their owner pid, from the prefix, no longer
//! exists), [`recover`] reads them back into the rows the run would have written, and
//! [`Leftover::remove`] deletes the directory once the caller saved them.

use crate::domain::{alive, owner_of};
use crate::error::{IpcError, Result};
use crate::log::read_log;
use crate::node::PlantReport;
use crate::spec::{Mode, Placement, RunSpec, Timing};
use amsim_controller::sample::Sample;
use amsim_controller::ControllerKind;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Start of a run's scratch directory name (followed by its domain prefix without `_`).
pub const SCRATCH_STEM: &str = ".amsim-run-";

/// How long [`recover`] waits for a dead run's plant to finish flushing its log.
pub const PLANT_FLUSH_WAIT: std::time::Duration = std::time::Duration::from_secs(5);

/// The scratch directory of a dead run.
#[derive(Debug, Clone)]
pub struct Leftover {
    /// The directory.
    pub dir: PathBuf,
    /// The domain prefix of the run (`amsim<pid>x…`, without the trailing `_`).
    pub prefix: String,
    /// The pid of its orchestrator (dead).
    pub owner_pid: u32,
}

impl Leftover {
    /// Remove the directory.
    pub fn remove(&self) -> Result<()> {
        std::fs::remove_dir_all(&self.dir)
            .map_err(|e| IpcError::io(format!("removing {}", self.dir.display()), e))
    }
}

/// What `run.json` says about a recovered run.
#[derive(Debug, Clone, Serialize)]
pub struct RecoveredReport {
    /// Always true: these outputs were recovered from a dead run's log, not written by it.
    pub recovered: bool,
    /// The scratch directory they came from (removed after recovery).
    pub recovered_from: PathBuf,
    /// The iceoryx2 prefix of the dead run.
    pub domain_prefix: String,
    /// Its orchestrator's pid.
    pub owner_pid: u32,
    /// The control law.
    pub controller: ControllerKind,
    /// Pacing mode.
    pub mode: Mode,
    /// Timing settings.
    pub timing: Timing,
    /// Placement requested.
    pub placement: Placement,
    /// Rows recovered (whole rows of the log).
    pub rows: u64,
    /// Whether the log ended in a partial row (dropped).
    pub torn_row: bool,
    /// The plant's own report, if it wrote one before it stopped.
    pub plant: Option<PlantReport>,
    /// The imported FMUs the nodes ran.
    pub fmus: crate::spec::NodeFmus,
}

/// A recovered run: its rows and report.
#[derive(Debug, Clone)]
pub struct Recovered {
    /// The rows of the log, as the run would have written them.
    pub rows: Vec<Sample>,
    /// The report (for `run.json`).
    pub report: RecoveredReport,
}

/// The scratch directories in `out_dir` whose orchestrator no longer exists.
pub fn leftovers(out_dir: &Path) -> Vec<Leftover> {
    let mut found: Vec<Leftover> = std::fs::read_dir(out_dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            let prefix = name.strip_prefix(SCRATCH_STEM)?.to_string();
            let owner_pid = owner_of(&prefix)?;
            let dead = owner_pid != std::process::id() && !alive(owner_pid);
            (dead && e.path().is_dir()).then(|| Leftover {
                dir: e.path(),
                prefix,
                owner_pid,
            })
        })
        .collect();
    found.sort_by(|a, b| a.dir.cmp(&b.dir));
    found
}

/// Read a dead run's spec, log and plant report back. Fails if the spec or the log is
/// missing or unreadable (nothing to recover).
pub fn recover(leftover: &Leftover) -> Result<Recovered> {
    let spec = RunSpec::read(&leftover.dir.join("spec.json"))?;
    // The plant may still be flushing (it got SIGTERM when the orchestrator died); its report
    // is the last thing it writes. A plant killed outright never writes one.
    let report_path = leftover.dir.join("plant-report.json");
    let deadline = std::time::Instant::now() + PLANT_FLUSH_WAIT;
    while !report_path.exists() && std::time::Instant::now() < deadline {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let log = leftover.dir.join("plant.log");
    let (rows, torn_row) = read_log(&log)?;
    let plant = std::fs::read_to_string(&report_path)
        .ok()
        .and_then(|t| serde_json::from_str::<PlantReport>(&t).ok());
    let report = RecoveredReport {
        recovered: true,
        recovered_from: leftover.dir.clone(),
        domain_prefix: leftover.prefix.clone(),
        owner_pid: leftover.owner_pid,
        controller: spec.controller,
        mode: spec.mode,
        timing: spec.timing,
        placement: spec.placement,
        rows: rows.len() as u64,
        torn_row,
        plant,
        fmus: spec.fmus,
    };
    Ok(Recovered { rows, report })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_scratch_directories_of_dead_owners_are_leftovers() {
        let out = std::env::temp_dir().join(format!("amsim-ipc-recover-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        // pid 0x7fffffff does not exist (above pid_max); our own pid does.
        let dead = out.join(format!("{SCRATCH_STEM}amsim2147483647xabc0"));
        let live = out.join(format!("{SCRATCH_STEM}amsim{}xabc0", std::process::id()));
        let other = out.join("not-a-run");
        for d in [&dead, &live, &other] {
            std::fs::create_dir_all(d).unwrap();
        }
        let found = leftovers(&out);
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0].dir, dead);
        assert_eq!(found[0].owner_pid, 2_147_483_647);
        // No spec, no log: nothing to recover, and it says so.
        let e = recover(&found[0]).unwrap_err();
        assert!(e.to_string().contains("spec.json"), "{e}");
        found[0].remove().unwrap();
        assert!(!dead.exists());
        std::fs::remove_dir_all(out).unwrap();
    }
}
