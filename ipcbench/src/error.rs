//! The errors of the benchmark library.

use std::path::PathBuf;

/// Result with a [`BenchError`].
pub type Result<T, E = BenchError> = std::result::Result<T, E>;

/// Why a benchmark case, the echo side or an output writer failed.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// An iceoryx2 call failed (`what` names the call, `message` is iceoryx2's error).
    #[error("iceoryx2: {what}: {message}")]
    Iceoryx {
        /// The operation that failed.
        what: String,
        /// iceoryx2's error, formatted.
        message: String,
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
    /// A plot could not be drawn.
    #[error("cannot draw {}: {message}", path.display())]
    Plot {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

impl BenchError {
    /// An iceoryx2 error.
    pub fn ice(what: impl Into<String>, e: impl std::fmt::Debug) -> Self {
        Self::Iceoryx {
            what: what.into(),
            message: format!("{e:?}"),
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
