//! Instantiation, logging set-up and the life-cycle transitions (`fmi2Instantiate` …
//! `fmi2Reset`).

use super::entry::{guard, opt_str, slice_in};
use crate::instance::{Failure, Instance};
use crate::lifecycle::{self as lc, Lifecycle};
use crate::logger::Logger;
use crate::model::Model;
use crate::resource::resource_path;
use crate::types::*;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// `fmi2Instantiate`: NULL on a wrong GUID, a Model-Exchange request or a panic.
///
/// # Safety
/// String arguments must be NULL or NUL-terminated; `functions` NULL or a valid
/// `fmi2CallbackFunctions` (copied here).
pub unsafe fn instantiate<M: Model>(
    instance_name: Fmi2String,
    fmu_type: Fmi2Type,
    guid: Fmi2String,
    resource_location: Fmi2String,
    functions: *const Fmi2CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    // SAFETY: by the contract each string is NULL or NUL-terminated, valid for this call.
    let (name, guid, location) = unsafe {
        (
            opt_str(instance_name),
            opt_str(guid),
            opt_str(resource_location),
        )
    };
    // SAFETY: by the contract `functions` is NULL or points to a valid
    // `fmi2CallbackFunctions`; it is copied, not kept.
    let functions = unsafe { functions.as_ref() }.copied();
    let result = catch_unwind(AssertUnwindSafe(|| {
        let (callback, env) = match functions {
            None => (None, std::ptr::null_mut()),
            Some(f) => (f.logger, f.component_environment),
        };
        let logger = Logger::new(
            callback,
            env,
            name.as_deref().unwrap_or(""),
            logging_on != FMI2_FALSE,
        );
        if fmu_type != FMI2_CO_SIMULATION {
            logger.log(
                Fmi2Status::Error,
                &format!(
                    "fmi2Instantiate: {} supports Co-Simulation only (fmuType = {fmu_type})",
                    M::INFO.model_identifier
                ),
            );
            return std::ptr::null_mut();
        }
        if guid.as_deref() != Some(M::INFO.guid) {
            logger.log(
                Fmi2Status::Error,
                &format!(
                    "fmi2Instantiate: GUID mismatch: got {:?}, this FMU ({}) has \"{}\"",
                    guid.as_deref().unwrap_or("NULL"),
                    M::INFO.model_identifier,
                    M::INFO.guid
                ),
            );
            return std::ptr::null_mut();
        }
        let resource_dir = resource_path(location.as_deref());
        logger.call(|| {
            format!("fmi2Instantiate: resource location {location:?} -> {resource_dir:?}")
        });
        Box::into_raw(Box::new(Instance::<M>::new(logger, resource_dir))) as Fmi2Component
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance`.
///
/// # Safety
/// `c` must be NULL or a live instance of `M`; it is invalid afterwards.
pub unsafe fn free_instance<M: Model>(c: Fmi2Component) {
    if c.is_null() {
        return;
    }
    // SAFETY: non-NULL, so by the contract the `Box<Instance<M>>` leaked by `instantiate`,
    // not yet freed; ownership returns to Rust here and the importer no longer uses `c`.
    let instance = unsafe { Box::from_raw(c as *mut Instance<M>) };
    let _ = catch_unwind(AssertUnwindSafe(|| drop(instance)));
}

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// `categories` must hold `n` pointers to NUL-terminated strings (or be NULL with
/// `n == 0`); `c` as for [`guard`].
pub unsafe fn set_debug_logging<M: Model>(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    n: usize,
    categories: *const Fmi2String,
) -> Fmi2Status {
    // SAFETY: by the contract `categories` is NULL or holds `n` string pointers.
    let pointers = unsafe { slice_in(categories, n) };
    // SAFETY: by the contract every pointer of the array is a NUL-terminated string (or NULL,
    // refused below).
    let names: Option<Vec<Option<String>>> =
        pointers.map(|ps| ps.iter().map(|&p| unsafe { opt_str(p) }).collect());
    let body = |inst: &mut Instance<M>| {
        let names = names
            .ok_or_else(|| Failure::Rejected(format!("{n} categories but a NULL array")))?
            .into_iter()
            .collect::<Option<Vec<String>>>()
            .ok_or_else(|| Failure::Rejected("a NULL category name".to_string()))?;
        let unknown = inst
            .logger
            .set_debug_logging(logging_on != FMI2_FALSE, &names);
        if unknown.is_empty() {
            Ok(Fmi2Status::Ok)
        } else {
            Err(Failure::Rejected(format!(
                "unknown log categories {unknown:?}; this FMU has {:?}",
                crate::logger::CATEGORIES.map(|c| c.0)
            )))
        }
    };
    // SAFETY: `c` is passed on under this function's own contract, which is `guard`'s.
    unsafe { guard::<M>(c, "fmi2SetDebugLogging", lc::SET_DEBUG_LOGGING, body) }
}

/// `fmi2SetupExperiment`.
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn setup_experiment<M: Model>(
    c: Fmi2Component,
    _tolerance_defined: Fmi2Boolean,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: Fmi2Boolean,
    stop_time: f64,
) -> Fmi2Status {
    let body = |inst: &mut Instance<M>| {
        if !start_time.is_finite() {
            return Err(Failure::Error(format!(
                "startTime {start_time} is not finite"
            )));
        }
        if stop_time_defined != FMI2_FALSE && (stop_time.is_nan() || stop_time < start_time) {
            return Err(Failure::Error(format!(
                "stopTime {stop_time} is before startTime {start_time}"
            )));
        }
        inst.start_time = start_time;
        Ok(Fmi2Status::Ok)
    };
    // SAFETY: `c` is passed on under this function's own contract, which is `guard`'s.
    unsafe { guard::<M>(c, "fmi2SetupExperiment", lc::SETUP_EXPERIMENT, body) }
}

/// `fmi2EnterInitializationMode`.
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn enter_initialization_mode<M: Model>(c: Fmi2Component) -> Fmi2Status {
    let body = |inst: &mut Instance<M>| {
        inst.model.enter_initialization(inst.start_time)?;
        inst.lifecycle = Lifecycle::InitializationMode;
        inst.last_successful_time = inst.start_time;
        Ok(Fmi2Status::Ok)
    };
    let (name, mask) = ("fmi2EnterInitializationMode", lc::ENTER_INITIALIZATION_MODE);
    // SAFETY: `c` is passed on under this function's own contract, which is `guard`'s.
    unsafe { guard::<M>(c, name, mask, body) }
}

/// `fmi2ExitInitializationMode`.
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn exit_initialization_mode<M: Model>(c: Fmi2Component) -> Fmi2Status {
    let body = |inst: &mut Instance<M>| {
        inst.model.exit_initialization()?;
        inst.lifecycle = Lifecycle::StepComplete;
        inst.last_successful_time = inst.model.time();
        Ok(Fmi2Status::Ok)
    };
    let (name, mask) = ("fmi2ExitInitializationMode", lc::EXIT_INITIALIZATION_MODE);
    // SAFETY: `c` is passed on under this function's own contract, which is `guard`'s.
    unsafe { guard::<M>(c, name, mask, body) }
}

/// `fmi2Terminate` (from `stepComplete`, or from `stepFailed` after a `fmi2Discard`).
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn terminate<M: Model>(c: Fmi2Component) -> Fmi2Status {
    let body = |inst: &mut Instance<M>| {
        inst.lifecycle = Lifecycle::Terminated;
        Ok(Fmi2Status::Ok)
    };
    // SAFETY: `c` is passed on under this function's own contract, which is `guard`'s.
    unsafe { guard::<M>(c, "fmi2Terminate", lc::TERMINATE, body) }
}

/// `fmi2Reset`.
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn reset<M: Model>(c: Fmi2Component) -> Fmi2Status {
    let body = |inst: &mut Instance<M>| {
        inst.reset();
        Ok(Fmi2Status::Ok)
    };
    // SAFETY: `c` is passed on under this function's own contract, which is `guard`'s.
    unsafe { guard::<M>(c, "fmi2Reset", lc::RESET, body) }
}
