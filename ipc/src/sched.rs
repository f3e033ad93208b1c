//! CPU placement (`sched_setaffinity`) and SCHED_FIFO (`sched_setscheduler`) for a node or a
//! benchmark process: pin, unpin, ask where the thread runs.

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
        match pin(Some(c)) {
            Ok(()) => out.cpu = Some(c),
            Err(e) => out.refused.push(format!("pin to CPU {c}: {e}")),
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

/// Pin the calling thread to `cpu`, or allow it every online CPU with `None` (unpin). A
/// single-threaded process is pinned as a whole.
pub fn pin(cpu: Option<usize>) -> std::io::Result<()> {
    // SAFETY: a zeroed cpu_set_t is a valid empty set; CPU_SET bounds-checks its index.
    let r = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        match cpu {
            Some(c) => libc::CPU_SET(c, &mut set),
            None => (0..online_cpus()).for_each(|c| libc::CPU_SET(c, &mut set)),
        }
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
    };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// Number of CPUs this process may run on.
pub fn available_cpus() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Return the calling thread to SCHED_OTHER on any CPU (for helper threads of a pinned,
/// SCHED_FIFO node).
pub fn release_to_default() {
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: param is a valid sched_param; pid 0 is the calling thread.
    unsafe { libc::sched_setscheduler(0, libc::SCHED_OTHER, &param) };
    if let Err(e) = pin(None) {
        tracing::debug!("cannot unpin a helper thread: {e}");
    }
}

/// Number of CPUs online (whatever this process's affinity), at least 1.
pub fn online_cpus() -> usize {
    // SAFETY: sysconf has no preconditions.
    let n = unsafe { libc::sysconf(libc::_SC_NPROCESSORS_ONLN) };
    if n > 0 {
        n as usize
    } else {
        1
    }
}

/// The CPU the calling thread runs on now.
pub fn current_cpu() -> Option<usize> {
    // SAFETY: sched_getcpu has no preconditions.
    let c = unsafe { libc::sched_getcpu() };
    usize::try_from(c).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pinned_thread_runs_on_its_cpu_and_can_be_unpinned() {
        // A thread of its own, so the test harness's other threads keep their affinity.
        std::thread::spawn(|| {
            let here = current_cpu().expect("sched_getcpu");
            pin(Some(here)).expect("pinning to the CPU the thread is on");
            for _ in 0..100 {
                std::thread::yield_now();
                assert_eq!(current_cpu(), Some(here));
            }
            pin(None).expect("unpinning");
        })
        .join()
        .unwrap();
    }
}
