//! [`ModelError`]: why a model call failed, typed from the model to the export layer, which
//! turns it into the call's status ([`ModelError::step_status`]) and one logged message
//! ([`message`]: the error and its `source` chain).

use crate::snapshot::EnvelopeError;
use crate::types::Fmi2Status;

/// A boxed cause kept as the `source` of a [`ModelError`].
pub type BoxError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// Why a call into a model failed. Every variant but [`ModelError::Diverged`] makes the call
/// return `fmi2Error`; a divergence in `fmi2DoStep` returns `fmi2Discard` (FMI 2.0 §4.2.3).
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// One parameter has a value the model cannot use.
    #[error("parameter {name}: {reason}")]
    Parameter {
        /// The parameter as the importer set it (`name` or `name=value`).
        name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The parameters together do not describe a valid model: the model's own validator says
    /// why (`source`).
    #[error("the parameters do not describe a valid model")]
    Configuration {
        /// The validator's error.
        #[source]
        source: BoxError,
    },
    /// The experiment's start time is not on the model's time grid.
    #[error(
        "start time {start} s is not a whole number of sample periods simulation.h = {period} s"
    )]
    StartTime {
        /// The start time, s.
        start: f64,
        /// The model's period, s.
        period: f64,
    },
    /// The model was used before `fmi2EnterInitializationMode` built it.
    #[error("the {model} is not initialized")]
    NotInitialized {
        /// Which model (for the message).
        model: &'static str,
    },
    /// `fmi2DoStep` at a communication point other than the model's time (nothing changed).
    #[error("currentCommunicationPoint {got} s is not the {model}'s time {expected} s (sample {sample})")]
    CommunicationPoint {
        /// Which model.
        model: &'static str,
        /// The communication point asked for, s.
        got: f64,
        /// The model's time, s.
        expected: f64,
        /// The model's sample index.
        sample: u64,
    },
    /// `fmi2DoStep` with a step size the model does not take (nothing changed).
    #[error("communicationStepSize {got} s {rule}")]
    StepSize {
        /// The step size asked for, s.
        got: f64,
        /// The rule it breaks, e.g. "is not a whole number of periods simulation.h = 0.001 s".
        rule: String,
    },
    /// The model's state or output became non-finite. The model stays at its last finite state,
    /// at time `t`; from `fmi2DoStep` this is `fmi2Discard` and the slave asks to terminate.
    #[error("{what}; the state is kept at t = {t} s")]
    Diverged {
        /// What diverged, and where.
        what: String,
        /// Time of the last finite state, s.
        t: f64,
        /// The detector's own error, if it has one.
        #[source]
        source: Option<BoxError>,
    },
    /// A non-finite value where the model needs a finite one (an output computed from the
    /// inputs, e.g.).
    #[error("{what}")]
    NonFinite {
        /// Which value, and its context.
        what: String,
    },
    /// A value reference that the parameter store does not hold.
    #[error("value reference {vr} is not a stored parameter")]
    NotAParameter {
        /// The value reference.
        vr: u32,
    },
    /// A saved FMU state that does not fit this model.
    #[error("the FMU state does not fit this FMU: {reason}")]
    State {
        /// Why.
        reason: String,
    },
    /// A serialized state of an earlier interface version that could not be upgraded.
    #[error("serialized FMU state of the earlier interface {guid} cannot be upgraded")]
    Upgrade {
        /// The earlier GUID.
        guid: &'static str,
        /// Why (a payload that does not decode, or no upgrade for that version).
        #[source]
        source: EnvelopeError,
    },
}

impl ModelError {
    /// The status `fmi2DoStep` returns for this error: `fmi2Discard` for a divergence,
    /// `fmi2Error` otherwise.
    pub fn step_status(&self) -> Fmi2Status {
        match self {
            Self::Diverged { .. } => Fmi2Status::Discard,
            _ => Fmi2Status::Error,
        }
    }
}

/// `e` and every `source` below it, joined by `": "` (the text logged for an error).
pub fn message(e: &(dyn std::error::Error + 'static)) -> String {
    let mut out = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        out.push_str(": ");
        out.push_str(&c.to_string());
        cause = c.source();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("outer")]
    struct Outer(#[source] Inner);

    #[derive(Debug, thiserror::Error)]
    #[error("inner")]
    struct Inner;

    #[test]
    fn the_message_carries_the_whole_source_chain() {
        let e = ModelError::Configuration {
            source: Box::new(Outer(Inner)),
        };
        assert_eq!(
            message(&e),
            "the parameters do not describe a valid model: outer: inner"
        );
        assert_eq!(e.step_status(), Fmi2Status::Error);
        let d = ModelError::Diverged {
            what: "x".into(),
            t: 1.5,
            source: None,
        };
        assert_eq!(message(&d), "x; the state is kept at t = 1.5 s");
        assert_eq!(d.step_status(), Fmi2Status::Discard);
    }
}
