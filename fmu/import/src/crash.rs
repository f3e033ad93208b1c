//! Reporting an FMU that crashes the process inside a call (a segmentation fault, an `abort()`,
//! a Rust panic that cannot unwind out of `extern "C"`): such a fault cannot be recovered from
//! in-process, but it is reported naming the FMU and the call before the process ends.
//!
//! While a thread is inside an FMU call, a thread-local slot points to that instance's
//! prepared note and the call's name. Handlers for SIGSEGV, SIGBUS, SIGILL, SIGFPE and SIGABRT,
//! installed once, write `error: FMU `…` crashed in fmi2… (SIGNAL)` to stderr with `write(2)`
//! (async-signal-safe) and `_exit(1)`. A fault outside any FMU call goes to the handler that was
//! installed before (Rust's stack-overflow report, or the default action).

use std::cell::Cell;
use std::ffi::c_int;
use std::sync::OnceLock;

/// The prepared text of one instance: `error: FMU `<model>` crashed in `.
#[derive(Debug)]
pub struct Note(Box<[u8]>);

impl Note {
    /// The note for FMU `model`.
    pub fn new(model: &str) -> Self {
        Self(
            format!("error: FMU `{model}` crashed in ")
                .into_bytes()
                .into_boxed_slice(),
        )
    }
}

thread_local! {
    static CURRENT: Cell<(*const Note, &'static str)> = const { Cell::new((std::ptr::null(), "")) };
}

/// Marks the calling thread as inside `call` of the instance whose note is `note` until dropped.
#[derive(Debug)]
pub struct Guard(());

impl Guard {
    /// Enter `call` (e.g. `"fmi2DoStep"`).
    #[inline]
    pub fn enter(note: &Note, call: &'static str) -> Self {
        CURRENT.with(|c| c.set((note as *const Note, call)));
        Self(())
    }
}

impl Drop for Guard {
    #[inline]
    fn drop(&mut self) {
        CURRENT.with(|c| c.set((std::ptr::null(), "")));
    }
}

const SIGNALS: [(c_int, &str); 5] = [
    (libc::SIGSEGV, "SIGSEGV"),
    (libc::SIGBUS, "SIGBUS"),
    (libc::SIGILL, "SIGILL"),
    (libc::SIGFPE, "SIGFPE"),
    (libc::SIGABRT, "SIGABRT"),
];

/// The handlers that were installed before ours, per entry of [`SIGNALS`].
static PREVIOUS: OnceLock<[libc::sigaction; 5]> = OnceLock::new();

fn write_all(bytes: &[u8]) {
    // SAFETY: write(2) on stderr with a valid buffer is async-signal-safe.
    unsafe {
        libc::write(2, bytes.as_ptr().cast(), bytes.len());
    }
}

extern "C" fn handler(sig: c_int, _info: *mut libc::siginfo_t, _ctx: *mut libc::c_void) {
    let (note, call) = CURRENT.with(|c| c.get());
    let idx = SIGNALS.iter().position(|(s, _)| *s == sig);
    if note.is_null() {
        // Not in an FMU call: put the previous handler back; the fault repeats (or, for a
        // raised signal, abort() raises it again) and that handler runs.
        if let (Some(i), Some(prev)) = (idx, PREVIOUS.get()) {
            // SAFETY: restoring a sigaction saved by `install`.
            unsafe { libc::sigaction(sig, &prev[i], std::ptr::null_mut()) };
        }
        return;
    }
    // SAFETY: the note outlives the guard that published it (the instance owns both the note
    // and the call).
    let note = unsafe { &*note };
    write_all(&note.0);
    write_all(call.as_bytes());
    write_all(b" (");
    write_all(idx.map_or("signal", |i| SIGNALS[i].1).as_bytes());
    write_all(b"); the run is lost\n");
    // SAFETY: _exit is async-signal-safe.
    unsafe { libc::_exit(1) };
}

/// Install the handlers (once per process).
pub fn install() {
    PREVIOUS.get_or_init(|| {
        // SAFETY: a zeroed sigaction is a valid "default" value to be overwritten.
        let mut prev: [libc::sigaction; 5] = unsafe { std::mem::zeroed() };
        for (i, (sig, _)) in SIGNALS.iter().enumerate() {
            // SAFETY: a zeroed sigaction with our handler, SA_SIGINFO | SA_ONSTACK and an empty
            // mask; the previous action is saved into `prev[i]`.
            unsafe {
                let mut act: libc::sigaction = std::mem::zeroed();
                act.sa_sigaction = handler as *const () as usize;
                act.sa_flags = libc::SA_SIGINFO | libc::SA_ONSTACK;
                libc::sigemptyset(&mut act.sa_mask);
                libc::sigaction(*sig, &act, &mut prev[i]);
            }
        }
        prev
    });
}
