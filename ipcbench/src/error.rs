//! The errors of the benchmark library (a case that does not apply is not an error: see
//! [`crate::result::Status::NotApplicable`]).

use std::path::PathBuf;

/// Result with a [`BenchError`].
pub type Result<T, E = BenchError> = std::result::Result<T, E>;

/// Why a benchmark case, the echo side or an output writer failed.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// An iceoryx2 call failed.
    #[error("iceoryx2: {what}: {source}")]
    Iceoryx {
        /// The operation that failed.
        what: String,
        /// iceoryx2's error (downcast it to the iceoryx2 type to branch on it).
        #[source]
        source: amsim_ipc::error::IceoryxCause,
    },
    /// An `amsim-ipc` call failed (domain, services and ports of the chain).
    #[error("{what}: {source}")]
    Ipc {
        /// The operation that failed.
        what: String,
        /// The cause.
        #[source]
        source: amsim_ipc::IpcError,
    },
    /// A socket or pipe operation failed.
    #[error("{what}: {source}")]
    Io {
        /// The operation that failed.
        what: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A message could not be serialized or deserialized with postcard.
    #[error("postcard: {0}")]
    Postcard(#[from] postcard::Error),
    /// The peer did not answer in time (it died, or the machine is overloaded).
    #[error("timed out: {0}")]
    Timeout(String),
    /// The peer sent something that is not a benchmark message, or a reply to another message.
    #[error("protocol: {0}")]
    Protocol(String),
    /// The echo process failed or reported nonsense.
    #[error("echo process: {0}")]
    Echo(String),
    /// A case specification is invalid (e.g. payload smaller than the header).
    #[error("invalid case: {0}")]
    Spec(String),
    /// A JSON document (echo spec or report) could not be read or written.
    #[error("json: {0}")]
    Json(#[from] serde_json::Error),
    /// An output file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

impl BenchError {
    /// An iceoryx2 error `source` met while doing `what`.
    pub fn ice(
        what: impl Into<String>,
        source: impl std::error::Error + Send + Sync + 'static,
    ) -> Self {
        Self::Iceoryx {
            what: what.into(),
            source: Box::new(source),
        }
    }

    /// An `amsim-ipc` error met while doing `what`.
    pub fn ipc(what: impl Into<String>, source: amsim_ipc::IpcError) -> Self {
        Self::Ipc {
            what: what.into(),
            source,
        }
    }

    /// An I/O error.
    pub fn io(what: impl Into<String>, source: std::io::Error) -> Self {
        Self::Io {
            what: what.into(),
            source,
        }
    }
}
