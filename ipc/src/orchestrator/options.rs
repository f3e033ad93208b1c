//! What to run (`RunOptions`) and the orchestrator's fixed timing.

use crate::role::Role;
use crate::spec::{Envelope, Mode, NodeFmus, Placement, Timing};
use amsim_controller::{ControllerKind, Scenario};
use std::path::PathBuf;
use std::time::Duration;

/// How often the orchestrator looks at its children.
pub const POLL: Duration = Duration::from_millis(2);
/// How long stopped nodes get to exit before they are killed.
pub const STOP_GRACE: Duration = Duration::from_secs(3);

/// What to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Pacing mode.
    pub mode: Mode,
    /// The control law.
    pub controller: ControllerKind,
    /// The scenario.
    pub scenario: Scenario,
    /// Where the run's scratch files go (a subdirectory is created and removed).
    pub out_dir: PathBuf,
    /// Timing (realtime period, deadline, watchdog).
    pub timing: Timing,
    /// CPU placement and scheduling of the nodes.
    pub placement: Placement,
    /// The executable that runs a node as `<exe> node <role> --spec <file>`.
    pub exe: PathBuf,
    /// How long the nodes get to become ready.
    pub handshake_timeout: Duration,
    /// The run as an open service: named domain, external role, taps.
    pub service: ServiceOptions,
    /// The commands the plant accepts; `None`: [`Envelope::default_for`] the scenario.
    pub envelope: Option<Envelope>,
    /// Imported FMUs the controller and plant nodes run (`--controller-fmu`, `--plant-fmu`).
    pub fmus: NodeFmus,
}

/// How outside processes join a run (docs/ipc-protocol.md).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceOptions {
    /// `--domain NAME`: a named domain (`amsim-NAME_`); `None`: a unique one.
    pub domain: Option<String>,
    /// `--external ROLE`: this role is played by an outside process (not spawned).
    pub external: Option<Role>,
    /// How long the external process (and the taps) get to join.
    pub join_timeout: Duration,
    /// `--wait-for-taps N`: do not say go before N subscribers are on `amsim/telemetry`.
    pub wait_for_taps: usize,
}

impl Default for ServiceOptions {
    fn default() -> Self {
        Self {
            domain: None,
            external: None,
            join_timeout: DEFAULT_JOIN_TIMEOUT,
            wait_for_taps: 0,
        }
    }
}

/// How long an external role and the taps get to join by default.
pub const DEFAULT_JOIN_TIMEOUT: Duration = Duration::from_secs(30);
