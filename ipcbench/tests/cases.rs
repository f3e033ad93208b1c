//! Every transport and the chain, measured across two (three) real processes without the
//! `amsim` binary: the echo side is the crate's own `amsim-ipcbench-echo` program. Checks
//! plausibility only — results ordered and complete, resources cleaned — never speed.

use amsim_ipcbench::result::Status;
use amsim_ipcbench::runner::{run_case, EchoCommand};
use amsim_ipcbench::spec::{Case, Pacing, Placement, Scenario, Transport};
use amsim_ipcbench::stats::Summary;
/// The cases run one at a time (they measure, and they check this process's shared memory).
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

fn me() -> EchoCommand {
    EchoCommand {
        program: env!("CARGO_BIN_EXE_amsim-ipcbench-echo").into(),
        args: Vec::new(),
        spec_env: None,
    }
}

fn shm_of_this_process() -> Vec<String> {
    let stem = format!("amsim{}x", std::process::id());
    std::fs::read_dir("/dev/shm")
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&stem))
        .collect()
}

fn case(scenario: Scenario, size: usize, placement: Placement) -> Case {
    Case {
        scenario,
        size,
        pacing: Pacing::BackToBack,
        placement,
        warmup: 20,
        iterations: 300,
    }
}

#[test]
fn every_transport_and_the_chain_measure_plausibly_and_clean_up() {
    let _serial = serial();
    let mut cases: Vec<Case> = Transport::ALL
        .into_iter()
        .map(|t| case(Scenario::PingPong(t), 256, Placement::Unpinned))
        .collect();
    // A large message on the chunked transports, and pinned placements.
    cases.push(case(
        Scenario::PingPong(Transport::UdsDgram),
        300 << 10,
        Placement::Unpinned,
    ));
    cases.push(case(
        Scenario::PingPong(Transport::IoxPoll),
        1 << 20,
        Placement::CrossCore,
    ));
    cases.push(case(
        Scenario::PingPong(Transport::IoxEvent),
        64,
        Placement::SameCore,
    ));
    cases.push(case(Scenario::Chain, 280, Placement::Unpinned));
    for c in &cases {
        let r = run_case(c, &me());
        assert_eq!(r.status, Status::Ok, "{}", c.label());
        let rtt = Summary::of(r.rtt.as_ref().unwrap());
        let ow = Summary::of(r.oneway.as_ref().unwrap());
        assert_eq!(rtt.count, c.iterations, "{}", c.label());
        assert_eq!(ow.count, c.iterations, "{}", c.label());
        assert!(
            rtt.is_ordered() && ow.is_ordered(),
            "{}: {rtt:?} {ow:?}",
            c.label()
        );
        assert!(
            ow.p50() <= rtt.max,
            "{}: one way above every round trip",
            c.label()
        );
        assert!(r.cpu_ping_ns > 0.0 && r.cpu_echo_ns > 0.0, "{}", c.label());
        let echoes = if c.scenario == Scenario::Chain { 2 } else { 1 };
        assert_eq!(r.cpus.len(), 1 + echoes, "{}", c.label());
        if c.placement != Placement::Unpinned {
            assert!(
                r.cpus.iter().all(|&cpu| cpu >= 0),
                "{}: {:?}",
                c.label(),
                r.cpus
            );
        }
        match c.scenario {
            Scenario::PingPong(t) if !t.is_iceoryx() => assert!(r.serde.is_some(), "{}", c.label()),
            Scenario::Chain => assert!(r.hops.unwrap().iter().all(|h| h.count == c.iterations)),
            _ => assert!(r.serde.is_none()),
        }
        assert!(
            shm_of_this_process().is_empty(),
            "{}: shared memory left",
            c.label()
        );
    }
}

#[test]
fn udp_above_one_datagram_is_not_applicable_not_fragmented() {
    let _serial = serial();
    let r = run_case(
        &case(
            Scenario::PingPong(Transport::Udp),
            64 << 10,
            Placement::Unpinned,
        ),
        &me(),
    );
    match r.status {
        Status::NotApplicable { reason } => assert!(reason.contains("UDP"), "{reason}"),
        other => panic!("{other:?}"),
    }
    assert!(r.rtt.is_none());
}

#[test]
fn a_missing_echo_fails_the_case_and_leaves_nothing_behind() {
    let _serial = serial();
    let cmd = EchoCommand {
        program: "/nonexistent/amsim".into(),
        args: Vec::new(),
        spec_env: None,
    };
    for t in [Transport::IoxPoll, Transport::UdsStream] {
        let r = run_case(&case(Scenario::PingPong(t), 256, Placement::Unpinned), &cmd);
        assert!(
            matches!(r.status, Status::Failed { .. }),
            "{t}: {:?}",
            r.status
        );
    }
    assert!(shm_of_this_process().is_empty());
}
