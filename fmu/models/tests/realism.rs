//! The plant FMU's realism parameters (sensor noise, rotors, mismatch): the FMU loop equals the
//! in-process loop bit for bit — the state outputs are the noisy measurement, every other
//! column the same — and the FMU state (rotor lag states included) saves, serializes and
//! restores exactly.

mod support;

use amsim_controller::{ClosedLoop, ControllerKind, Sample, Scenario, COLUMNS};
use amsim_plant::{AttitudeNoise, STATE_NAMES};
use fmi::fmi2::instance::{Common, InstanceCS};
use fmi::traits::FmiStatus;
use support::{Fmu, Loop};

fn scenario() -> Scenario {
    let mut sc = Scenario::paper();
    sc.simulation.duration = 4.0;
    sc.sensors.seed = 7;
    sc.sensors.attitude = AttitudeNoise::Uniform;
    sc.sensors.position_sigma = 0.002;
    sc.actuators.enabled = true;
    sc.actuators.tau = 0.03;
    sc.actuators.thrust_max = 12.0;
    sc.mismatch.mass = 1.1;
    sc.mismatch.inertia = 0.9;
    sc.mismatch.disturbance = 0.8;
    sc
}

fn realistic_plant(plant: &Fmu) -> InstanceCS {
    let mut p = plant.import.instantiate_cs("plant", false, true).unwrap();
    let real = |p: &mut InstanceCS, k: &str, v: f64| {
        Common::set_real(p, &[plant.vr[k]], &[v]).unwrap();
    };
    Common::set_integer(&mut p, &[plant.vr["sensors.seed"]], &[7]).unwrap();
    let uniform = std::ffi::CString::new("uniform").unwrap();
    Common::set_string(&mut p, &[plant.vr["sensors.attitude"]], &[uniform]).unwrap();
    real(&mut p, "sensors.position_sigma", 0.002);
    Common::set_boolean(&mut p, &[plant.vr["actuators.enabled"]], &[1]).unwrap();
    real(&mut p, "actuators.tau", 0.03);
    real(&mut p, "actuators.thrust_max", 12.0);
    real(&mut p, "mismatch.mass", 1.1);
    real(&mut p, "mismatch.inertia", 0.9);
    real(&mut p, "mismatch.disturbance", 0.8);
    Common::setup_experiment(&mut p, None, 0.0, None).unwrap();
    Common::enter_initialization_mode(&mut p).unwrap();
    Common::exit_initialization_mode(&mut p).unwrap();
    p
}

/// The in-process rows, with the state columns replaced by what the sensors reported (the FMU
/// publishes the measurement).
fn in_process(sc: &Scenario) -> Vec<Sample> {
    let mut lp = ClosedLoop::new(sc, ControllerKind::Cngftsm);
    let mut rows = Vec::new();
    loop {
        let meas = lp.plant.measure(lp.k());
        let Some((row, r)) = lp.step_logged() else {
            break;
        };
        r.expect("the realistic run stays finite");
        let mut v = row.values();
        for (i, name) in STATE_NAMES.iter().enumerate() {
            let col = COLUMNS.iter().position(|c| c == name).unwrap();
            v[col] = meas.state.0[i];
        }
        rows.push(Sample::from_values(&v));
    }
    rows
}

#[test]
fn the_fmu_loop_with_noise_rotors_and_mismatch_equals_the_in_process_loop() {
    let plant = Fmu::load("amsim_plant");
    let ctl = Fmu::load("amsim_controller");
    let sc = scenario();
    let want = in_process(&sc);
    let p = realistic_plant(&plant);
    let c = ctl.start("controller", &[("controller", "cngftsm")]);
    let mut lp = Loop::wire(&plant, &ctl, p, c);
    let got = lp.run_to(sc.intervals());
    if let Some(d) = support::first_difference(&got, &want) {
        panic!("{d}");
    }
    // The options are really on: the paper run is different.
    let paper = amsim_controller::simulate(
        &Scenario {
            simulation: sc.simulation,
            ..Scenario::paper()
        },
        ControllerKind::Cngftsm,
    );
    assert_ne!(got[2000].U1.to_bits(), paper.rows[2000].U1.to_bits());
}

#[test]
fn fmu_state_with_rotor_lag_restores_and_deserializes_exactly() {
    let plant = Fmu::load("amsim_plant");
    let ctl = Fmu::load("amsim_controller");
    let p = realistic_plant(&plant);
    let c = ctl.start("controller", &[("controller", "cngftsm")]);
    let mut lp = Loop::wire(&plant, &ctl, p, c);
    lp.run_to(1500);
    let ps = lp.plant.get_fmu_state().unwrap();
    let cs = lp.ctl.get_fmu_state().unwrap();
    lp.step();
    let first = lp.run_to(2500);
    assert!(lp.plant.set_fmu_state(&ps).ok().is_ok());
    assert!(lp.ctl.set_fmu_state(&cs).ok().is_ok());
    lp.k = 1500;
    lp.step();
    let second = lp.run_to(2500);
    if let Some(d) = support::first_difference(&second, &first) {
        panic!("restored: {d}");
    }
    // Into a fresh (paper-configured) pair: the parameters and rotor states come with the blob.
    let pb = lp.plant.serialize_fmu_state(&ps).unwrap();
    let cb = lp.ctl.serialize_fmu_state(&cs).unwrap();
    let mut fresh = Loop::new(&plant, &ctl, "cngftsm");
    let ps2 = fresh.plant.deserialize_fmu_state(&pb).unwrap();
    let cs2 = fresh.ctl.deserialize_fmu_state(&cb).unwrap();
    assert!(fresh.plant.set_fmu_state(&ps2).ok().is_ok());
    assert!(fresh.ctl.set_fmu_state(&cs2).ok().is_ok());
    fresh.k = 1500;
    fresh.step();
    let third = fresh.run_to(2500);
    if let Some(d) = support::first_difference(&third, &first) {
        panic!("deserialized: {d}");
    }
}
