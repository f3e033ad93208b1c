//! Lockstep runs are bit-identical to the in-process loop, for every controller; two runs at
//! the same time do not interfere.

mod common;

use amsim_controller::ControllerKind;
use amsim_ipc::spec::Mode;
use common::*;

#[test]
fn lockstep_equals_the_in_process_loop_bit_for_bit_for_every_controller() {
    let out = temp_dir("lockstep-all");
    let sc = scenario(12.0); // approach, force ramp and force mode
    for kind in ControllerKind::ALL {
        let want = reference(&sc, kind);
        let outcome = amsim_ipc::run(&options(Mode::Lockstep, kind, sc.clone(), &out)).unwrap();
        let r = &outcome.report;
        assert!(r.failure.is_none(), "{kind}: {:?}", r.failure);
        assert_eq!(outcome.rows.len(), want.len(), "{kind}: row count");
        assert_bit_identical_prefix(&outcome.rows, &want, kind.name());
        let plant = r.plant.as_ref().expect("plant report");
        assert!(plant.completed && plant.deadline_misses == 0);
        assert_eq!(plant.latency.sensor_to_actuator.count, want.len() as u64);
        assert_eq!(r.files_left, 0);
        assert_clean(&r.domain_prefix);
        eprintln!(
            "{kind}: {:.0} samples/s, sensor-to-actuator p50 {:.1} µs",
            plant.samples_per_second, plant.latency.sensor_to_actuator.p50_us
        );
    }
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn two_runs_at_the_same_time_do_not_interfere() {
    let out = temp_dir("parallel");
    let a = scenario(3.0);
    let mut b = scenario(3.0);
    b.initial.y += 0.05; // a different trajectory, so crossed wires would show
    let ra = reference(&a, ControllerKind::Cngftsm);
    let rb = reference(&b, ControllerKind::Ibc);
    let (oa, ob) = std::thread::scope(|s| {
        let ta = s.spawn(|| {
            amsim_ipc::run(&options(
                Mode::Lockstep,
                ControllerKind::Cngftsm,
                a.clone(),
                &out,
            ))
            .unwrap()
        });
        let tb = s.spawn(|| {
            amsim_ipc::run(&options(
                Mode::Lockstep,
                ControllerKind::Ibc,
                b.clone(),
                &out,
            ))
            .unwrap()
        });
        (ta.join().unwrap(), tb.join().unwrap())
    });
    assert_ne!(oa.report.domain_prefix, ob.report.domain_prefix);
    for (o, want, name) in [(&oa, &ra, "cngftsm"), (&ob, &rb, "ibc")] {
        assert!(o.report.failure.is_none(), "{name}: {:?}", o.report.failure);
        assert_eq!(o.rows.len(), want.len(), "{name}");
        assert_bit_identical_prefix(&o.rows, want, name);
        assert_clean(&o.report.domain_prefix);
    }
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn lockstep_with_noise_rotors_and_mismatch_equals_the_in_process_loop() {
    let out = temp_dir("lockstep-realism");
    let mut sc = scenario(3.0);
    sc.sensors.seed = 99;
    sc.sensors.attitude = amsim_plant::AttitudeNoise::Uniform;
    sc.sensors.position_sigma = 0.002;
    sc.actuators.enabled = true;
    sc.actuators.thrust_max = 12.0;
    sc.mismatch.mass = 1.05;
    sc.mismatch.disturbance = 0.9;
    let want = reference(&sc, ControllerKind::Cngftsm);
    let paper = reference(&scenario(3.0), ControllerKind::Cngftsm);
    assert_ne!(want[1000].U1.to_bits(), paper[1000].U1.to_bits());
    let outcome = amsim_ipc::run(&options(
        Mode::Lockstep,
        ControllerKind::Cngftsm,
        sc.clone(),
        &out,
    ))
    .unwrap();
    assert!(
        outcome.report.failure.is_none(),
        "{:?}",
        outcome.report.failure
    );
    assert_eq!(outcome.rows.len(), want.len());
    assert_bit_identical_prefix(&outcome.rows, &want, "cngftsm with realism options");
    std::fs::remove_dir_all(out).unwrap();
}
