//! The importer's logger, copied at instantiation: called with `"%s"` as the format and the
//! message as its argument, only for enabled categories — errors and fatal errors always.

use crate::types::{Fmi2CallbackLogger, Fmi2ComponentEnvironment, Fmi2Status};
use std::ffi::CString;

/// Log categories declared in `LogCategories`, in order.
pub const CATEGORIES: [(&str, &str); 5] = [
    (
        "logStatusWarning",
        "Messages of calls that return fmi2Warning",
    ),
    (
        "logStatusDiscard",
        "Messages of calls that return fmi2Discard",
    ),
    (
        "logStatusError",
        "Messages of calls that return fmi2Error (always logged)",
    ),
    (
        "logStatusFatal",
        "Messages of calls that return fmi2Fatal (always logged)",
    ),
    ("logCalls", "A trace of the life-cycle API calls"),
];

/// Index of `logCalls` in [`CATEGORIES`].
pub const LOG_CALLS: usize = 4;

/// The logger of one instance.
pub struct Logger {
    callback: Fmi2CallbackLogger,
    env: Fmi2ComponentEnvironment,
    instance_name: CString,
    logging_on: bool,
    enabled: [bool; CATEGORIES.len()],
    /// An in-process host's copy of every emitted message (see [`crate::host`]).
    sink: Option<Sink>,
}

/// Where an in-process host collects the messages: `(status, message)`.
pub type Sink = std::sync::Arc<std::sync::Mutex<Vec<(Fmi2Status, String)>>>;

// SAFETY: the environment pointer is only handed back to the importer's own logger, which
// FMI requires to be callable from whichever thread calls into the instance.
unsafe impl Send for Logger {}

/// The index in [`CATEGORIES`] of messages with `status`.
fn category_of(status: Fmi2Status) -> usize {
    match status {
        Fmi2Status::Warning => 0,
        Fmi2Status::Discard => 1,
        Fmi2Status::Error => 2,
        Fmi2Status::Fatal => 3,
        Fmi2Status::Ok | Fmi2Status::Pending => LOG_CALLS,
    }
}

fn text(s: &str) -> CString {
    CString::new(s.replace('\0', "\\0")).unwrap_or_default()
}

impl Logger {
    /// A logger for `instance_name`. `logging_on` enables every category but the verbose
    /// `logCalls` trace, which only `fmi2SetDebugLogging` switches on (by name, or with no
    /// names for all categories).
    pub fn new(
        callback: Fmi2CallbackLogger,
        env: Fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        Self {
            callback,
            env,
            instance_name: text(instance_name),
            logging_on,
            enabled: std::array::from_fn(|i| i != LOG_CALLS),
            sink: None,
        }
    }

    /// Also copy every emitted message into `sink`.
    pub fn set_sink(&mut self, sink: Sink) {
        self.sink = Some(sink);
    }

    /// The instance name.
    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("")
    }

    /// `fmi2SetDebugLogging`: with no categories, all are switched; otherwise only those named.
    /// Returns the names that are not categories of this FMU.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Vec<String> {
        self.logging_on = on;
        if categories.is_empty() {
            self.enabled = [on; CATEGORIES.len()];
            return Vec::new();
        }
        let mut unknown = Vec::new();
        for c in categories {
            match CATEGORIES.iter().position(|(n, _)| n == c) {
                Some(i) => self.enabled[i] = on,
                None => unknown.push(c.clone()),
            }
        }
        unknown
    }

    /// Whether messages of `category` (index into [`CATEGORIES`]) are wanted.
    #[inline]
    pub fn enabled(&self, category: usize) -> bool {
        self.logging_on && self.enabled[category]
    }

    /// Log `message` with `status` (errors always, others if their category is enabled).
    pub fn log(&self, status: Fmi2Status, message: &str) {
        let category = category_of(status);
        if status < Fmi2Status::Error && !self.enabled(category) {
            return;
        }
        self.emit(status, category, message);
    }

    /// Log `message` with `status` in its category whether or not that category is enabled
    /// (for a `fmi2Discard` that ends the run: the master must learn why).
    pub fn log_always(&self, status: Fmi2Status, message: &str) {
        self.emit(status, category_of(status), message);
    }

    /// Log a call trace line (category `logCalls`, if enabled); the message is only formatted
    /// when it is emitted.
    #[inline]
    pub fn call(&self, message: impl FnOnce() -> String) {
        if self.enabled(LOG_CALLS) {
            self.emit(Fmi2Status::Ok, LOG_CALLS, &message());
        }
    }

    fn emit(&self, status: Fmi2Status, category: usize, message: &str) {
        if let Some(sink) = &self.sink {
            sink.lock()
                .unwrap_or_else(|e| e.into_inner())
                .push((status, message.to_string()));
        }
        let Some(callback) = self.callback else {
            return;
        };
        let category = text(CATEGORIES[category].0);
        let message = text(message);
        // SAFETY: the importer's logger, called as `logger(env, name, status, category, "%s",
        // message)`: every pointer is a valid NUL-terminated string alive for the call.
        unsafe {
            callback(
                self.env,
                self.instance_name.as_ptr(),
                status,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            );
        }
    }
}
