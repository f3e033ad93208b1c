//! The errors of preparing an FMU for the loop and of running it.

use amsim_controller::Divergence;
use amsim_fmu_import::wiring::WiringError;
use amsim_fmu_import::ImportError;
use std::path::PathBuf;

/// Why an FMU cannot be used as a side of the loop (before anything runs).
#[derive(Debug, thiserror::Error)]
pub enum PrepareError {
    /// The FMU does not open (not an FMU, wrong FMI version, no linux64 binary, ...).
    #[error(transparent)]
    Import(#[from] ImportError),
    /// Its variables do not wire to amsim's signals (every problem listed).
    #[error("{role} FMU {}: {wiring}", path.display())]
    Wiring {
        /// `controller` or `plant`.
        role: &'static str,
        /// The `.fmu` file.
        path: PathBuf,
        /// The problems.
        wiring: WiringError,
    },
}

/// Why a run stopped before its end.
#[derive(Debug, thiserror::Error)]
pub enum Stop {
    /// The state or the command became non-finite.
    #[error(transparent)]
    Diverged(#[from] Divergence),
    /// An FMU call failed.
    #[error("{0}")]
    Fmu(#[from] ImportError),
}
