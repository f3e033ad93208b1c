//! A neighbour that writes garbage into the run's shared memory (here: this test, into the
//! run's own `/dev/shm/<prefix>*` files only) must not take the orchestrator down: it used to
//! SIGSEGV inside iceoryx2 (a notifier, the dead-node cleanup) before it wrote anything. Now
//! the orchestrator's iceoryx2 side lives in the hub process; the orchestrator survives, names
//! the node that crashed, keeps the rows logged until then and removes every file of the run.

mod common;

use amsim_controller::ControllerKind;
use amsim_ipc::spec::Mode;
use common::*;
use std::io::Write;

/// Row bytes of the binary log.
const ROW_BYTES: u64 = amsim_controller::sample::NUM_COLUMNS as u64 * 8;

/// Overwrite every byte of each of the domain's files with a fixed pseudo-random sequence
/// (xorshift64, seed fixed: the same garbage on every run). Returns how many files.
fn corrupt(prefix: &str) -> usize {
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut n = 0;
    for e in std::fs::read_dir("/dev/shm").unwrap().flatten() {
        if !e.file_name().to_string_lossy().starts_with(prefix) {
            continue;
        }
        let Ok(mut f) = std::fs::OpenOptions::new().write(true).open(e.path()) else {
            continue; // removed meanwhile
        };
        let len = e.metadata().map(|m| m.len()).unwrap_or(0) as usize;
        let bytes: Vec<u8> = (0..len)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                x as u8
            })
            .collect();
        if f.write_all(&bytes).is_ok() {
            n += 1;
        }
    }
    n
}

#[test]
fn corrupted_shared_memory_does_not_take_the_orchestrator_down() {
    let _serial = serial();
    let out = temp_dir("shm-corruption");
    let sc = scenario(50.0);
    let kind = ControllerKind::Cngftsm;
    let want = reference(&sc, kind);
    let opts = options(Mode::Lockstep, kind, sc, &out);
    let (outcome, corrupted) = std::thread::scope(|s| {
        let run = s.spawn(|| amsim_ipc::run(&opts));
        let _ = find_node(amsim_ipc::Role::Plant, &out);
        wait_for_log(&out, 16 + 300 * ROW_BYTES, || run.is_finished());
        assert!(!run.is_finished(), "the run ended before the corruption");
        let scratch = std::fs::read_dir(&out)
            .unwrap()
            .flatten()
            .find(|e| e.file_name().to_string_lossy().starts_with(".amsim-run-"))
            .expect("the run's scratch directory");
        let name = scratch.file_name().to_string_lossy().into_owned();
        let prefix = format!("{}_", name.trim_start_matches(".amsim-run-"));
        let n = corrupt(&prefix);
        (run.join().expect("no panic").expect("the run ends"), n)
    });
    assert!(corrupted > 10, "only {corrupted} files corrupted");
    let r = &outcome.report;
    // Something was noticed (a node crashed, or the hub did) and reported.
    assert!(
        r.failure.is_some() || r.shared_memory_fault.is_some(),
        "nothing reported: {r:?}"
    );
    // The rows logged before the corruption are the in-process run's, bit for bit.
    assert!(outcome.rows.len() >= 300, "{} rows", outcome.rows.len());
    assert_bit_identical_prefix(&outcome.rows[..300], &want, "before the corruption");
    assert_eq!(r.files_left, 0);
    assert_clean(&r.domain_prefix);
    eprintln!(
        "{corrupted} files corrupted; failure: {:?}; hub: {}; {} rows kept",
        r.failure.as_ref().map(ToString::to_string),
        r.hub,
        outcome.rows.len()
    );
    std::fs::remove_dir_all(out).unwrap();
}
