//! Throughput of `amsim sweep` across the cores of this machine, and what sharding costs.
//!
//! Run with `cargo bench --bench sweep_scaling` (`-- --quick` for a shorter pass). It prints
//! (docs/sweeps.md quotes it, with the load average it reports next to each number):
//!
//! 1. **Scaling**: the same sweep (paper scenario, 50 s runs, all five controllers) through
//!    [`amsim::sweep::run_trials`] on 1 thread and on every core, interleaved (1, N, 1, N, …) so
//!    both see the same machine load; runs/s, steps/s, per core, speed-up and efficiency
//!    (speed-up / N) from the medians.
//! 2. **Per-task overhead**: `amsim sweep --shard` processes of one trial (5 runs): their wall
//!    time against the `run_s` they report in `summary.json` — the process start, scenario,
//!    binary hash and output writing a cluster task pays on top of its runs.
//! 3. **Shard + merge on a real sweep**: the same sweep unsharded (all cores) against 8 shards
//!    (one thread each, in a pool of one process per core) plus `amsim sweep merge`, wall times.
//! 4. **Merge of 64 shards of 1000 trials** (320 000 rows), made cheaply with 3-sample runs (the
//!    merge's cost depends on rows, not on run time): wall time of `amsim sweep merge` against
//!    the output writing of the unsharded run of the same sweep (`total_s − run_s`), and a check
//!    that both wrote the same sweep.csv and summary.csv.
//!
//! Why a `cargo bench` target and not an `amsim bench sweep` subcommand: it measures the
//! binary from outside (process start, files, merge) as a cluster task sees it, and is a
//! developer's measurement of this code, built with the bench profile; on a cluster node the
//! numbers that matter are in each shard's own `summary.json`.

use amsim::sweep::{resolve_threads, run_trials, SweepConfig};
use amsim_controller::{ControllerKind, Scenario};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let cores = resolve_threads(0);
    let work = std::env::temp_dir().join(format!("amsim-sweep-bench-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).expect("scratch directory");
    println!(
        "sweep_scaling: {cores} cores ({}), load average {}",
        cpu_model(),
        load()
    );
    scaling(cores, if quick { 4 } else { 20 }, if quick { 1 } else { 3 });
    overhead(&work, if quick { 2 } else { 5 });
    shard_and_merge(&work, cores, if quick { 8 } else { 40 });
    merge_64(&work, cores, if quick { 1 } else { 3 });
    let _ = std::fs::remove_dir_all(&work);
}

fn amsim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_amsim"))
}

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .unwrap_or_default()
        .lines()
        .find_map(|l| {
            l.strip_prefix("model name")
                .map(|v| v.trim_start_matches([' ', '\t', ':']).to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into())
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn scaling(cores: usize, trials: usize, reps: usize) {
    let base = Scenario::paper();
    let kinds = ControllerKind::ALL;
    let runs = trials * kinds.len();
    println!(
        "\n1. scaling: {trials} trials x 5 controllers = {runs} runs of 50 s, {reps} x interleaved"
    );
    let mut t1 = Vec::new();
    let mut tn = Vec::new();
    let mut steps = 0;
    for _ in 0..reps {
        for (threads, into) in [(1, &mut t1), (cores, &mut tn)] {
            let cfg = SweepConfig {
                trials,
                threads,
                ..SweepConfig::default()
            };
            let r = run_trials(&base, &cfg, &kinds, 0..trials, &|| {});
            steps = r.steps;
            into.push(r.elapsed.as_secs_f64());
            println!(
                "   {threads} thread(s): {:.2} s  {:.1} runs/s  {:.3e} steps/s  (load {})",
                r.elapsed.as_secs_f64(),
                runs as f64 / r.elapsed.as_secs_f64(),
                steps as f64 / r.elapsed.as_secs_f64(),
                load()
            );
        }
    }
    let (a, b) = (median(&mut t1), median(&mut tn));
    let speedup = a / b;
    println!(
        "   median: 1 thread {a:.2} s ({:.3e} steps/s per core), {cores} threads {b:.2} s ({:.3e} steps/s per core); speed-up {speedup:.2}, efficiency {:.0} %",
        steps as f64 / a,
        steps as f64 / b / cores as f64,
        100.0 * speedup / cores as f64
    );
}

/// Run `cmd` in `dir`, panicking on failure; returns its wall time.
fn timed(cmd: &mut Command, dir: &Path) -> Duration {
    let t = Instant::now();
    let out = cmd.current_dir(dir).output().expect("amsim runs");
    let wall = t.elapsed();
    assert!(
        out.status.success(),
        "{cmd:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    wall
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("summary.json"))
        .expect("summary.json parses")
}

fn overhead(work: &Path, reps: usize) {
    println!("\n2. per-task overhead: `amsim sweep --trials 64 --shard K/64 --threads 1` (1 trial x 5 controllers, 50 s runs)");
    let mut over = Vec::new();
    let mut per_run = Vec::new();
    for k in 0..reps {
        let out = format!("overhead/{k}");
        let spec = format!("{k}/64");
        let wall = timed(
            amsim().args([
                "sweep",
                "--trials",
                "64",
                "--threads",
                "1",
                "--shard",
                &spec,
                "--out",
                &out,
            ]),
            work,
        )
        .as_secs_f64();
        let s = summary(&work.join(&out));
        let run_s = s["run_s"].as_f64().unwrap_or(f64::NAN);
        let total_s = s["total_s"].as_f64().unwrap_or(f64::NAN);
        println!(
            "   shard {spec}: wall {wall:.3} s, run_s {run_s:.3} s, inside the process outside the runs {:.3} s, overhead {:.3} s (load {})",
            total_s - run_s,
            wall - run_s,
            load()
        );
        over.push(wall - run_s);
        per_run.push(run_s / 5.0);
    }
    let (o, r) = (median(&mut over), median(&mut per_run));
    println!(
        "   median overhead {:.0} ms per task; a run costs {:.1} ms of one core, so a shard of 1000 runs on 1 core spends {:.2} % on it (100 runs: {:.1} %)",
        1e3 * o,
        1e3 * r,
        100.0 * o / (o + 1000.0 * r),
        100.0 * o / (o + 100.0 * r)
    );
}

/// Run the shard commands `shard(k)` for k in 0..m as a pool of `cores` workers (each starts
/// the next shard as soon as its last one ended, as `parallel` or a cluster engine would).
fn run_shards(
    work: &Path,
    m: usize,
    cores: usize,
    shard: impl Fn(usize) -> Vec<String> + Sync,
) -> Duration {
    let t = Instant::now();
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..cores {
            s.spawn(|| loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                if k >= m {
                    break;
                }
                let status = amsim()
                    .args(shard(k))
                    .current_dir(work)
                    .stdout(std::process::Stdio::null())
                    .status()
                    .expect("amsim runs");
                assert!(status.success(), "shard {k} failed");
            });
        }
    });
    t.elapsed()
}

fn merge_args(dir: &str, m: usize, out: &str) -> Vec<String> {
    let mut a = vec!["sweep".to_string(), "merge".to_string()];
    a.extend((0..m).map(|k| format!("{dir}/{k}")));
    a.extend(["--out".to_string(), out.to_string()]);
    a
}

fn same_files(a: &Path, b: &Path) {
    for f in ["sweep.csv", "summary.csv"] {
        assert!(
            std::fs::read(a.join(f)).ok() == std::fs::read(b.join(f)).ok(),
            "{f}: merged and unsharded differ"
        );
    }
}

fn shard_and_merge(work: &Path, cores: usize, trials: usize) {
    let m = 8;
    let n = trials.to_string();
    println!("\n3. shard + merge: {trials} trials x 5 controllers (50 s runs) unsharded on {cores} threads vs {m} shards x 1 thread in a pool of {cores} processes, + merge");
    let full = timed(
        amsim().args(["sweep", "--trials", &n, "--out", "sm-full"]),
        work,
    )
    .as_secs_f64();
    let shards = run_shards(work, m, cores, |k| {
        [
            "sweep",
            "--trials",
            &n,
            "--threads",
            "1",
            "--shard",
            &format!("{k}/{m}"),
            "--out",
            &format!("sm/{k}"),
        ]
        .map(String::from)
        .to_vec()
    })
    .as_secs_f64();
    let merge = timed(amsim().args(merge_args("sm", m, "sm-merged")), work).as_secs_f64();
    same_files(&work.join("sm-full"), &work.join("sm-merged"));
    println!(
        "   unsharded {full:.2} s; shards {shards:.2} s + merge {merge:.2} s = {:.2} s ({:+.1} %) (load {})",
        shards + merge,
        100.0 * (shards + merge - full) / full,
        load()
    );
}

fn merge_64(work: &Path, cores: usize, reps: usize) {
    let (m, trials) = (64, 64_000);
    let short = [
        "--set",
        "simulation.duration=0.002",
        "--set",
        "metrics.stable_late_start=0.001",
    ];
    println!(
        "\n4. merge of {m} shards x 1000 trials x 5 controllers = 320000 rows (3-sample runs)"
    );
    let n = trials.to_string();
    let made = run_shards(work, m, cores, |k| {
        let mut a: Vec<String> = [
            "sweep",
            "--trials",
            &n,
            "--threads",
            "1",
            "--shard",
            &format!("{k}/{m}"),
            "--out",
            &format!("m64/{k}"),
        ]
        .map(String::from)
        .to_vec();
        a.extend(short.map(String::from));
        a
    });
    println!(
        "   {m} shard tasks made in {:.1} s (a pool of {cores} processes)",
        made.as_secs_f64()
    );
    let full: PathBuf = work.join("m64-full");
    let mut args = vec!["sweep", "--trials", &n, "--out", "m64-full"];
    args.extend(short);
    let wall = timed(amsim().args(&args), work).as_secs_f64();
    let s = summary(&full);
    let writing =
        s["total_s"].as_f64().unwrap_or(f64::NAN) - s["run_s"].as_f64().unwrap_or(f64::NAN);
    println!("   unsharded run of the same sweep: wall {wall:.2} s, of which writing its outputs {writing:.2} s");
    let mut walls = Vec::new();
    for _ in 0..reps {
        let w = timed(amsim().args(merge_args("m64", m, "m64-merged")), work).as_secs_f64();
        println!("   merge: {w:.2} s (load {})", load());
        walls.push(w);
    }
    same_files(&full, &work.join("m64-merged"));
    println!(
        "   median merge {:.2} s (goal <= 2 s); merged sweep.csv and summary.csv equal the unsharded run's",
        median(&mut walls)
    );
}
