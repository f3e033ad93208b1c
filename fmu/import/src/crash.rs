//! Reporting an FMU that crashes the process inside a call (a segmentation fault, an `abort()`,
//! a Rust panic that cannot unwind out of `extern "C"`): such a fault cannot be recovered from
//! in-process, but it is reported naming the FMU and the call before the process ends.
//!
//! While a thread is inside an FMU call, a thread-local slot points to that instance's
//! prepared note and the call's name. Handlers for SIGSEGV, SIGBUS, SIGILL, SIGFPE and SIGABRT,
//! installed once, write `error: FMU `…` crashed in fmi2… (SIGNAL)` to stderr with `write(2)`
//! (async-signal-safe) and `_exit(1)`. A fault outside any FMU call goes to the handler that was
//! installed before (Rust's stack-overflow report, or the default action).
//!
//! The call under way is also published process-wide, so that a process whose FMU blocks in a
//! call can say which when it is told to stop ([`report_blocked`], from a SIGTERM handler), and
//! the reports can also go to a file ([`also_report_to`]: an amsim node's failure file, which
//! the orchestrator reads).

use std::cell::Cell;
use std::ffi::c_int;
use std::sync::atomic::{AtomicI32, AtomicPtr, AtomicUsize, Ordering};
use std::sync::OnceLock;

/// The prepared texts of one instance: `error: FMU `<model>` crashed in ` and
/// `error: FMU `<model>` blocked in `.
#[derive(Debug)]
pub struct Note(Box<[u8]>, Box<[u8]>);

impl Note {
    /// The note for FMU `model`.
    pub fn new(model: &str) -> Self {
        let text = |what: &str| {
            format!("error: FMU `{model}` {what} in ")
                .into_bytes()
                .into_boxed_slice()
        };
        Self(text("crashed"), text("blocked"))
    }
}

/// The note of the call under way in any thread (null: none), and its name.
static IN_CALL: AtomicPtr<Note> = AtomicPtr::new(std::ptr::null_mut());
static CALL_PTR: AtomicPtr<u8> = AtomicPtr::new(std::ptr::null_mut());
static CALL_LEN: AtomicUsize = AtomicUsize::new(0);
/// A file descriptor the reports also go to (-1: none).
static ALSO: AtomicI32 = AtomicI32::new(-1);

/// Also write the reports (without the `error: ` prefix) to `file`, kept open for the rest of
/// the process's life (replacing an earlier one).
pub fn also_report_to(file: std::fs::File) {
    use std::os::fd::IntoRawFd;
    let old = ALSO.swap(file.into_raw_fd(), Ordering::SeqCst);
    if old >= 0 {
        // SAFETY: closing a descriptor this module owned.
        unsafe { libc::close(old) };
    }
}

/// Write `parts` to stderr and (without the leading `error: `) to the report file.
fn report(parts: &[&[u8]]) {
    for (i, p) in parts.iter().enumerate() {
        write_all(2, p);
        let fd = ALSO.load(Ordering::SeqCst);
        if fd >= 0 {
            let p = if i == 0 {
                p.strip_prefix(b"error: ").unwrap_or(p)
            } else {
                p
            };
            write_all(fd, p);
        }
    }
}

/// If some thread is inside an FMU call: report `error: FMU `…` blocked in fmi2… (<why>)` and
/// return true. Async-signal-safe (only atomics and `write(2)`); for a SIGTERM handler of a
/// process whose FMU may never return.
pub fn report_blocked(why: &str) -> bool {
    let note = IN_CALL.load(Ordering::SeqCst);
    if note.is_null() {
        return false;
    }
    let (ptr, len) = (
        CALL_PTR.load(Ordering::SeqCst),
        CALL_LEN.load(Ordering::SeqCst),
    );
    // SAFETY: the note outlives the call that published it (an instance owns its note and
    // clears the slot when the call returns); the name is a `&'static str`.
    let (note, call) = unsafe { (&*note, std::slice::from_raw_parts(ptr, len)) };
    report(&[&note.1, call, b" (", why.as_bytes(), b")\n"]);
    true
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
        CALL_PTR.store(call.as_ptr().cast_mut(), Ordering::Relaxed);
        CALL_LEN.store(call.len(), Ordering::Relaxed);
        IN_CALL.store((note as *const Note).cast_mut(), Ordering::Release);
        Self(())
    }
}

impl Drop for Guard {
    #[inline]
    fn drop(&mut self) {
        CURRENT.with(|c| c.set((std::ptr::null(), "")));
        IN_CALL.store(std::ptr::null_mut(), Ordering::Release);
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

fn write_all(fd: c_int, bytes: &[u8]) {
    // SAFETY: write(2) with a valid buffer is async-signal-safe.
    unsafe {
        libc::write(fd, bytes.as_ptr().cast(), bytes.len());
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
    report(&[
        &note.0,
        call.as_bytes(),
        b" (",
        idx.map_or("signal", |i| SIGNALS[i].1).as_bytes(),
        b"); the run is lost\n",
    ]);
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
