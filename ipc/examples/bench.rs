//! Benchmark of the multi-process loop, printed as Markdown tables for docs/ipc.md:
//! lockstep throughput (samples/s, and its ratio to the in-process loop) per CPU placement,
//! and the realtime latency distribution at 1 kHz.
//!
//! `cargo run --release -p amsim-ipc --example bench -- [DURATION_S] [REALTIME_S]`
//! (defaults 50 and 50). Uses the `amsim-ipc-node` binary next to this example's directory,
//! so build it first: `cargo build --release -p amsim-ipc`.

use amsim_controller::{simulate, ControllerKind, Scenario};
use amsim_ipc::spec::{Mode, Placement, Timing};
use amsim_ipc::RunOptions;
use std::path::PathBuf;
use std::time::{Duration, Instant};

fn scenario(duration: f64) -> Scenario {
    let over = [format!("simulation.duration={duration}")];
    Scenario::parse(amsim_controller::scenario::PAPER_TOML, "paper", &over).expect("scenario")
}

fn node_exe() -> PathBuf {
    let me = std::env::current_exe().expect("current exe");
    let dir = me.parent().and_then(|d| d.parent()).expect("target dir");
    let exe = dir.join("amsim-ipc-node");
    assert!(
        exe.exists(),
        "build it first: cargo build --release -p amsim-ipc"
    );
    exe
}

fn placements() -> Vec<(&'static str, Placement)> {
    let last = amsim_ipc::sched::available_cpus() - 1;
    vec![
        ("none", Placement::default()),
        (
            "same core",
            Placement {
                cpu: [Some(last); 3],
                fifo: None,
            },
        ),
        (
            "split (plant | observer+controller)",
            Placement {
                cpu: [Some(0), Some(last), Some(last)],
                fifo: None,
            },
        ),
        (
            "same core + SCHED_FIFO 10",
            Placement {
                cpu: [Some(last); 3],
                fifo: Some(10),
            },
        ),
    ]
}

fn opts(mode: Mode, sc: &Scenario, placement: Placement, out: &std::path::Path) -> RunOptions {
    RunOptions {
        mode,
        controller: ControllerKind::Cngftsm,
        scenario: sc.clone(),
        out_dir: out.to_path_buf(),
        timing: Timing::default_for(mode),
        placement,
        exe: node_exe(),
        handshake_timeout: Duration::from_secs(30),
        service: Default::default(),
        envelope: None,
        fmus: Default::default(),
    }
}

/// What the machine alone does to a 1 kHz loop.
struct Floor {
    spin_gaps: u64,
    spin_max_ms: f64,
    periods: u64,
    late_wakeups: u64,
    sleep_max_ms: f64,
}

/// Spin for `secs` counting the gaps > 0.5 ms between consecutive clock reads (the CPU was
/// taken away: by the host of this VM, or another task), then sleep on absolute 1 ms ticks
/// for `secs` counting wake-ups > 500 µs late (the plant's deadline).
fn machine_floor(secs: f64) -> Floor {
    use amsim_ipc::clock::{now_ns, sleep_until, tighten_timer_slack};
    tighten_timer_slack();
    let span = (secs * 1e9) as u64;
    let (start, mut prev) = (now_ns(), now_ns());
    let (mut spin_gaps, mut spin_max) = (0, 0);
    loop {
        let now = now_ns();
        let gap = now - prev;
        spin_gaps += u64::from(gap > 500_000);
        spin_max = spin_max.max(gap);
        prev = now;
        if now - start > span {
            break;
        }
    }
    let periods = (secs * 1000.0) as u64;
    let t0 = now_ns() + 1_000_000;
    let (mut late_wakeups, mut sleep_max) = (0, 0);
    for k in 0..periods {
        let release = t0 + k * 1_000_000;
        sleep_until(release);
        let late = now_ns().saturating_sub(release);
        late_wakeups += u64::from(late > 500_000);
        sleep_max = sleep_max.max(late);
    }
    Floor {
        spin_gaps,
        spin_max_ms: spin_max as f64 * 1e-6,
        periods,
        late_wakeups,
        sleep_max_ms: sleep_max as f64 * 1e-6,
    }
}

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let duration = args.first().copied().unwrap_or(50.0);
    let rt_duration = args.get(1).copied().unwrap_or(50.0);
    let out = std::env::temp_dir().join(format!("amsim-ipc-bench-{}", std::process::id()));
    std::fs::create_dir_all(&out).expect("scratch dir");
    let sc = scenario(duration);
    let samples = sc.intervals() + 1;

    let mut inproc = f64::INFINITY;
    for _ in 0..3 {
        let t = Instant::now();
        let log = simulate(&sc, ControllerKind::Cngftsm);
        assert_eq!(log.rows.len() as u64, samples);
        inproc = inproc.min(t.elapsed().as_secs_f64());
    }
    let inproc_rate = samples as f64 / inproc;
    println!("In-process loop (CNGFTSM, {duration} s, rows kept): {inproc_rate:.0} samples/s\n");
    println!("| placement | lockstep samples/s (best of 3) | ratio to in-process | {duration} s scenario takes | s2a p50 / p99 µs |");
    println!("|---|---|---|---|---|");
    for (name, p) in placements() {
        let mut best: Option<amsim_ipc::RunOutcome> = None;
        for _ in 0..3 {
            let o = amsim_ipc::run(&opts(Mode::Lockstep, &sc, p, &out)).expect("run");
            assert!(o.report.failure.is_none(), "{:?}", o.report.failure);
            let rate = |o: &amsim_ipc::RunOutcome| {
                o.report
                    .plant
                    .as_ref()
                    .map_or(0.0, |p| p.samples_per_second)
            };
            if best.as_ref().is_none_or(|b| rate(&o) > rate(b)) {
                best = Some(o);
            }
        }
        let b = best.expect("three runs");
        let pr = b.report.plant.as_ref().expect("plant report");
        let l = &pr.latency.sensor_to_actuator;
        println!(
            "| {name} | {:.0} | {:.2} | {:.2} s | {:.1} / {:.1} |",
            pr.samples_per_second,
            pr.samples_per_second / inproc_rate,
            pr.loop_seconds,
            l.p50_us,
            l.p99_us
        );
    }

    if rt_duration <= 0.0 {
        return;
    }
    let floor = machine_floor(10.0);
    println!(
        "\nMachine floor, no IPC, 10 s each: a spinning thread lost the CPU for > 0.5 ms {} times \
         (longest {:.1} ms); a bare 1 kHz absolute sleeper (as the plant's clock) woke > 500 µs \
         late in {} of {} periods (longest {:.1} ms): ≈ {:.0} misses per 50 000 samples from \
         the machine alone.",
        floor.spin_gaps,
        floor.spin_max_ms,
        floor.late_wakeups,
        floor.periods,
        floor.sleep_max_ms,
        floor.late_wakeups as f64 * 50_000.0 / floor.periods as f64
    );
    let rt = scenario(rt_duration);
    println!("\nRealtime, 1 kHz, deadline 500 µs, {rt_duration} s ({} samples); latencies in µs (p50 / p99 / p99.9 / max):\n", rt.intervals() + 1);
    println!("| placement | misses | sensor→actuator | plant→observer | observer→controller | controller→plant | release jitter | other load |");
    println!("|---|---|---|---|---|---|---|---|");
    for (name, p) in placements() {
        if name.starts_with("split") {
            continue;
        }
        let o = amsim_ipc::run(&opts(Mode::Realtime, &rt, p, &out)).expect("run");
        let pr = o.report.plant.as_ref().expect("plant report");
        let f = |s: &amsim_ipc::stats::Summary| {
            format!(
                "{:.0} / {:.0} / {:.0} / {:.0}",
                s.p50_us, s.p99_us, s.p999_us, s.max_us
            )
        };
        let l = &pr.latency;
        println!(
            "| {name} | {} | {} | {} | {} | {} | {} | {:.0}% |",
            pr.deadline_misses,
            f(&l.sensor_to_actuator),
            f(&l.plant_to_observer),
            f(&l.observer_to_controller),
            f(&l.controller_to_plant),
            f(&l.release_jitter),
            o.report.load.others_fraction * 100.0
        );
        if let Some(fail) = &o.report.failure {
            println!("|   (failed: {fail}) |");
        }
    }
    let _ = std::fs::remove_dir_all(&out);
}
