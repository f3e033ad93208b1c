//! The two FMUs wired Gauss-Seidel through the `fmi` 0.8 crate reproduce the in-process run
//! (`amsim_controller::simulate`, what `amsim simulate` writes) bit for bit, for every
//! controller, over the full 50 s paper scenario.

mod support;

use amsim_controller::{simulate, ControllerKind, Scenario};
use support::{first_difference, Fmu, Loop};

#[test]
fn every_controller_is_bit_identical_to_the_in_process_run() {
    let plant = Fmu::load("amsim_plant");
    let ctl = Fmu::load("amsim_controller");
    let sc = Scenario::paper();
    for kind in ControllerKind::ALL {
        let want = simulate(&sc, kind);
        assert!(want.divergence.is_none(), "{kind} diverges in-process");
        let mut lp = Loop::new(&plant, &ctl, kind.name());
        let got = lp.run_to(sc.intervals());
        if let Some(d) = first_difference(&got, &want.rows) {
            panic!("{kind}: {d}");
        }
        println!("{kind}: {} rows bit-identical", got.len());
    }
}

/// With `external_references = true` and the paper's references fed through the inputs (as a
/// reference-generator FMU would), the loop is still bit-identical to the in-process run.
#[test]
fn external_references_fed_through_the_inputs_give_the_same_run() {
    use amsim_controller::reference::ReferenceConfig;
    use fmi::fmi2::instance::Common;
    let plant = Fmu::load("amsim_plant");
    let ctl = Fmu::load("amsim_controller");
    let mut sc = Scenario::paper();
    sc.simulation.duration = 22.0; // approach, the switch to force mode, the ramp's end
    let p = plant.start("plant", &[]);
    let mut c = ctl
        .import
        .instantiate_cs("controller", false, true)
        .unwrap();
    Common::set_boolean(&mut c, &[ctl.vr["external_references"]], &[1]).unwrap();
    Common::setup_experiment(&mut c, None, 0.0, None).unwrap();
    Common::enter_initialization_mode(&mut c).unwrap();
    Common::exit_initialization_mode(&mut c).unwrap();
    let mut lp = Loop::wire(&plant, &ctl, p, c);
    let ref_vr = ctl.vrs(&["x_d", "y_d", "z_d", "psi_d", "F_d_ref", "dF_d_ref"]);
    let mode_vr = [ctl.vr["force_mode"]];
    let refs = ReferenceConfig::default();
    let mut rows = Vec::new();
    loop {
        let r = refs.at(lp.k as f64 * lp.h);
        let v = [r.pos[0], r.pos[1], r.pos[2], r.psi, r.force, r.force_rate];
        Common::set_real(&mut lp.ctl, &ref_vr, &v).unwrap();
        Common::set_boolean(&mut lp.ctl, &mode_vr, &[r.force_mode as i32]).unwrap();
        rows.push(lp.exchange());
        if lp.k == sc.intervals() {
            break;
        }
        lp.step();
    }
    let want = simulate(&sc, ControllerKind::Cngftsm);
    if let Some(d) = first_difference(&rows, &want.rows) {
        panic!("external references: {d}");
    }
}
