//! The errors of the C API (each becomes the handle's last-error string).

/// Everything that can go wrong in a tap.
#[derive(Debug, thiserror::Error)]
pub enum CapiError {
    /// A bad argument (null pointer, not UTF-8, a bad domain name).
    #[error("{0}")]
    Argument(String),
    /// No live run of the domain appeared in time.
    #[error("domain `{name}`: no live run's {file} appeared within {timeout_ms} ms")]
    NoRun {
        /// The domain name.
        name: String,
        /// The info file looked for.
        file: String,
        /// How long it was waited for.
        timeout_ms: u64,
    },
    /// The run's domain file disagrees with this library.
    #[error("{file}: {why}")]
    Incompatible {
        /// The domain file.
        file: String,
        /// What disagrees.
        why: String,
    },
    /// The IPC layer (iceoryx2, names) failed.
    #[error(transparent)]
    Ipc(#[from] amsim_ipc::IpcError),
    /// An iceoryx2 call failed.
    #[error("iceoryx2: {what}: {why}")]
    Iceoryx {
        /// What was being done.
        what: String,
        /// iceoryx2's error.
        why: String,
    },
    /// A row of another layout version arrived.
    #[error("{0}")]
    Layout(String),
    /// The tap was used before `amsim_tap_open` succeeded.
    #[error("the tap is not open (call amsim_tap_open first)")]
    NotOpen,
    /// A Rust panic was caught at the C boundary.
    #[error("internal error (a panic was caught): {0}")]
    Panicked(String),
}

/// Result of the C API's Rust side.
pub type Result<T> = std::result::Result<T, CapiError>;

impl CapiError {
    /// An iceoryx2 failure while doing `what`.
    pub fn ice(what: impl Into<String>, e: impl std::fmt::Debug) -> Self {
        Self::Iceoryx {
            what: what.into(),
            why: format!("{e:?}"),
        }
    }
}
