//! The FMU's logger, routed into `tracing`. The C-variadic `fmi2CallbackLogger` is the C shim
//! `csrc/logger.c` (it formats with `vsnprintf`); it calls [`amsim_fmu_import_log`] with the
//! finished text. The environment pointer is a [`LogEnv`] owned by the instance, which keeps the
//! last error message so that a failing call's error can quote it.

use amsim_fmi2::types::{Fmi2CallbackLogger, Fmi2Status};
use std::ffi::{c_char, c_int, c_void, CStr};
use std::sync::Mutex;

/// What the logger knows of its instance (the `componentEnvironment` pointer).
#[derive(Debug)]
pub struct LogEnv {
    /// The FMU's `modelName`.
    pub model: String,
    /// The last message logged with `fmi2Error` or `fmi2Fatal` (or `fmi2Discard`).
    pub last_error: Mutex<Option<String>>,
}

impl LogEnv {
    /// A logger environment for `model`.
    pub fn new(model: &str) -> Self {
        Self {
            model: model.to_string(),
            last_error: Mutex::new(None),
        }
    }

    /// The last error message as `: message`, cleared; empty if there was none.
    pub fn take_last_error(&self) -> String {
        let mut last = self.last_error.lock().unwrap_or_else(|e| e.into_inner());
        last.take().map(|m| format!(": {m}")).unwrap_or_default()
    }
}

extern "C" {
    fn amsim_fmu_import_logger(
        env: *mut c_void,
        instance: *const c_char,
        status: Fmi2Status,
        category: *const c_char,
        message: *const c_char,
        ...
    );
}

/// The logger to put into `fmi2CallbackFunctions` (the C shim).
pub fn callback() -> Fmi2CallbackLogger {
    Some(amsim_fmu_import_logger)
}

/// A C string or `""` for NULL.
///
/// # Safety
/// `p` is NULL or a NUL-terminated string valid for the call.
unsafe fn text<'a>(p: *const c_char) -> std::borrow::Cow<'a, str> {
    if p.is_null() {
        "".into()
    } else {
        // SAFETY: the caller guarantees a NUL-terminated string.
        unsafe { CStr::from_ptr(p) }.to_string_lossy()
    }
}

/// Called by the C shim with the formatted message: emits a `tracing` event (target
/// `amsim_fmu_import::fmu`) at the level of the FMI status, and keeps error messages.
///
/// # Safety
/// `env` is NULL or points to a live [`LogEnv`]; the strings are NULL or NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn amsim_fmu_import_log(
    env: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: the shim passes the FMU's strings, NULL or NUL-terminated.
        let (instance, category, message) =
            unsafe { (text(instance), text(category), text(message)) };
        // SAFETY: `env` is the `LogEnv` the instance owns and outlives every call into it.
        let env = unsafe { (env as *const LogEnv).as_ref() };
        let model = env.map_or("?", |e| e.model.as_str());
        match status {
            0 => {
                tracing::info!(target: "amsim_fmu_import::fmu", fmu = model, %instance, %category, "{message}")
            }
            1 => {
                tracing::warn!(target: "amsim_fmu_import::fmu", fmu = model, %instance, %category, "{message}")
            }
            _ => {
                tracing::error!(target: "amsim_fmu_import::fmu", fmu = model, %instance, %category, status, "{message}");
                if let Some(env) = env {
                    *env.last_error.lock().unwrap_or_else(|e| e.into_inner()) =
                        Some(message.into_owned());
                }
            }
        }
    });
}
