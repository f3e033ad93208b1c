//! SIGINT / SIGTERM handling of our own (iceoryx2's is disabled): the handler sets a flag and,
//! installed without `SA_RESTART`, interrupts blocking waits so loops notice at once.
//!
//! SIGUSR1 is the orchestrator's question to a node that did not stop: a node whose imported
//! FMU is inside a call then (the FMU may never return, so the node cannot notice the stop)
//! reports the FMU and the call as blocked and exits at once; otherwise it is ignored.

use std::sync::atomic::{AtomicBool, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    STOP.store(true, Ordering::SeqCst);
}

extern "C" fn on_blocked_question(_: libc::c_int) {
    if amsim_fmu_import::crash::report_blocked("it had not returned when the run was stopped") {
        // SAFETY: _exit is async-signal-safe.
        unsafe { libc::_exit(1) };
    }
}

/// Install the handlers for SIGINT and SIGTERM (stop) and SIGUSR1 (report a blocked FMU call).
pub fn install() {
    // SAFETY: the handler only stores to an atomic (async-signal-safe); sigaction is given a
    // fully initialised struct.
    unsafe {
        let mut sa: libc::sigaction = std::mem::zeroed();
        sa.sa_sigaction = on_signal as *const () as libc::sighandler_t;
        libc::sigemptyset(&mut sa.sa_mask);
        sa.sa_flags = 0;
        libc::sigaction(libc::SIGINT, &sa, std::ptr::null_mut());
        libc::sigaction(libc::SIGTERM, &sa, std::ptr::null_mut());
        sa.sa_sigaction = on_blocked_question as *const () as libc::sighandler_t;
        libc::sigaction(libc::SIGUSR1, &sa, std::ptr::null_mut());
    }
}

/// Whether SIGINT or SIGTERM arrived.
pub fn stop_requested() -> bool {
    STOP.load(Ordering::SeqCst)
}
