//! CPU placement (`sched_setaffinity`) and SCHED_FIFO (`sched_setscheduler`) for a node.

use serde::Serialize;

/// What a node obtained of the placement it asked for.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Applied {
    /// The CPU it is pinned to, if pinning was asked for and succeeded.
    pub cpu: Option<usize>,
    /// The SCHED_FIFO priority, if asked for and permitted.
    pub fifo: Option<i32>,
    /// Why a request was not granted (empty if all were).
    pub refused: Vec<String>,
}

/// Pin the calling process to `cpu` and/or switch it to SCHED_FIFO at `fifo`.
pub fn apply(cpu: Option<usize>, fifo: Option<i32>) -> Applied {
    let mut out = Applied::default();
    if let Some(c) = cpu {
        // SAFETY: a zeroed cpu_set_t is a valid empty set; CPU_SET bounds-checks c itself.
        let r = unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(c, &mut set);
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
        };
        if r == 0 {
            out.cpu = Some(c);
        } else {
            out.refused.push(format!(
                "pin to CPU {c}: {}",
                std::io::Error::last_os_error()
            ));
        }
    }
    if let Some(p) = fifo {
        let param = libc::sched_param { sched_priority: p };
        // SAFETY: param is a valid sched_param for pid 0 (this process).
        let r = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
        if r == 0 {
            out.fifo = Some(p);
        } else {
            out.refused.push(format!(
                "SCHED_FIFO {p}: {}",
                std::io::Error::last_os_error()
            ));
        }
    }
    out
}

/// Number of CPUs this process may run on.
pub fn available_cpus() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Return the calling thread to SCHED_OTHER on any CPU (for helper threads of a pinned,
/// SCHED_FIFO node).
pub fn release_to_default() {
    // SAFETY: as in `apply`; pid 0 is the calling thread.
    unsafe {
        let param = libc::sched_param { sched_priority: 0 };
        libc::sched_setscheduler(0, libc::SCHED_OTHER, &param);
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        for c in 0..online_cpus() {
            libc::CPU_SET(c, &mut set);
        }
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set);
    }
}

/// Number of CPUs online (whatever this process's affinity).
pub fn online_cpus() -> usize {
    // SAFETY: sysconf has no preconditions.
    let n = unsafe { libc::sysconf(libc::_SC_NPROCESSORS_ONLN) };
    if n > 0 {
        n as usize
    } else {
        1
    }
}
