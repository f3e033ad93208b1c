//! The errors of the IPC layer: one enum for nodes and the orchestrator, each variant keeping
//! its typed cause (`#[source]`) where there is one.

use crate::role::Role;

/// The cause of an [`IpcError::Iceoryx`]: iceoryx2's own (`Copy`) error value, boxed.
pub type IceoryxCause = Box<dyn std::error::Error + Send + Sync + 'static>;

/// Everything that can go wrong in a node or the orchestrator.
#[derive(Debug, thiserror::Error)]
pub enum IpcError {
    /// An iceoryx2 call failed (node, service or port creation, send, receive, wait, names).
    #[error("iceoryx2: {what}: {source}")]
    Iceoryx {
        /// What was being done.
        what: String,
        /// iceoryx2's error (downcast it to the iceoryx2 type to branch on it).
        #[source]
        source: IceoryxCause,
    },
    /// A file or process operation failed.
    #[error("{what}: {source}")]
    Io {
        /// What was being done.
        what: String,
        /// Cause.
        #[source]
        source: std::io::Error,
    },
    /// A JSON document of the run (the spec, the plant's report) could not be read or written.
    #[error("{what}: {source}")]
    Json {
        /// What was being done.
        what: String,
        /// Cause.
        #[source]
        source: serde_json::Error,
    },
    /// The run's scenario does not parse (as written into the run spec).
    #[error("the scenario of the run: {source}")]
    Scenario {
        /// Cause.
        #[source]
        source: amsim_controller::ScenarioError,
    },
    /// The node's imported FMU does not open or wire (docs/fmu-import.md).
    #[error(transparent)]
    FmuPrepare(Box<amsim_fmu_cosim::PrepareError>),
    /// A call into the node's imported FMU failed (the message names the FMU and the call).
    #[error(transparent)]
    FmuCall(Box<amsim_fmu_import::ImportError>),
    /// A run specification is invalid (what is wrong, for people).
    #[error("invalid run specification: {0}")]
    Spec(String),
    /// A node's command line is not `node <role> --spec FILE`.
    #[error("usage: node {{plant|observer|controller}} --spec FILE ({0})")]
    Usage(String),
    /// The upstream node of this node sent nothing within the watchdog time.
    #[error("{role}: watchdog: no {waiting_for} for {timeout_ms} ms (after sample {after})")]
    Watchdog {
        /// The node that noticed.
        role: Role,
        /// What it was waiting for.
        waiting_for: &'static str,
        /// The watchdog time, ms.
        timeout_ms: u64,
        /// Samples completed before the silence.
        after: u64,
    },
    /// A message broke the protocol (wrong layout version, or in lockstep a sample index that
    /// is not the one under way): the receiving node stops rather than misread it.
    #[error("{role}: rejected a message from the {from}: {what}")]
    Protocol {
        /// The node that received it.
        role: Role,
        /// The node that sent it (to blame).
        from: Role,
        /// What is wrong.
        what: String,
    },
    /// A named domain is already in use by a live `amsim run`.
    #[error("domain `{name}` is in use by amsim run pid {pid} (output directory {out}); stop it or choose another --domain")]
    DomainInUse {
        /// The domain name.
        name: String,
        /// The running orchestrator.
        pid: u32,
        /// Its output directory (where its domain.json is).
        out: String,
    },
    /// The external process of a role did not join in time, or joined wrongly.
    #[error("external {role}: {why}")]
    External {
        /// The external role.
        role: Role,
        /// What happened.
        why: String,
    },
    /// Fewer telemetry taps than asked for attached in time.
    #[error(
        "--wait-for-taps {wanted}: {got} tap(s) attached to amsim/telemetry within {timeout_ms} ms"
    )]
    Taps {
        /// Taps asked for.
        wanted: usize,
        /// Taps attached.
        got: usize,
        /// How long the orchestrator waited, ms.
        timeout_ms: u64,
    },
    /// Orchestrator side of the handshake: a node did not report ready in time.
    #[error("handshake: node `{role}` not ready after {timeout_ms} ms")]
    Handshake {
        /// The node that was not ready.
        role: Role,
        /// How long the orchestrator waited, ms.
        timeout_ms: u64,
    },
    /// Node side of the handshake: the orchestrator did not say go in time.
    #[error("{role}: no go from the orchestrator within {timeout_ms} ms")]
    NoGo {
        /// The node that waited.
        role: Role,
        /// How long it waited, ms.
        timeout_ms: u64,
    },
    /// The node was told to stop (by the orchestrator or a signal) before the run was complete.
    #[error("{role}: stopped on request after sample {after}")]
    Stopped {
        /// The node.
        role: Role,
        /// Samples completed.
        after: u64,
    },
    /// The hub process (the orchestrator's iceoryx2 side) crashed, hung or failed: the run's
    /// shared memory is unusable (e.g. corrupted by another process).
    #[error("the run's shared memory became unusable: {why}")]
    HubLost {
        /// What happened to the hub.
        why: String,
    },
    /// The orchestrator itself panicked (a bug); the scratch directory was kept if it held rows.
    #[error("internal error in the orchestrator: {0}")]
    Panicked(String),
    /// A log file is not a valid amsim binary log.
    #[error("{path}: not an amsim plant log ({reason})")]
    Log {
        /// File.
        path: String,
        /// What is wrong.
        reason: String,
    },
}

impl IpcError {
    /// Wrap an iceoryx2 error `source` met while doing `what`.
    pub fn ice(
        what: impl Into<String>,
        source: impl std::error::Error + Send + Sync + 'static,
    ) -> Self {
        Self::Iceoryx {
            what: what.into(),
            source: Box::new(source),
        }
    }

    /// Wrap an I/O error.
    pub fn io(what: impl Into<String>, source: std::io::Error) -> Self {
        Self::Io {
            what: what.into(),
            source,
        }
    }

    /// Wrap a JSON error.
    pub fn json(what: impl Into<String>, source: serde_json::Error) -> Self {
        Self::Json {
            what: what.into(),
            source,
        }
    }
}

/// Result with [`IpcError`].
pub type Result<T> = std::result::Result<T, IpcError>;

impl From<amsim_fmu_cosim::PrepareError> for IpcError {
    fn from(e: amsim_fmu_cosim::PrepareError) -> Self {
        Self::FmuPrepare(Box::new(e))
    }
}

impl From<amsim_fmu_import::ImportError> for IpcError {
    fn from(e: amsim_fmu_import::ImportError) -> Self {
        Self::FmuCall(Box::new(e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use iceoryx2::prelude::{NodeName, SemanticStringError};

    #[test]
    fn an_iceoryx_error_keeps_its_typed_cause() {
        let long = "n".repeat(NodeName::max_len() + 1);
        let cause = NodeName::new(&long).expect_err("an over-long node name is refused");
        let e = IpcError::ice("node name", cause);
        let source = std::error::Error::source(&e).expect("a source");
        assert_eq!(
            source.downcast_ref::<SemanticStringError>(),
            Some(&cause),
            "{e}"
        );
        assert!(e.to_string().starts_with("iceoryx2: node name: "), "{e}");
    }
}
