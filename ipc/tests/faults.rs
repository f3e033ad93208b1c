//! Fault handling: a node killed (SIGKILL) or frozen (SIGSTOP) mid-run is noticed and named,
//! the log up to then is valid (and equal to the in-process run), and no shared-memory file of
//! the run remains.

mod common;

use amsim_controller::ControllerKind;
use amsim_ipc::spec::Mode;
use amsim_ipc::Role;
use common::*;

/// Row bytes of the binary log (for "the run is under way").
const ROW_BYTES: u64 = amsim_controller::sample::NUM_COLUMNS as u64 * 8;

fn kill_mid_run(role: Role, mode: Mode, sig: i32) {
    let _serial = serial();
    let out = temp_dir(&format!("fault-{}-{}-{sig}", role.name(), mode.name()));
    // Long enough that the run is still going when the signal arrives, even on a fast machine.
    // Realtime runs fly the calm scenario: held commands on a loaded machine rarely diverge it.
    let sc = match mode {
        Mode::Lockstep => scenario(50.0),
        Mode::Realtime => calm_scenario(5.0),
    };
    let kind = ControllerKind::Cngftsm;
    let want = reference(&sc, kind);
    let opts = options(mode, kind, sc, &out);
    // On this shared VM a realtime run can still end before the fault is injected (a stall
    // longer than the test watchdog, or a divergence after held commands); that is not what
    // this test is about, so such an attempt is reported and retried (at most five attempts).
    let mut attempt = 0;
    let outcome = loop {
        attempt += 1;
        let (outcome, injected) = std::thread::scope(|s| {
            let run = s.spawn(|| amsim_ipc::run(&opts));
            let pid = find_node(role, &out);
            wait_for_log(&out, 16 + 300 * ROW_BYTES, || run.is_finished());
            let injected = !run.is_finished();
            if injected {
                signal(pid, sig);
            }
            (run.join().unwrap().unwrap(), injected)
        });
        if injected {
            break outcome;
        }
        assert!(
            mode == Mode::Realtime && attempt < 5,
            "the run ended before the fault: {:?}",
            outcome.report.failure
        );
        eprintln!(
            "attempt {attempt}: the run ended before the fault: {:?}",
            outcome.report.failure
        );
    };
    let r = &outcome.report;
    let f = r
        .failure
        .as_ref()
        .unwrap_or_else(|| panic!("{role}: no failure reported: {r:?}"));
    assert_eq!(f.node, role, "{f}");
    let msg = f.to_string();
    assert!(msg.contains(role.name()), "{msg}");
    if sig == libc::SIGKILL {
        assert!(msg.contains("SIGKILL"), "{msg}");
    } else {
        assert!(msg.contains("stopped answering"), "{msg}");
    }
    assert!(f.at_sample > 0 && f.at_sample < want.len() as u64, "{msg}");
    // The partial log is valid and, in lockstep, is exactly the in-process run's beginning.
    assert!(outcome.rows.len() >= 300, "{}", outcome.rows.len());
    assert!(outcome.rows.len() < want.len());
    if mode == Mode::Lockstep {
        assert_bit_identical_prefix(&outcome.rows, &want, role.name());
    }
    assert_eq!(r.files_left, 0);
    assert_clean(&r.domain_prefix);
    eprintln!(
        "{role} {}: {msg}; {} rows kept",
        mode.name(),
        outcome.rows.len()
    );
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn sigkill_of_the_plant_is_reported_and_cleaned_up() {
    kill_mid_run(Role::Plant, Mode::Lockstep, libc::SIGKILL);
}

#[test]
fn sigkill_of_the_observer_is_reported_and_cleaned_up() {
    kill_mid_run(Role::Observer, Mode::Lockstep, libc::SIGKILL);
}

#[test]
fn sigkill_of_the_controller_is_reported_and_cleaned_up() {
    kill_mid_run(Role::Controller, Mode::Lockstep, libc::SIGKILL);
}

#[test]
fn sigkill_of_the_controller_in_realtime_mode_is_reported() {
    kill_mid_run(Role::Controller, Mode::Realtime, libc::SIGKILL);
}

#[test]
fn a_frozen_observer_is_named_once_the_watchdog_fires() {
    kill_mid_run(Role::Observer, Mode::Lockstep, libc::SIGSTOP);
}

#[test]
fn a_frozen_plant_in_realtime_mode_is_named_once_the_watchdog_fires() {
    kill_mid_run(Role::Plant, Mode::Realtime, libc::SIGSTOP);
}
