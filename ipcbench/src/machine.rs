//! The machine a run was measured on, recorded with every run (this machine is shared).

use serde::Serialize;

/// A description of the machine at the start of a run.
#[derive(Debug, Clone, Serialize)]
pub struct Machine {
    /// Host name.
    pub hostname: String,
    /// CPU model (`/proc/cpuinfo`).
    pub cpu_model: String,
    /// Online CPUs.
    pub cpus: usize,
    /// Kernel (`/proc/sys/kernel/osrelease`).
    pub kernel: String,
    /// Whether the kernel reports a hypervisor (`hypervisor` CPU flag).
    pub virtualized: bool,
    /// Load averages 1, 5, 15 min at the start.
    pub loadavg: [f64; 3],
    /// Memory, MiB.
    pub mem_mib: u64,
    /// The wall-clock start of the run, seconds since the Unix epoch.
    pub started_unix_s: u64,
    /// Version of this crate.
    pub version: String,
}

fn read(p: &str) -> String {
    std::fs::read_to_string(p).unwrap_or_default()
}

impl Machine {
    /// Describe this machine now.
    pub fn describe() -> Self {
        let cpuinfo = read("/proc/cpuinfo");
        let field = |name: &str| {
            cpuinfo
                .lines()
                .find(|l| l.starts_with(name))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
                .unwrap_or_default()
        };
        let la: Vec<f64> = read("/proc/loadavg")
            .split_whitespace()
            .take(3)
            .filter_map(|x| x.parse().ok())
            .collect();
        let mem_kib: u64 = read("/proc/meminfo")
            .lines()
            .find(|l| l.starts_with("MemTotal:"))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|x| x.parse().ok())
            .unwrap_or(0);
        Self {
            hostname: read("/proc/sys/kernel/hostname").trim().to_string(),
            cpu_model: field("model name"),
            cpus: amsim_ipc::sched::online_cpus(),
            kernel: read("/proc/sys/kernel/osrelease").trim().to_string(),
            virtualized: field("flags").split_whitespace().any(|f| f == "hypervisor"),
            loadavg: [0, 1, 2].map(|i| la.get(i).copied().unwrap_or(0.0)),
            mem_mib: mem_kib / 1024,
            started_unix_s: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs()),
            version: env!("CARGO_PKG_VERSION").to_string(),
        }
    }

    /// One line for the report header.
    pub fn line(&self) -> String {
        format!(
            "{} ({} CPUs{}), Linux {}, load average {:.2} {:.2} {:.2}",
            self.cpu_model,
            self.cpus,
            if self.virtualized {
                ", virtualized"
            } else {
                ""
            },
            self.kernel,
            self.loadavg[0],
            self.loadavg[1],
            self.loadavg[2]
        )
    }
}
