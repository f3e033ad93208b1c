//! The body of every `fmi2*` function, generic over the model. Each one runs inside
//! [`guard`]: a NULL instance is rejected, the per-function allowed-state check runs first,
//! panics are caught (→ `fmi2Fatal`), and every failure is logged with the function's name.
//! The [`export_fmi2!`](crate::export_fmi2) macro turns these into the C symbols.

mod lifecycle_calls;
mod state;
mod stepping;
mod values;

pub use lifecycle_calls::*;
pub use state::*;
pub use stepping::*;
pub use values::*;

use crate::instance::{CallResult, Failure, Instance};
use crate::lifecycle::{Lifecycle, Mask};
use crate::model::Model;
use crate::types::*;
use std::ffi::{c_char, CStr};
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
/// `c` must be NULL or a pointer returned by [`instantiate`] for the same `M`, not yet freed.
pub unsafe fn guard<M: Model>(
    c: Fmi2Component,
    function: &'static str,
    allowed: Mask,
    body: impl FnOnce(&mut Instance<M>) -> CallResult,
) -> Fmi2Status {
    if c.is_null() {
        return Fmi2Status::Error;
    }
    let ptr = c as *mut Instance<M>;
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: see the function's contract.
        let inst = unsafe { &mut *ptr };
        inst.check_state(allowed)?;
        inst.logger.call(|| function.to_string());
        body(inst)
    }));
    // SAFETY: as above; the borrow inside the closure has ended.
    let inst = unsafe { &mut *ptr };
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

/// A possibly NULL C string as `&str` (invalid UTF-8 is replaced).
///
/// # Safety
/// `s` must be NULL or a NUL-terminated string.
pub(crate) unsafe fn opt_str(s: *const c_char) -> Option<String> {
    if s.is_null() {
        None
    } else {
        // SAFETY: see the contract.
        Some(unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned())
    }
}
