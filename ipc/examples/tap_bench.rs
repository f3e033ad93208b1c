//! What a telemetry tap costs the loop: lockstep runs of the paper scenario (all nodes on the
//! last CPU) without a tap and with one tap on the other CPU (`--wait-for-taps 1`, a Rust
//! subscriber polling `amsim/telemetry` every 200 µs), alternated, best and median of each,
//! printed as a Markdown table for docs/ipc.md. The tap must see every row (checked).
//!
//! `cargo run --release -p amsim-ipc --example tap_bench -- [DURATION_S] [REPEATS] [watch]`
//! (defaults 50 and 5). Build the node binary first: `cargo build --release -p amsim-ipc`.
//!
//! With `watch`, the tap is shaped like `amsim watch` on a lockstep run: it drains the
//! telemetry every 1 ms (the watch's lockstep tick) and reads the control, three status and
//! the progress blackboards every 250 ms (its redraw period).

use amsim_controller::{ControllerKind, Scenario};
use amsim_ipc::domain::Domain;
use amsim_ipc::payload::{ControlMsg, ProgressMsg, StatusMsg, TelemetryMsg};
use amsim_ipc::spec::{Mode, Placement, Timing};
use amsim_ipc::{services, RunOptions, ServiceOptions};
use iceoryx2::prelude::ServiceName;
use std::path::PathBuf;
use std::time::Duration;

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

/// A tap on CPU `cpu` in the domain `name`: counts rows until row `last` (or 120 s pass);
/// `watch`: shaped like `amsim watch` (module documentation).
fn tap(name: String, cpu: usize, last: u64, watch: bool) -> std::thread::JoinHandle<(u64, u64)> {
    std::thread::spawn(move || {
        let _ = amsim_ipc::sched::pin(Some(cpu));
        let domain = Domain::named(&name).expect("domain");
        let config = domain.config().expect("config");
        let deadline = std::time::Instant::now() + Duration::from_secs(120);
        // The run's domain appears once the orchestrator created it.
        let (node, ps) = loop {
            assert!(std::time::Instant::now() < deadline, "no telemetry service");
            if let Ok(node) = services::create_node("tap", &config) {
                let svc = ServiceName::new(services::TELEMETRY).expect("name");
                if let Ok(ps) = node
                    .service_builder(&svc)
                    .publish_subscribe::<TelemetryMsg>()
                    .open()
                {
                    break (node, ps);
                }
            }
            std::thread::sleep(Duration::from_millis(5));
        };
        // The watch's readers: control, the three status boards and the progress board — opened
        // before the subscriber, whose arrival starts the run (`--wait-for-taps`).
        let boards: Vec<_> = if watch {
            let mut names = vec![services::CONTROL_BOARD.to_string()];
            names.extend(amsim_ipc::Role::ALL.map(services::status_name));
            names.push(services::PROGRESS_BOARD.into());
            names
                .iter()
                .map(|n| services::open_board(&node, n).expect("blackboard"))
                .collect()
        } else {
            Vec::new()
        };
        let control = boards
            .first()
            .map(|b| services::board_reader::<ControlMsg>(b, "control").expect("reader"));
        let status: Vec<_> = boards
            .iter()
            .skip(1)
            .take(3)
            .map(|b| services::board_reader::<StatusMsg>(b, "status").expect("reader"))
            .collect();
        let progress = boards
            .get(4)
            .map(|b| services::board_reader::<ProgressMsg>(b, "progress").expect("reader"));
        let sub = ps.subscriber_builder().create().expect("subscriber");
        let (mut rows, mut checksum) = (0u64, 0u64);
        let mut next_read = std::time::Instant::now();
        let poll = Duration::from_micros(if watch { 1000 } else { 200 });
        while std::time::Instant::now() < deadline {
            let mut got_last = false;
            while let Ok(Some(s)) = sub.receive() {
                rows += 1;
                checksum = checksum.wrapping_add(s.row[1].to_bits());
                got_last |= s.k == last;
            }
            if got_last {
                break;
            }
            if watch && std::time::Instant::now() >= next_read {
                next_read += Duration::from_millis(250);
                let c = control.as_ref().map_or(0, |c| c.get().phase);
                let done: u64 = status.iter().map(|s| s.get().done).sum();
                let p = progress.as_ref().map_or(0, |p| p.get().latency_p99_ns);
                checksum = checksum.wrapping_add(u64::from(c) + done + p);
            }
            std::thread::sleep(poll);
        }
        drop(progress);
        drop(status);
        drop(control);
        drop(boards);
        drop(sub);
        drop(ps);
        drop(node);
        (rows, checksum)
    })
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let duration: f64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(50.0);
    let repeats: usize = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(5);
    let watch = args.get(3).is_some_and(|a| a == "watch");
    let over = [format!("simulation.duration={duration}")];
    let sc =
        Scenario::parse(amsim_controller::scenario::PAPER_TOML, "paper", &over).expect("scenario");
    let samples = sc.intervals() + 1;
    let cpus = amsim_ipc::sched::available_cpus();
    let last_cpu = cpus - 1;
    let out = std::env::temp_dir().join(format!("amsim-tap-bench-{}", std::process::id()));
    std::fs::create_dir_all(&out).expect("out dir");
    let (mut without, mut with) = (Vec::new(), Vec::new());
    for i in 0..2 * repeats {
        let tapped = i % 2 == 1;
        let name = format!("tapbench{}n{i}", std::process::id());
        let opts = RunOptions {
            mode: Mode::Lockstep,
            controller: ControllerKind::PAPER,
            scenario: sc.clone(),
            out_dir: out.clone(),
            timing: Timing::default_for(Mode::Lockstep),
            placement: Placement {
                cpu: [Some(last_cpu); 3],
                fifo: None,
            },
            exe: node_exe(),
            handshake_timeout: Duration::from_secs(30),
            envelope: None,
            fmus: Default::default(),
            service: ServiceOptions {
                domain: Some(name.clone()),
                wait_for_taps: usize::from(tapped),
                ..ServiceOptions::default()
            },
        };
        let handle = tapped.then(|| tap(name, 0, samples - 1, watch));
        let outcome = amsim_ipc::run(&opts).expect("run");
        let r = &outcome.report;
        assert!(r.failure.is_none(), "{:?}", r.failure);
        let plant = r.plant.as_ref().expect("plant report");
        if let Some(h) = handle {
            let (rows, _) = h.join().expect("tap");
            assert_eq!(rows, samples, "the tap missed rows");
            assert_eq!(plant.telemetry_dropped, 0);
            with.push(plant.samples_per_second);
        } else {
            without.push(plant.samples_per_second);
        }
        eprintln!(
            "run {i}: tap {tapped}, {:.0} samples/s, others' load {:.0} %",
            plant.samples_per_second,
            r.load.others_fraction * 100.0
        );
    }
    let _ = std::fs::remove_dir_all(&out);
    let stats = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (v[v.len() - 1], v[v.len() / 2])
    };
    let (best0, med0) = stats(&mut without);
    let (best1, med1) = stats(&mut with);
    println!(
        "| lockstep, {duration} s, nodes on CPU {last_cpu} | best samples/s | median samples/s |"
    );
    println!("|---|---|---|");
    println!("| no tap | {best0:.0} | {med0:.0} |");
    let what = if watch { "watch-like tap" } else { "tap" };
    println!("| one {what} on CPU 0 | {best1:.0} | {med1:.0} |");
    println!(
        "| with {what} / without | {:.3} | {:.3} |",
        best1 / best0,
        med1 / med0
    );
}
