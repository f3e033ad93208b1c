//! `fmi2DoStep`, the status queries, and the shared body of the unsupported functions.

use super::entry::guard;
use crate::instance::Failure;
use crate::lifecycle::{self as lc, Mask};
use crate::model::Model;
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
    // SAFETY: `c` is passed on under this function's own contract, which is `guard`'s.
    unsafe {
        guard::<M>(c, function, allowed, |_| {
            Err(Failure::Rejected(format!("not supported: {why}")))
        })
    }
}

/// `fmi2DoStep`: `communicationStepSize` must be positive and finite. A rejected request
/// (bad time or step size) returns `fmi2Error` and changes nothing; a diverging model returns
/// `fmi2Discard` (FMI 2.0 §4.2.3): it keeps its last finite state, the instance is in
/// `stepFailed`, `fmi2GetBooleanStatus(fmi2Terminated)` is true and the logged message says
/// why. Never `fmi2OK` with non-finite outputs.
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn do_step<M: Model>(
    c: Fmi2Component,
    current: f64,
    step: f64,
    _no_set_prior: Fmi2Boolean,
) -> Fmi2Status {
    let body = |inst: &mut crate::instance::Instance<M>| {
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
        let result = inst.model.do_step(current, step);
        // On a divergence the model is at its last finite state: the last successful time.
        inst.last_successful_time = inst.model.time();
        match result {
            Ok(()) => Ok(Fmi2Status::Ok),
            Err(e) => Err(Failure::from_model(&e, true)),
        }
    };
    // SAFETY: `c` is passed on under this function's own contract, which is `guard`'s.
    unsafe { guard::<M>(c, "fmi2DoStep", lc::DO_STEP, body) }
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` is supported.
///
/// # Safety
/// `value` must be NULL or a valid pointer to an `fmi2Real`; `c` as for [`guard`].
pub unsafe fn get_real_status<M: Model>(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut f64,
) -> Fmi2Status {
    // SAFETY: by the contract `value` is NULL or valid for one write (`as_mut` checks NULL).
    let value = unsafe { value.as_mut() };
    let body = |inst: &mut crate::instance::Instance<M>| {
        let Some(value) = value.filter(|_| kind == FMI2_LAST_SUCCESSFUL_TIME) else {
            return Err(Failure::Rejected(format!(
                "only fmi2LastSuccessfulTime is available as a Real status (kind {kind}), into a non-NULL pointer"
            )));
        };
        *value = inst.last_successful_time;
        Ok(Fmi2Status::Ok)
    };
    // SAFETY: `c` is passed on under this function's own contract, which is `guard`'s.
    unsafe { guard::<M>(c, "fmi2GetRealStatus", lc::GET_STATUS, body) }
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` is supported: true after a step returned
/// `fmi2Discard` (the model diverged; the logged message of that step says why), until
/// `fmi2Reset`.
///
/// # Safety
/// `value` must be NULL or a valid pointer to an `fmi2Boolean`; `c` as for [`guard`].
pub unsafe fn get_boolean_status<M: Model>(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    // SAFETY: by the contract `value` is NULL or valid for one write (`as_mut` checks NULL).
    let value = unsafe { value.as_mut() };
    let body = |inst: &mut crate::instance::Instance<M>| {
        let Some(value) = value.filter(|_| kind == FMI2_TERMINATED) else {
            return Err(Failure::Rejected(format!(
                "only fmi2Terminated is available as a Boolean status (kind {kind}), into a non-NULL pointer"
            )));
        };
        *value = if inst.terminated_because.is_some() {
            FMI2_TRUE
        } else {
            FMI2_FALSE
        };
        Ok(Fmi2Status::Ok)
    };
    // SAFETY: `c` is passed on under this function's own contract, which is `guard`'s.
    unsafe { guard::<M>(c, "fmi2GetBooleanStatus", lc::GET_STATUS, body) }
}
