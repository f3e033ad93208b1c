//! `fmi2DoStep`, the status queries, and the shared body of the unsupported functions.

use super::guard;
use crate::instance::Failure;
use crate::lifecycle::{self as lc, Mask};
use crate::model::{Model, StepError};
use crate::types::*;

/// An unsupported function: logs why and returns `fmi2Error` without changing the instance.
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn unsupported<M: Model>(
    c: Fmi2Component,
    function: &'static str,
    allowed: Mask,
    why: &'static str,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, function, allowed, |_| {
            Err(Failure::Rejected(format!("not supported: {why}")))
        })
    }
}

/// `fmi2DoStep`: `communicationStepSize` must be positive and finite; a rejected request or a
/// diverging model returns `fmi2Error` (never `fmi2OK` with non-finite outputs).
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn do_step<M: Model>(
    c: Fmi2Component,
    current: f64,
    step: f64,
    _no_set_prior: Fmi2Boolean,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, "fmi2DoStep", lc::DO_STEP, |inst| {
            if !current.is_finite() {
                return Err(Failure::Error(format!(
                    "currentCommunicationPoint {current} is not finite"
                )));
            }
            if step.is_nan() || step <= 0.0 || !step.is_finite() {
                return Err(Failure::Error(format!(
                    "communicationStepSize must be positive and finite, got {step}"
                )));
            }
            match inst.model.do_step(current, step) {
                Ok(()) => {
                    inst.last_successful_time = inst.model.time();
                    Ok(Fmi2Status::Ok)
                }
                Err(StepError::Rejected(m)) => Err(Failure::Error(m)),
                Err(StepError::Diverged(m)) => Err(Failure::Error(m)),
            }
        })
    }
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` is supported.
///
/// # Safety
/// `value` must be a valid pointer; `c` as for [`guard`].
pub unsafe fn get_real_status<M: Model>(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut f64,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, "fmi2GetRealStatus", lc::GET_STATUS, |inst| {
            if kind != FMI2_LAST_SUCCESSFUL_TIME || value.is_null() {
                return Err(Failure::Rejected(format!(
                    "only fmi2LastSuccessfulTime is available as a Real status (kind {kind})"
                )));
            }
            *value = inst.last_successful_time;
            Ok(Fmi2Status::Ok)
        })
    }
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` is supported (always false: the slave never
/// asks to stop).
///
/// # Safety
/// `value` must be a valid pointer; `c` as for [`guard`].
pub unsafe fn get_boolean_status<M: Model>(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, "fmi2GetBooleanStatus", lc::GET_STATUS, |_| {
            if kind != FMI2_TERMINATED || value.is_null() {
                return Err(Failure::Rejected(format!(
                    "only fmi2Terminated is available as a Boolean status (kind {kind})"
                )));
            }
            *value = FMI2_FALSE;
            Ok(Fmi2Status::Ok)
        })
    }
}
