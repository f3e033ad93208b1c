//! SIGINT / SIGTERM handling of our own (iceoryx2's is disabled): the handler sets a flag and,
//! installed without `SA_RESTART`, interrupts blocking waits so loops notice at once. A node
//! whose imported FMU is inside a call when the signal comes cannot notice the flag (the FMU
//! may never return): it reports the FMU and the call as blocked and exits at once.

use std::sync::atomic::{AtomicBool, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(sig: libc::c_int) {
    STOP.store(true, Ordering::SeqCst);
    let why = if sig == libc::SIGINT {
        "it had not returned when SIGINT came"
    } else {
        "it had not returned when SIGTERM came"
    };
    if amsim_fmu_import::crash::report_blocked(why) {
        // SAFETY: _exit is async-signal-safe.
        unsafe { libc::_exit(1) };
    }
}

/// Install the handler for SIGINT and SIGTERM.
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
    }
}

/// Whether SIGINT or SIGTERM arrived.
pub fn stop_requested() -> bool {
    STOP.load(Ordering::SeqCst)
}
