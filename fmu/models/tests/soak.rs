//! Many instances in one process: 10 000 instantiate/initialize/free cycles with flat memory,
//! and two closed loops stepped from two threads at once (each still bit-identical to its
//! in-process run).

mod support;

use amsim_controller::{simulate, ControllerKind, Scenario};
use fmi::fmi2::instance::Common;
use support::{first_difference, Fmu, Loop};

/// Resident set size of this process, bytes.
fn rss() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap();
    let pages: u64 = statm.split_whitespace().nth(1).unwrap().parse().unwrap();
    pages * 4096
}

#[test]
fn ten_thousand_instantiate_free_cycles_keep_memory_flat() {
    let _g = support::lock(); // no other test allocating meanwhile
    let ctl = Fmu::load("amsim_controller");
    let plant = Fmu::load("amsim_plant");
    let binding_c = ctl.import.instantiate_cs("warm", false, false).unwrap();
    drop(binding_c);
    let cycle = |i: usize| {
        let (f, name) = if i % 2 == 0 {
            (&ctl, "c")
        } else {
            (&plant, "p")
        };
        let mut inst = f.import.instantiate_cs(name, false, false).unwrap();
        Common::setup_experiment(&mut inst, None, 0.0, None).unwrap();
        Common::enter_initialization_mode(&mut inst).unwrap();
        Common::exit_initialization_mode(&mut inst).unwrap();
        let mut v = [0.0];
        Common::get_real(&mut inst, &[f.vr["x"]], &mut v).unwrap();
        let s = inst.get_fmu_state().unwrap();
        let blob = inst.serialize_fmu_state(&s).unwrap();
        assert!(!blob.is_empty());
    };
    for i in 0..1000 {
        cycle(i);
    }
    let before = rss();
    for i in 0..10_000 {
        cycle(i);
    }
    let after = rss();
    let growth = after.saturating_sub(before);
    println!("RSS before {before} B, after 10 000 cycles {after} B (+{growth} B)");
    // A leak of one instance (~2 kB) per cycle would add ~20 MB.
    assert!(
        growth < 2 * 1024 * 1024,
        "memory grew by {growth} bytes over 10 000 cycles"
    );
}

#[test]
fn two_loops_stepped_from_two_threads_at_once_stay_bit_identical() {
    let _g = support::lock();
    let plant = Fmu::load("amsim_plant");
    let ctl = Fmu::load("amsim_controller");
    let mut sc = Scenario::paper();
    sc.simulation.duration = 12.0; // through the switch to force mode at 10 s
    let n = sc.intervals();
    let kinds = [ControllerKind::Cngftsm, ControllerKind::Ibc];
    let results: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = kinds
            .iter()
            .map(|&kind| {
                let (plant, ctl) = (&plant, &ctl);
                s.spawn(move || Loop::new(plant, ctl, kind.name()).run_to(n))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (kind, got) in kinds.iter().zip(results) {
        let want = simulate(&sc, *kind);
        if let Some(d) = first_difference(&got, &want.rows) {
            panic!("{kind} (threaded): {d}");
        }
    }
}
