//! The FMI 2.0 Co-Simulation state machine and, per API function, the states it may be called
//! in (modelled on the Reference FMUs' masks). A call in any other state is rejected with a
//! logged `fmi2Error` and leaves the instance as it was.

use serde::{Deserialize, Serialize};

/// A Co-Simulation slave's life-cycle state (no asynchronous stepping, so no
/// `stepInProgress` / `stepCanceled`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Lifecycle {
    /// After `fmi2Instantiate` or `fmi2Reset`.
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    InitializationMode,
    /// Ready for `fmi2DoStep`.
    StepComplete,
    /// A step returned `fmi2Discard`.
    StepFailed,
    /// After `fmi2Terminate`.
    Terminated,
    /// A call returned `fmi2Error`: only getters, `fmi2SetFMUstate`, `fmi2Reset` and
    /// `fmi2FreeInstance` remain.
    Error,
    /// A call returned `fmi2Fatal` (a panic was caught): only `fmi2FreeInstance` remains.
    Fatal,
}

impl Lifecycle {
    #[inline]
    const fn bit(self) -> u8 {
        match self {
            Self::Instantiated => 1,
            Self::InitializationMode => 1 << 1,
            Self::StepComplete => 1 << 2,
            Self::StepFailed => 1 << 3,
            Self::Terminated => 1 << 4,
            Self::Error => 1 << 5,
            Self::Fatal => 1 << 6,
        }
    }

    /// Whether a function with mask `allowed` may be called now.
    #[inline]
    pub fn permits(self, allowed: Mask) -> bool {
        allowed.0 & self.bit() != 0
    }

    /// The spec's name of the state.
    pub fn name(self) -> &'static str {
        match self {
            Self::Instantiated => "instantiated",
            Self::InitializationMode => "initializationMode",
            Self::StepComplete => "stepComplete",
            Self::StepFailed => "stepFailed",
            Self::Terminated => "terminated",
            Self::Error => "error",
            Self::Fatal => "fatal",
        }
    }

    const ALL: [Self; 7] = [
        Self::Instantiated,
        Self::InitializationMode,
        Self::StepComplete,
        Self::StepFailed,
        Self::Terminated,
        Self::Error,
        Self::Fatal,
    ];
}

/// A set of life-cycle states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mask(u8);

impl Mask {
    const fn of(states: &[Lifecycle]) -> Self {
        let mut m = 0;
        let mut i = 0;
        while i < states.len() {
            m |= states[i].bit();
            i += 1;
        }
        Self(m)
    }

    /// The states of the set, by name, for error messages.
    pub fn names(self) -> String {
        Lifecycle::ALL
            .iter()
            .filter(|s| self.0 & s.bit() != 0)
            .map(|s| s.name())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

use Lifecycle::*;

/// `fmi2SetDebugLogging`.
pub const SET_DEBUG_LOGGING: Mask = Mask::of(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
]);
/// `fmi2FreeInstance`.
pub const FREE_INSTANCE: Mask = Mask::of(&Lifecycle::ALL);
/// `fmi2SetupExperiment`.
pub const SETUP_EXPERIMENT: Mask = Mask::of(&[Instantiated]);
/// `fmi2EnterInitializationMode`.
pub const ENTER_INITIALIZATION_MODE: Mask = Mask::of(&[Instantiated]);
/// `fmi2ExitInitializationMode`.
pub const EXIT_INITIALIZATION_MODE: Mask = Mask::of(&[InitializationMode]);
/// `fmi2Terminate`.
pub const TERMINATE: Mask = Mask::of(&[StepComplete, StepFailed]);
/// `fmi2Reset`.
pub const RESET: Mask = Mask::of(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
]);
/// `fmi2Get{Real,Integer,Boolean,String}`.
pub const GET_VALUES: Mask = Mask::of(&[
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
]);
/// `fmi2Set{Real,Integer,Boolean,String}` (each variable then has its own rule).
pub const SET_VALUES: Mask = Mask::of(&[Instantiated, InitializationMode, StepComplete]);
/// `fmi2GetFMUstate`, `fmi2SerializedFMUstateSize`, `fmi2SerializeFMUstate`.
pub const GET_FMU_STATE: Mask = Mask::of(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
]);
/// `fmi2SetFMUstate`, `fmi2DeSerializeFMUstate` (also from the error state, to recover).
pub const SET_FMU_STATE: Mask = Mask::of(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
]);
/// `fmi2FreeFMUstate`.
pub const FREE_FMU_STATE: Mask = Mask::of(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
]);
/// `fmi2GetDirectionalDerivative`.
pub const GET_DIRECTIONAL_DERIVATIVE: Mask = Mask::of(&[
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
]);
/// `fmi2SetRealInputDerivatives`.
pub const SET_REAL_INPUT_DERIVATIVES: Mask =
    Mask::of(&[Instantiated, InitializationMode, StepComplete]);
/// `fmi2GetRealOutputDerivatives`.
pub const GET_REAL_OUTPUT_DERIVATIVES: Mask =
    Mask::of(&[StepComplete, StepFailed, Terminated, Error]);
/// `fmi2DoStep`.
pub const DO_STEP: Mask = Mask::of(&[StepComplete]);
/// `fmi2CancelStep` (only meaningful while an asynchronous step runs: never here).
pub const CANCEL_STEP: Mask = Mask::of(&[StepComplete, StepFailed]);
/// `fmi2Get*Status`.
pub const GET_STATUS: Mask = Mask::of(&[StepComplete, StepFailed, Terminated]);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn do_step_only_after_initialization() {
        assert!(StepComplete.permits(DO_STEP));
        for s in [Instantiated, InitializationMode, Terminated, Error, Fatal] {
            assert!(!s.permits(DO_STEP), "{s:?}");
        }
    }

    #[test]
    fn fatal_only_allows_free() {
        assert!(Fatal.permits(FREE_INSTANCE));
        for m in [
            RESET,
            GET_VALUES,
            SET_VALUES,
            SET_FMU_STATE,
            SET_DEBUG_LOGGING,
        ] {
            assert!(!Fatal.permits(m));
        }
    }

    #[test]
    fn error_state_can_recover_by_reset_or_set_state() {
        assert!(Error.permits(RESET) && Error.permits(SET_FMU_STATE));
        assert!(!Error.permits(DO_STEP) && !Error.permits(SET_VALUES));
        assert_eq!(DO_STEP.names(), "stepComplete");
    }
}
