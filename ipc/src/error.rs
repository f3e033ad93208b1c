//! The errors of the IPC layer.

use crate::spec::Role;

/// Everything that can go wrong in a node or the orchestrator.
#[derive(Debug, thiserror::Error)]
pub enum IpcError {
    /// An iceoryx2 call failed (node, service or port creation, send, receive, wait).
    #[error("iceoryx2: {what}: {detail}")]
    Iceoryx {
        /// What was being done.
        what: String,
        /// The iceoryx2 error, formatted.
        detail: String,
    },
    /// A file or process operation failed.
    #[error("{what}: {source}")]
    Io {
        /// What was being done.
        what: String,
        /// Cause.
        source: std::io::Error,
    },
    /// A run or node specification is invalid.
    #[error("invalid run specification: {0}")]
    Spec(String),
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
    /// A node did not become ready in time during the handshake.
    #[error("handshake: node `{role}` not ready after {timeout_ms} ms")]
    Handshake {
        /// The node that was not ready.
        role: Role,
        /// How long the orchestrator waited, ms.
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
    /// Wrap an iceoryx2 error.
    pub fn ice(what: impl Into<String>, e: impl std::fmt::Debug) -> Self {
        Self::Iceoryx {
            what: what.into(),
            detail: format!("{e:?}"),
        }
    }

    /// Wrap an I/O error.
    pub fn io(what: impl Into<String>, source: std::io::Error) -> Self {
        Self::Io {
            what: what.into(),
            source,
        }
    }
}

/// Result with [`IpcError`].
pub type Result<T> = std::result::Result<T, IpcError>;
