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

/// The wall scenario through both FMUs: the plant's `contact.*` parameters, the custom lateral
/// wind, the phased references fed through the controller's inputs, and the board sensor's
/// `F_meas` wired plant → controller for `options.force_feedback = measured` — bit-identical to
/// the in-process run, including the sensor's hold and noise.
#[test]
fn the_wall_scenario_with_measured_force_feedback_is_bit_identical() {
    use fmi::fmi2::instance::Common;
    let plant = Fmu::load("amsim_plant");
    let ctl = Fmu::load("amsim_controller");
    let mut sc = Scenario::parse(
        amsim_controller::scenario::WALL_TOML,
        "wall",
        &[
            "options.force_feedback=measured".into(),
            "simulation.duration=20".into(),
        ],
    )
    .unwrap();
    sc.simulation.duration = 20.0;
    let c = &sc.contact;
    let mut p = plant.import.instantiate_cs("plant", false, true).unwrap();
    let reals: Vec<(&str, f64)> = vec![
        ("initial.x", sc.initial.x),
        ("contact.point.x", c.point[0]),
        ("contact.point.y", c.point[1]),
        ("contact.point.z", c.point[2]),
        ("contact.normal.x", c.normal[0]),
        ("contact.normal.y", c.normal[1]),
        ("contact.normal.z", c.normal[2]),
        ("contact.arm_length", c.arm_length),
        ("contact.stiffness", c.stiffness),
        ("contact.damping", c.damping),
        ("contact.friction", c.friction),
        ("contact.friction_velocity", c.friction_velocity),
        ("contact.sensor.rate", c.sensor.rate),
        ("contact.sensor.noise", c.sensor.noise),
    ];
    for (name, v) in &reals {
        Common::set_real(&mut p, &[plant.vr[*name]], &[*v]).unwrap();
    }
    Common::set_boolean(&mut p, &[plant.vr["contact.enabled"]], &[1]).unwrap();
    Common::set_integer(
        &mut p,
        &[plant.vr["contact.sensor.seed"]],
        &[c.sensor.seed as i32],
    )
    .unwrap();
    let wind = r#"y = [{ kind = "constant", value = 1.0 }, { kind = "sinusoid", amplitude = 0.6, omega = 1.3 }, { kind = "sinusoid", amplitude = 0.3, omega = 4.1, phase = 1.0 }]
phi = [{ kind = "constant", value = 0.1 }, { kind = "sinusoid", amplitude = 0.1, omega = 1.3 }]"#;
    for (name, v) in [
        ("disturbance.profile", "custom"),
        ("disturbance.custom", wind),
    ] {
        let v = std::ffi::CString::new(v).unwrap();
        Common::set_string(&mut p, &[plant.vr[name]], &[v]).unwrap();
    }
    Common::setup_experiment(&mut p, None, 0.0, None).unwrap();
    Common::enter_initialization_mode(&mut p).unwrap();
    Common::exit_initialization_mode(&mut p).unwrap();
    let mut k = ctl
        .import
        .instantiate_cs("controller", false, true)
        .unwrap();
    Common::set_boolean(&mut k, &[ctl.vr["external_references"]], &[1]).unwrap();
    let v = std::ffi::CString::new("measured").unwrap();
    Common::set_string(&mut k, &[ctl.vr["options.force_feedback"]], &[v]).unwrap();
    Common::setup_experiment(&mut k, None, 0.0, None).unwrap();
    Common::enter_initialization_mode(&mut k).unwrap();
    Common::exit_initialization_mode(&mut k).unwrap();
    let mut lp = Loop::wire(&plant, &ctl, p, k);
    let ref_vr = ctl.vrs(&["x_d", "y_d", "z_d", "psi_d", "F_d_ref", "dF_d_ref"]);
    let mode_vr = [ctl.vr["force_mode"]];
    let (fm_out, fm_in) = (plant.vr["F_meas"], ctl.vr["F_meas"]);
    let mut rows = Vec::new();
    loop {
        let r = sc.reference.at(lp.k as f64 * lp.h);
        let v = [r.pos[0], r.pos[1], r.pos[2], r.psi, r.force, r.force_rate];
        Common::set_real(&mut lp.ctl, &ref_vr, &v).unwrap();
        Common::set_boolean(&mut lp.ctl, &mode_vr, &[r.force_mode as i32]).unwrap();
        let mut f = [0.0];
        Common::get_real(&mut lp.plant, &[fm_out], &mut f).unwrap();
        Common::set_real(&mut lp.ctl, &[fm_in], &f).unwrap();
        rows.push(lp.exchange());
        if lp.k == sc.intervals() {
            break;
        }
        lp.step();
    }
    let want = simulate(&sc, ControllerKind::Cngftsm);
    assert!(want.rows.iter().any(|r| r.F_contact > 4.0));
    if let Some(d) = first_difference(&rows, &want.rows) {
        panic!("wall: {d}");
    }
}
