//! CPU placement and CPU time.
//!
//! Pinning uses `libc::sched_setaffinity` directly: `libc` is already in the dependency tree
//! (iceoryx2, `amsim-ipc`), the call is three lines, and it can also *unpin* (restore the
//! full mask between cases), which `core_affinity` cannot express. All benchmark processes
//! are single-threaded, so pinning the calling thread pins the process.

/// CPUs of the machine (online), at least 1.
pub fn count() -> usize {
    // SAFETY: sysconf has no preconditions.
    let n = unsafe { libc::sysconf(libc::_SC_NPROCESSORS_ONLN) };
    if n > 0 {
        n as usize
    } else {
        1
    }
}

/// Pin the calling thread to `cpu`, or allow every CPU with `None`.
pub fn pin(cpu: Option<usize>) -> crate::Result<()> {
    // SAFETY: a zeroed cpu_set_t is a valid empty set; CPU_SET bounds-checks its index.
    let r = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        match cpu {
            Some(c) => libc::CPU_SET(c, &mut set),
            None => (0..count()).for_each(|c| libc::CPU_SET(c, &mut set)),
        }
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
    };
    if r == 0 {
        Ok(())
    } else {
        Err(crate::BenchError::io(
            format!("sched_setaffinity({cpu:?})"),
            std::io::Error::last_os_error(),
        ))
    }
}

/// CPU time this process has used so far (user + system, all threads), ns.
pub fn process_cpu_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: ts is a valid timespec; CLOCK_PROCESS_CPUTIME_ID exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// The CPU the calling thread runs on now.
pub fn current() -> Option<usize> {
    // SAFETY: sched_getcpu has no preconditions.
    let c = unsafe { libc::sched_getcpu() };
    usize::try_from(c).ok()
}
