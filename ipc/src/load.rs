//! CPU load of the machine during a run, and how much of it was ours: `/proc/stat` busy time
//! minus the CPU time of this process and its children (`getrusage`).

use serde::Serialize;

/// A snapshot to diff against.
#[derive(Debug, Clone, Copy)]
pub struct Snapshot {
    busy_s: f64,
    steal_s: f64,
    ours_s: f64,
    at: std::time::Instant,
}

/// The load over an interval.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Load {
    /// Wall time, s.
    pub wall_s: f64,
    /// CPUs of the machine.
    pub cpus: usize,
    /// Busy CPU time of the whole machine, s.
    pub machine_busy_s: f64,
    /// CPU time of the orchestrator and its nodes, s.
    pub ours_s: f64,
    /// CPU time of all other processes, as a fraction of all CPUs (0 = idle machine).
    pub others_fraction: f64,
    /// Time the hypervisor ran something else on our vCPUs, fraction of all CPUs.
    pub steal_fraction: f64,
    /// 1-minute load average at the end.
    pub loadavg_1m: f64,
}

fn clk_tck() -> f64 {
    // SAFETY: sysconf has no preconditions.
    let t = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    if t > 0 {
        t as f64
    } else {
        100.0
    }
}

fn proc_stat() -> (f64, f64) {
    let text = std::fs::read_to_string("/proc/stat").unwrap_or_default();
    let Some(line) = text.lines().find(|l| l.starts_with("cpu ")) else {
        return (0.0, 0.0);
    };
    let v: Vec<f64> = line
        .split_whitespace()
        .skip(1)
        .filter_map(|x| x.parse().ok())
        .collect();
    let get = |i: usize| v.get(i).copied().unwrap_or(0.0);
    // user nice system idle iowait irq softirq steal
    let busy = get(0) + get(1) + get(2) + get(5) + get(6);
    let tck = clk_tck();
    (busy / tck, get(7) / tck)
}

fn rusage(who: libc::c_int) -> f64 {
    // SAFETY: a zeroed rusage is valid output storage.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: ru is valid; who is RUSAGE_SELF or RUSAGE_CHILDREN.
    unsafe { libc::getrusage(who, &mut ru) };
    let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    tv(ru.ru_utime) + tv(ru.ru_stime)
}

impl Snapshot {
    /// Take a snapshot now.
    pub fn take() -> Self {
        let (busy_s, steal_s) = proc_stat();
        Self {
            busy_s,
            steal_s,
            ours_s: rusage(libc::RUSAGE_SELF) + rusage(libc::RUSAGE_CHILDREN),
            at: std::time::Instant::now(),
        }
    }

    /// The load from this snapshot until now (call after the children are reaped).
    pub fn load_since(&self) -> Load {
        let now = Self::take();
        let wall_s = now.at.duration_since(self.at).as_secs_f64();
        let cpus = crate::sched::online_cpus();
        let machine_busy_s = (now.busy_s - self.busy_s).max(0.0);
        let ours_s = (now.ours_s - self.ours_s).max(0.0);
        let cap = (wall_s * cpus as f64).max(1e-9);
        let loadavg_1m = std::fs::read_to_string("/proc/loadavg")
            .ok()
            .and_then(|t| t.split_whitespace().next().and_then(|x| x.parse().ok()))
            .unwrap_or(0.0);
        Load {
            wall_s,
            cpus,
            machine_busy_s,
            ours_s,
            others_fraction: ((machine_busy_s - ours_s) / cap).clamp(0.0, 1.0),
            steal_fraction: ((now.steal_s - self.steal_s) / cap).clamp(0.0, 1.0),
            loadavg_1m,
        }
    }
}
