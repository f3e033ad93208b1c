//! A short realtime run keeps its pace and reports its statistics. Misses are reported, not
//! asserted (the machine is shared), but what they imply is: every sample before the first
//! miss is bit-identical to the in-process run, and a run that did not complete diverged only
//! after commands were held.

mod common;

use amsim_controller::closed_loop::{ControllerOutput, ControllerStack, PlantStack};
use amsim_controller::{ControllerKind, Scenario};
use amsim_ipc::spec::Mode;
use common::*;

#[test]
fn a_short_realtime_run_keeps_its_pace_and_reports_its_statistics() {
    let _serial = serial();
    let out = temp_dir("realtime");
    let sc = calm_scenario(2.0);
    let want = reference(&sc, ControllerKind::Cngftsm);
    // The test watchdog (2 s) outlasts the VM stalls seen here; should one still stop a run,
    // that is reported and retried (at most three attempts).
    let mut attempt = 0;
    let outcome = loop {
        attempt += 1;
        let o = amsim_ipc::run(&options(
            Mode::Realtime,
            ControllerKind::Cngftsm,
            sc.clone(),
            &out,
        ))
        .unwrap();
        match &o.report.failure {
            Some(f)
                if attempt < 3 && (f.cause.contains("watchdog") || f.cause.contains("stall")) =>
            {
                eprintln!("attempt {attempt}: stopped by a stall: {f}");
            }
            _ => break o,
        }
    };
    let r = &outcome.report;
    assert!(r.failure.is_none(), "{:?}", r.failure);
    let p = r.plant.as_ref().expect("plant report");
    let rows = outcome.rows.len();
    assert_eq!(rows as u64, p.rows_logged);
    let first_miss = p.missed_samples.first().copied();
    if p.completed {
        assert!(p.divergence.is_none());
        assert_eq!(rows, want.len());
    } else {
        // Holding commands through a stall can make a loop diverge; nothing else may.
        let d = p.divergence.as_deref().unwrap_or("none");
        let k = first_miss.unwrap_or_else(|| panic!("diverged without a miss: {d}"));
        assert!(
            k < rows as u64,
            "diverged ({d}) before the first miss at {k}"
        );
        eprintln!(
            "diverged after {} misses (first at {k}): {d}",
            p.deadline_misses
        );
    }
    assert_eq!(p.missed_samples.len() as u64, p.deadline_misses.min(50));
    // Until the first held command the loop is the in-process loop, bit for bit.
    let clean = first_miss.map_or(rows, |k| k as usize);
    assert_bit_identical_prefix(&outcome.rows[..clean], &want, "realtime before a miss");
    // The same time grid throughout.
    for (a, b) in outcome.rows.iter().zip(&want) {
        assert_eq!(a.t.to_bits(), b.t.to_bits());
    }
    // Paced by the clock: sample k is released no earlier than k ms after the first.
    assert!(
        p.loop_seconds >= (rows - 1) as f64 * 1e-3,
        "{} s for {rows} rows",
        p.loop_seconds
    );
    // Every logged sample either got its command in time or counted a miss.
    let l = &p.latency;
    assert_eq!(l.sensor_to_actuator.count + p.deadline_misses, rows as u64);
    assert_eq!(l.release_jitter.count, rows as u64);
    if l.sensor_to_actuator.count > 0 {
        assert!(l.sensor_to_actuator.p50_us > 0.0);
        assert!(l.sensor_to_actuator.p50_us <= l.sensor_to_actuator.p99_us);
        assert!(l.sensor_to_actuator.p99_us <= l.sensor_to_actuator.max_us);
    }
    assert!(r.load.wall_s >= p.loop_seconds && r.load.cpus >= 1);
    eprintln!(
        "realtime: {} misses, s2a p50 {:.1} µs p99 {:.1} µs p99.9 {:.1} µs max {:.1} µs, others {:.0}%",
        p.deadline_misses,
        l.sensor_to_actuator.p50_us,
        l.sensor_to_actuator.p99_us,
        l.sensor_to_actuator.p999_us,
        l.sensor_to_actuator.max_us,
        r.load.others_fraction * 100.0
    );
    assert_clean(&r.domain_prefix);
    std::fs::remove_dir_all(out).unwrap();
}

/// Fly `sc` in process for 3 s holding the command of sample `from` for `len` samples (what a
/// stall does to a realtime run); the final y–z distance from (1, 1), or infinity on divergence.
fn yz_error_after_hold(sc: &Scenario, from: u64, len: u64) -> f64 {
    let mut plant = PlantStack::from_scenario(sc);
    let mut ctl = ControllerStack::from_scenario(sc, ControllerKind::Cngftsm);
    let mut held = ControllerOutput::default();
    let n = sc.intervals();
    for k in 0..n {
        let out = ctl.sample(&plant.measure(k), &held.command);
        if !(from..from + len).contains(&k) {
            held = out;
        }
        if plant.advance(k, &held.command).is_err() {
            return f64::INFINITY;
        }
    }
    let s = plant.measure(n).state.0;
    amsim_plant::maths::hypot(s[1] - 1.0, s[2] - 1.0)
}

/// Why the realtime tests fly the calm scenario: in process, a held command that the paper
/// scenario's violent first second cannot survive leaves the calm one on its set-point.
#[test]
fn the_calm_scenario_survives_held_commands_the_paper_scenario_does_not() {
    let calm = calm_scenario(3.0);
    for from in [0, 100, 300] {
        let e = yz_error_after_hold(&calm, from, 100);
        assert!(e < 1e-3, "calm, 100 ms hold from sample {from}: {e} m");
    }
    let paper = scenario(3.0);
    assert!(yz_error_after_hold(&paper, 300, 0) < 1e-3);
    let e = yz_error_after_hold(&paper, 300, 30);
    assert!(e > 1.0, "paper, 30 ms hold from sample 300: {e} m");
}
