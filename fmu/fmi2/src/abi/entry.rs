//! The guard every `fmi2*` body runs in (NULL instance, allowed-state mask, panics, logging)
//! and the pointer-to-slice helpers the bodies share.

use crate::instance::{CallResult, Failure, Instance};
use crate::lifecycle::{Lifecycle, Mask};
use crate::model::Model;
use crate::types::*;
use std::ffi::{c_char, CStr};
use std::mem::MaybeUninit;
use std::panic::{catch_unwind, AssertUnwindSafe};

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// Run `body` on the instance behind `c` if `function` may be called in its current state.
///
/// # Safety
/// `c` must be NULL or a pointer returned by [`instantiate`] for the same `M`, not yet freed,
/// and not used by another thread during the call (FMI allows one call per instance at a time).
pub unsafe fn guard<M: Model>(
    c: Fmi2Component,
    function: &'static str,
    allowed: Mask,
    body: impl FnOnce(&mut Instance<M>) -> CallResult,
) -> Fmi2Status {
    if c.is_null() {
        return Fmi2Status::Error;
    }
    // SAFETY: `c` is non-NULL, so by the contract it is the `Box<Instance<M>>` that
    // `instantiate` leaked, still alive, and nothing else references it during this call.
    let inst = unsafe { &mut *(c as *mut Instance<M>) };
    let result = catch_unwind(AssertUnwindSafe(|| {
        inst.check_state(allowed)?;
        inst.logger.call(|| function.to_string());
        body(inst)
    }));
    match result {
        Ok(Ok(status)) => status,
        Ok(Err(Failure::Rejected(msg))) => {
            inst.logger
                .log(Fmi2Status::Error, &format!("{function}: {msg}"));
            Fmi2Status::Error
        }
        Ok(Err(Failure::Error(msg))) => {
            inst.logger
                .log(Fmi2Status::Error, &format!("{function}: {msg}"));
            if inst.lifecycle != Lifecycle::Fatal {
                inst.lifecycle = Lifecycle::Error;
            }
            Fmi2Status::Error
        }
        Ok(Err(Failure::Discard(msg))) => {
            // The master learns why the slave wants to stop from this message: logged even
            // with logging off, like errors.
            let msg = format!("{function}: {msg}; the slave asks to terminate");
            inst.logger.log_always(Fmi2Status::Discard, &msg);
            inst.lifecycle = Lifecycle::StepFailed;
            inst.terminated_because = Some(msg);
            Fmi2Status::Discard
        }
        Err(p) => {
            inst.lifecycle = Lifecycle::Fatal;
            let msg = format!("{function}: internal error (panic): {}", panic_message(&*p));
            let _ = catch_unwind(AssertUnwindSafe(|| {
                inst.logger.log(Fmi2Status::Fatal, &msg)
            }));
            Fmi2Status::Fatal
        }
    }
}

/// A possibly NULL C string as an owned `String` (invalid UTF-8 is replaced).
///
/// # Safety
/// `s` must be NULL or point to a NUL-terminated string that stays valid during the call.
pub(crate) unsafe fn opt_str(s: *const c_char) -> Option<String> {
    if s.is_null() {
        return None;
    }
    // SAFETY: non-NULL, so by the contract a valid NUL-terminated string.
    let text = unsafe { CStr::from_ptr(s) };
    Some(text.to_string_lossy().into_owned())
}

/// The `n` elements behind `p` as a slice (empty for `n == 0`, whatever `p` is); `None` if
/// `p` is NULL while `n > 0`.
///
/// # Safety
/// If `n > 0` and `p` is not NULL, `p` must point to `n` initialised, properly aligned `T`s
/// that nothing mutates while the slice lives.
pub(crate) unsafe fn slice_in<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    if p.is_null() {
        return None;
    }
    // SAFETY: non-NULL with `n > 0`: by the contract `n` valid, aligned elements.
    Some(unsafe { std::slice::from_raw_parts(p, n) })
}

/// The `n` output slots behind `p` (empty for `n == 0`); `None` if `p` is NULL while
/// `n > 0`. The slots may be uninitialised C memory: they are only written, through
/// [`MaybeUninit::write`].
///
/// # Safety
/// If `n > 0` and `p` is not NULL, `p` must point to `n` writable, properly aligned `T`s that
/// nothing else accesses while the slice lives.
pub(crate) unsafe fn slice_out<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [MaybeUninit<T>]> {
    if n == 0 {
        return Some(&mut []);
    }
    if p.is_null() {
        return None;
    }
    // SAFETY: non-NULL with `n > 0`: by the contract `n` writable, aligned, unaliased slots;
    // `MaybeUninit<T>` has the layout of `T` and makes no claim about their contents.
    Some(unsafe { std::slice::from_raw_parts_mut(p.cast::<MaybeUninit<T>>(), n) })
}
