//! A short realtime run completes at its pace with statistics (misses are reported, not
//! asserted: the machine is shared).

mod common;

use amsim_controller::ControllerKind;
use amsim_ipc::spec::Mode;
use common::*;

#[test]
fn a_short_realtime_run_completes_with_its_statistics() {
    let _serial = serial();
    let out = temp_dir("realtime");
    let sc = scenario(2.0);
    let want = reference(&sc, ControllerKind::Cngftsm);
    // A machine-wide stall longer than the 100 ms watchdog (seen on this shared VM under load)
    // stops a realtime run by design; report such an attempt and retry (at most five).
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
        // Missed deadlines hold the previous command; during the violent first second of the
        // paper scenario a burst of them (a loaded VM) can make the loop diverge, which the
        // plant reports as a divergence, not a failure. That, too, is the machine: retry.
        let diverged_after_misses = o
            .report
            .plant
            .as_ref()
            .is_some_and(|p| p.divergence.is_some() && p.deadline_misses > 0);
        match &o.report.failure {
            Some(f) if attempt < 5 && f_is_watchdog(&o) => {
                eprintln!("attempt {attempt}: stopped by a stall: {f}");
            }
            None if attempt < 5 && diverged_after_misses => {
                eprintln!("attempt {attempt}: diverged after deadline misses");
            }
            _ => break o,
        }
    };
    let r = &outcome.report;
    assert!(r.failure.is_none(), "{:?}", r.failure);
    let p = r.plant.as_ref().expect("plant report");
    assert!(
        p.completed,
        "not completed: {} of {} rows, divergence {:?}, {} misses, interrupted {}",
        p.rows_logged, p.samples_planned, p.divergence, p.deadline_misses, r.interrupted
    );
    assert_eq!(outcome.rows.len(), want.len());
    // Paced by the clock: 2001 samples at 1 kHz take at least 2 s.
    assert!(p.loop_seconds >= 2.0, "{}", p.loop_seconds);
    // Every sample either got its command in time or counted a miss.
    let l = &p.latency;
    assert_eq!(
        l.sensor_to_actuator.count + p.deadline_misses,
        want.len() as u64
    );
    assert_eq!(l.release_jitter.count, want.len() as u64);
    assert!(l.sensor_to_actuator.p50_us > 0.0);
    assert!(l.sensor_to_actuator.p50_us <= l.sensor_to_actuator.p99_us);
    assert!(l.sensor_to_actuator.p99_us <= l.sensor_to_actuator.max_us);
    assert!(r.load.wall_s >= 2.0 && r.load.cpus >= 1);
    // Samples whose command arrived in time follow the controller, so the rows are a real
    // closed-loop trajectory: the same time grid as the in-process run.
    for (a, b) in outcome.rows.iter().zip(&want) {
        assert_eq!(a.t.to_bits(), b.t.to_bits());
    }
    if p.deadline_misses == 0 {
        assert_bit_identical_prefix(&outcome.rows, &want, "realtime without misses");
    }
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

fn f_is_watchdog(o: &amsim_ipc::RunOutcome) -> bool {
    o.report
        .failure
        .as_ref()
        .is_some_and(|f| f.cause.contains("watchdog") || f.cause.contains("stall"))
}
