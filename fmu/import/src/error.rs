//! The importer's errors: each names the FMU (its file or `modelName`) and what failed.

use amsim_fmi2::types::Fmi2Status;
use std::path::PathBuf;

/// What can go wrong importing or calling an FMU.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The file could not be read.
    #[error("cannot read FMU {path}: {source}")]
    Read {
        /// The `.fmu` file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not a zip archive holding `modelDescription.xml`.
    #[error("{path} is not an FMU: {reason}")]
    NotAnFmu {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// `modelDescription.xml` is not a valid FMI 2.0 description.
    #[error("{path}: bad modelDescription.xml: {reason}")]
    Description {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// An FMI version other than 2.0.
    #[error(
        "{path}: FMI {version} FMUs are not supported (the importer supports FMI 2.0 \
         Co-Simulation only)"
    )]
    Version {
        /// The file.
        path: PathBuf,
        /// The `fmiVersion` attribute.
        version: String,
    },
    /// No Co-Simulation interface.
    #[error(
        "{path}: FMU `{model}` is Model Exchange only (no <CoSimulation> element); the \
         importer supports FMI 2.0 Co-Simulation FMUs"
    )]
    ModelExchangeOnly {
        /// The file.
        path: PathBuf,
        /// `modelName`.
        model: String,
    },
    /// No library for this platform.
    #[error(
        "{path}: FMU `{model}` has no binary for linux64 (expected {expected}; the archive has {found})"
    )]
    NoBinary {
        /// The file.
        path: PathBuf,
        /// `modelName`.
        model: String,
        /// The path inside the archive that was looked for.
        expected: String,
        /// The platform folders the archive has.
        found: String,
    },
    /// The library could not be loaded or lacks a function.
    #[error("FMU `{model}`: cannot load {what}: {reason}")]
    Load {
        /// `modelName`.
        model: String,
        /// The library or symbol.
        what: String,
        /// The loader's message.
        reason: String,
    },
    /// `fmi2Instantiate` returned NULL.
    #[error("FMU `{model}`: fmi2Instantiate returned NULL{log}")]
    Instantiate {
        /// `modelName`.
        model: String,
        /// The FMU's last logged error, as `: message` (empty if none).
        log: String,
    },
    /// A call returned a status worse than `fmi2Warning`.
    #[error("FMU `{model}`: {call} returned {}{log}", status.name())]
    Call {
        /// `modelName`.
        model: String,
        /// The call, with its argument where useful (`fmi2DoStep(t = 0.5, h = 0.001)`).
        call: String,
        /// The status.
        status: Fmi2Status,
        /// The FMU's last logged error, as `: message` (empty if none).
        log: String,
    },
    /// A value given for a variable does not parse as its type.
    #[error("FMU `{model}`: {name} = `{value}` is not a valid {ty} value")]
    Value {
        /// `modelName`.
        model: String,
        /// The variable.
        name: String,
        /// The value as given.
        value: String,
        /// The variable's type.
        ty: &'static str,
    },
    /// Unpacking into the temporary directory failed.
    #[error("FMU {path}: cannot unpack: {reason}")]
    Unpack {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}
