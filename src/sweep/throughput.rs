//! `summary.json`: how fast a sweep ran — runs/s and closed-loop steps/s, in total and per core
//! (per worker thread; one per available core unless `--threads` says otherwise) — and, for a
//! merged sweep, the same over all of its shards.

use serde::{Deserialize, Serialize};
use std::path::Path;

/// File name in the output directory.
pub const FILE: &str = "summary.json";

/// Throughput of one sweep process (a whole sweep or one shard).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Throughput {
    /// Runs flown (trials × controllers).
    pub runs: u64,
    /// Closed-loop steps flown over all runs (a diverged run stops early).
    pub steps: u64,
    /// Worker threads.
    pub threads: usize,
    /// Cores the OS offered the process.
    pub available_cores: usize,
    /// Wall time of the runs (threads started to joined), s.
    pub run_s: f64,
    /// Wall time of the command from its start (scenario loaded, arguments checked) to its
    /// outputs written, s. `total_s − run_s` is the per-task overhead inside the process.
    pub total_s: f64,
    /// runs / run_s.
    pub runs_per_s: f64,
    /// steps / run_s.
    pub steps_per_s: f64,
    /// runs_per_s / threads.
    pub runs_per_s_per_core: f64,
    /// steps_per_s / threads.
    pub steps_per_s_per_core: f64,
    /// 1-, 5- and 15-minute load averages when the runs ended (Linux; empty elsewhere): read
    /// the rates against them on a shared machine.
    pub load_average: Vec<f64>,
}

impl Throughput {
    /// From the counts and times.
    pub fn new(runs: u64, steps: u64, threads: usize, run_s: f64, total_s: f64) -> Self {
        let rate = |n: u64| if run_s > 0.0 { n as f64 / run_s } else { 0.0 };
        let threads = threads.max(1);
        Self {
            runs,
            steps,
            threads,
            available_cores: super::resolve_threads(0),
            run_s,
            total_s,
            runs_per_s: rate(runs),
            steps_per_s: rate(steps),
            runs_per_s_per_core: rate(runs) / threads as f64,
            steps_per_s_per_core: rate(steps) / threads as f64,
            load_average: load_average(),
        }
    }

    /// Write as `dir/summary.json`.
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        write_json(dir, self)
    }

    /// Read `dir/summary.json`; the error names the file.
    pub fn read(dir: &Path) -> Result<Self, String> {
        let path = dir.join(FILE);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("{}: cannot read ({e})", path.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// Throughput of a merged sweep: the shards' runs and steps over the core-seconds they took.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MergedThroughput {
    /// Shards merged.
    pub shards: usize,
    /// Runs over all shards.
    pub runs: u64,
    /// Steps over all shards.
    pub steps: u64,
    /// Σ run_s over the shards (task-seconds of running), s.
    pub shard_run_s: f64,
    /// Σ total_s over the shards, s; `shard_total_s − shard_run_s` is the overhead the shards
    /// spent outside their runs.
    pub shard_total_s: f64,
    /// Σ run_s × threads (core-seconds), s.
    pub core_s: f64,
    /// runs / core_s.
    pub runs_per_s_per_core: f64,
    /// steps / core_s.
    pub steps_per_s_per_core: f64,
    /// Slowest shard's run_s, s (the wall time of the sweep on enough nodes).
    pub slowest_shard_run_s: f64,
    /// Wall time of the merge, s.
    pub merge_s: f64,
    /// Load averages at the end of the merge.
    pub load_average: Vec<f64>,
}

impl MergedThroughput {
    /// Over the shards' throughputs `parts`, with the merge's own wall time `merge_s`.
    pub fn new(parts: &[Throughput], merge_s: f64) -> Self {
        let runs = parts.iter().map(|p| p.runs).sum();
        let steps = parts.iter().map(|p| p.steps).sum();
        let core_s: f64 = parts.iter().map(|p| p.run_s * p.threads as f64).sum();
        let per = |n: u64| if core_s > 0.0 { n as f64 / core_s } else { 0.0 };
        Self {
            shards: parts.len(),
            runs,
            steps,
            shard_run_s: parts.iter().map(|p| p.run_s).sum(),
            shard_total_s: parts.iter().map(|p| p.total_s).sum(),
            core_s,
            runs_per_s_per_core: per(runs),
            steps_per_s_per_core: per(steps),
            slowest_shard_run_s: parts.iter().map(|p| p.run_s).fold(0.0, f64::max),
            merge_s,
            load_average: load_average(),
        }
    }

    /// Write as `dir/summary.json`.
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        write_json(dir, self)
    }
}

fn write_json(dir: &Path, v: &impl Serialize) -> std::io::Result<()> {
    let text = serde_json::to_string_pretty(v).map_err(std::io::Error::other)?;
    crate::atomic::write(&dir.join(FILE), (text + "\n").as_bytes())
}

/// The load averages of /proc/loadavg (empty if unreadable).
pub fn load_average() -> Vec<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .unwrap_or_default()
        .split_whitespace()
        .take(3)
        .filter_map(|v| v.parse().ok())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_are_counts_over_time_and_per_core_divides_by_threads() {
        let t = Throughput::new(10, 1000, 2, 4.0, 5.0);
        assert_eq!((t.runs_per_s, t.steps_per_s), (2.5, 250.0));
        assert_eq!(
            (t.runs_per_s_per_core, t.steps_per_s_per_core),
            (1.25, 125.0)
        );
        let u = Throughput::new(30, 3000, 1, 6.0, 6.5);
        let m = MergedThroughput::new(&[t, u], 0.5);
        assert_eq!((m.shards, m.runs, m.steps), (2, 40, 4000));
        // 4 s × 2 threads + 6 s × 1 thread = 14 core-seconds.
        assert_eq!(m.core_s, 14.0);
        assert_eq!(m.steps_per_s_per_core, 4000.0 / 14.0);
        assert_eq!(
            (m.shard_run_s, m.shard_total_s, m.slowest_shard_run_s),
            (10.0, 11.5, 6.0)
        );
        if cfg!(target_os = "linux") {
            assert_eq!(m.load_average.len(), 3);
        }
    }
}
