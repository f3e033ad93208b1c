//! Bad calls through the real shared libraries never crash the host: each returns `fmi2Error`
//! with a logged message naming what was wrong, and the instance is usable again after
//! `fmi2Reset`. Messages are captured through the `fmi` crate's logger, which forwards the
//! FMU's log to the `log` facade (one test-binary-wide capture, tests serialized by a lock).

mod support;

use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::Fmi2Error;
use fmi::traits::FmiImport;
use std::ffi::CString;
use std::sync::{Mutex, OnceLock};
use support::{lock, Fmu, Loop};

struct Capture(Mutex<Vec<String>>);

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, r: &log::Record) {
        if r.module_path() == Some("logger") {
            self.0.lock().unwrap().push(format!("{}", r.args()));
        }
    }
    fn flush(&self) {}
}

fn capture() -> &'static Capture {
    static C: OnceLock<&'static Capture> = OnceLock::new();
    C.get_or_init(|| {
        let c: &'static Capture = Box::leak(Box::new(Capture(Mutex::new(Vec::new()))));
        log::set_logger(c).expect("logger");
        log::set_max_level(log::LevelFilter::Trace);
        c
    })
}

/// The messages logged while running `f`.
fn logged(f: impl FnOnce()) -> Vec<String> {
    let c = capture();
    c.0.lock().unwrap().clear();
    f();
    std::mem::take(&mut *c.0.lock().unwrap())
}

fn has(msgs: &[String], parts: &[&str]) -> bool {
    msgs.iter().any(|m| parts.iter().all(|p| m.contains(p)))
}

fn init(inst: &mut InstanceCS) {
    Common::setup_experiment(inst, None, 0.0, None).unwrap();
    Common::enter_initialization_mode(inst).unwrap();
    Common::exit_initialization_mode(inst).unwrap();
}

/// After `fmi2Reset` and a new initialization the controller computes sample 0 again.
fn usable_after_reset(ctl: &Fmu, inst: &mut InstanceCS) {
    Common::reset(inst).expect("reset");
    init(inst);
    let mut u = [0.0];
    Common::get_real(inst, &ctl.vrs(&["U1"]), &mut u).expect("get after reset");
    assert!(u[0].is_finite() && u[0] > 0.0);
    CoSimulation::do_step(inst, 0.0, 0.001, true).expect("step after reset");
}

#[test]
fn do_step_before_initialization_is_refused() {
    let _g = lock();
    let ctl = Fmu::load("amsim_controller");
    let mut inst = ctl.import.instantiate_cs("c", false, true).unwrap();
    let msgs = logged(|| assert!(CoSimulation::do_step(&inst, 0.0, 0.001, true).is_err()));
    assert!(
        has(&msgs, &["fmi2DoStep", "not allowed in state instantiated"]),
        "{msgs:?}"
    );
    let msgs = logged(|| assert!(Common::get_real(&mut inst, &[0], &mut [0.0]).is_err()));
    assert!(has(&msgs, &["fmi2GetReal", "not allowed"]), "{msgs:?}");
    init(&mut inst);
    CoSimulation::do_step(&inst, 0.0, 0.001, true).expect("after initialization");
}

#[test]
fn unknown_and_mistyped_value_references_are_named() {
    let _g = lock();
    let ctl = Fmu::load("amsim_controller");
    let mut inst = ctl.import.instantiate_cs("c", false, true).unwrap();
    init(&mut inst);
    let msgs = logged(|| assert!(Common::get_real(&mut inst, &[99_999], &mut [0.0]).is_err()));
    assert!(
        has(&msgs, &["fmi2GetReal", "unknown value reference 99999"]),
        "{msgs:?}"
    );
    usable_after_reset(&ctl, &mut inst);
    let vr = ctl.vr["controller"];
    let msgs = logged(|| assert!(Common::set_real(&mut inst, &[vr], &[1.0]).is_err()));
    assert!(
        has(&msgs, &["`controller`", "a String, not a Real"]),
        "{msgs:?}"
    );
    usable_after_reset(&ctl, &mut inst);
    let u1 = ctl.vr["U1"];
    let msgs = logged(|| assert!(Common::set_real(&mut inst, &[u1], &[1.0]).is_err()));
    assert!(
        has(&msgs, &["`U1`", "is an output and cannot be set"]),
        "{msgs:?}"
    );
    usable_after_reset(&ctl, &mut inst);
    // A fixed parameter (the observer gains feed the precomputed ESO discretization) after
    // initialization; a tunable one (the law gains) is accepted there (fmu/models/tests/tunable.rs).
    let eta = ctl.vr["observer.eta1"];
    let msgs = logged(|| assert!(Common::set_real(&mut inst, &[eta], &[-12.0]).is_err()));
    assert!(
        has(&msgs, &["`observer.eta1`", "fixed parameter"]),
        "{msgs:?}"
    );
    usable_after_reset(&ctl, &mut inst);
}

#[test]
fn a_wrong_guid_gives_no_instance_and_a_message() {
    let _g = lock();
    let ctl = Fmu::load("amsim_controller");
    let binding = ctl.import.binding("amsim_controller").unwrap();
    let name = CString::new("wrong").unwrap();
    let guid = CString::new("amsim-plant-fmi2-v0").unwrap();
    let res = CString::new("file:///nowhere").unwrap();
    let callbacks = fmi::fmi2::CallbackFunctions::default();
    let msgs = logged(|| {
        let c = unsafe {
            binding.fmi2Instantiate(
                name.as_ptr(),
                fmi::fmi2::binding::fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                res.as_ptr(),
                &callbacks as *const _ as _,
                0,
                0,
            )
        };
        assert!(c.is_null(), "instantiated with a wrong GUID");
    });
    assert!(
        has(&msgs, &["GUID mismatch", "amsim-plant-fmi2-v0"]),
        "{msgs:?}"
    );
}

#[test]
fn nan_and_infinite_inputs_are_rejected_and_reset_recovers() {
    let _g = lock();
    let ctl = Fmu::load("amsim_controller");
    let plant = Fmu::load("amsim_plant");
    let mut inst = ctl.import.instantiate_cs("c", false, true).unwrap();
    init(&mut inst);
    for (name, bad) in [
        ("theta", f64::NAN),
        ("vz", f64::INFINITY),
        ("x_d", f64::NEG_INFINITY),
    ] {
        let vr = ctl.vr[name];
        let msgs = logged(|| assert!(Common::set_real(&mut inst, &[vr], &[bad]).is_err()));
        assert!(
            has(
                &msgs,
                &[&format!("`{name}` (value reference {vr})"), "non-finite"]
            ),
            "{msgs:?}"
        );
        // Error state: stepping is refused until reset.
        assert!(CoSimulation::do_step(&inst, 0.0, 0.001, true).is_err());
        usable_after_reset(&ctl, &mut inst);
    }
    let mut p = plant.import.instantiate_cs("p", false, true).unwrap();
    init(&mut p);
    let vr = plant.vr["U1"];
    let msgs = logged(|| assert!(Common::set_real(&mut p, &[vr], &[f64::NAN]).is_err()));
    assert!(has(&msgs, &["`U1`", "non-finite"]), "{msgs:?}");
}

/// The direct path of `fmi2SetReal`/`fmi2GetReal` (a call whose references all lie in the
/// block of every Real input or every Real output, as the FMU master's per-sample calls) and
/// the variable-table path (the same call with one reference outside the block: a tunable
/// parameter set to the value it has, an input read back) give the same bits, sample after
/// sample, for every Real output.
#[test]
fn the_direct_value_path_equals_the_variable_table_path() {
    let _g = lock();
    let ctl = Fmu::load("amsim_controller");
    let mut direct = ctl.import.instantiate_cs("direct", false, true).unwrap();
    let mut table = ctl.import.instantiate_cs("table", false, true).unwrap();
    for inst in [&mut direct, &mut table] {
        Common::set_boolean(inst, &[ctl.vr["external_references"]], &[1]).unwrap();
        init(inst);
    }
    let mut in_names: Vec<&str> = support::STATE.to_vec();
    in_names.extend([
        "F_meas", "x_d", "y_d", "z_d", "psi_d", "F_d_ref", "dF_d_ref",
    ]);
    let out_names = [
        "U1",
        "U2",
        "U3",
        "U4",
        "ux_cmd",
        "uy_cmd",
        "uz_cmd",
        "phi_d",
        "theta_d",
        "F_d",
        "Dhat_x_m",
        "Dhat_y_m",
        "Dhat_z_m",
        "Lhat_phi",
        "Lhat_theta",
        "Lhat_psi",
        "s_x",
        "s_y",
        "s_z",
        "s_phi",
        "s_theta",
        "s_psi",
    ];
    let in_vr = ctl.vrs(&in_names);
    let out_vr = ctl.vrs(&out_names);
    // Outside the blocks: a tunable parameter (set to the value it has) and an input.
    let mut in_plus = in_vr.clone();
    in_plus.push(ctl.vr["options.force_ki"]);
    let mut ki = [0.0];
    Common::get_real(&mut table, &in_plus[in_vr.len()..], &mut ki).unwrap();
    let mut out_plus = out_vr.clone();
    out_plus.push(ctl.vr["x_d"]);
    let h = 0.001;
    for k in 0..300u32 {
        let t = f64::from(k) * h;
        // A made-up but smooth measured trajectory and references that exercise every input.
        let x: Vec<f64> = (0..in_vr.len() as u32)
            .map(|i| amsim_plant::maths::sin(0.3 * t + 0.1 * f64::from(i)) * 0.2)
            .collect();
        Common::set_real(&mut direct, &in_vr, &x).unwrap();
        let mut x_plus = x.clone();
        x_plus.push(ki[0]);
        Common::set_real(&mut table, &in_plus, &x_plus).unwrap();
        let mut a = vec![0.0; out_vr.len()];
        let mut b = vec![0.0; out_plus.len()];
        Common::get_real(&mut direct, &out_vr, &mut a).unwrap();
        Common::get_real(&mut table, &out_plus, &mut b).unwrap();
        for (i, name) in out_names.iter().enumerate() {
            assert_eq!(a[i].to_bits(), b[i].to_bits(), "sample {k}: {name}");
        }
        assert_eq!(b[out_vr.len()].to_bits(), x[13].to_bits(), "x_d read back");
        // Reading block values alone, or out of order, also takes the direct path.
        let mut u3 = [0.0];
        Common::get_real(&mut direct, &out_vr[2..3], &mut u3).unwrap();
        assert_eq!(u3[0].to_bits(), a[2].to_bits());
        let mut rev = [0.0; 2];
        Common::get_real(&mut direct, &[out_vr[21], out_vr[0]], &mut rev).unwrap();
        assert_eq!(
            (rev[0].to_bits(), rev[1].to_bits()),
            (a[21].to_bits(), a[0].to_bits())
        );
        CoSimulation::do_step(&direct, t, h, true).unwrap();
        CoSimulation::do_step(&table, t, h, true).unwrap();
    }
    // A non-finite value in a direct call names its variable and stores nothing.
    let mut bad = vec![0.0; in_vr.len()];
    bad[4] = f64::NAN;
    let msgs = logged(|| assert!(Common::set_real(&mut direct, &in_vr, &bad).is_err()));
    let want = format!("`theta` (value reference {})", ctl.vr["theta"]);
    assert!(has(&msgs, &[&want, "non-finite"]), "{msgs:?}");
    bad[4] = 0.0;
    bad[17] = f64::INFINITY;
    usable_after_reset(&ctl, &mut direct);
    let msgs = logged(|| assert!(Common::set_real(&mut direct, &in_vr, &bad).is_err()));
    let want = format!("`F_d_ref` (value reference {})", ctl.vr["F_d_ref"]);
    assert!(has(&msgs, &[&want, "non-finite"]), "{msgs:?}");
}

#[test]
fn bad_step_sizes_and_times_are_refused() {
    let _g = lock();
    let ctl = Fmu::load("amsim_controller");
    let plant = Fmu::load("amsim_plant");
    let mut inst = ctl.import.instantiate_cs("c", false, true).unwrap();
    for (t, h, expect) in [
        (0.0, 0.0, "must be positive"),
        (0.0, -0.001, "must be positive"),
        (0.0, f64::NAN, "must be positive"),
        (0.0, 2000.0, "more than fmu.max_samples_per_step = 1000000"),
        (0.005, 0.001, "is not the controller's time"),
    ] {
        init(&mut inst);
        let msgs = logged(|| assert!(CoSimulation::do_step(&inst, t, h, true).is_err()));
        assert!(has(&msgs, &["fmi2DoStep", expect]), "{t} {h}: {msgs:?}");
        Common::reset(&mut inst).unwrap();
    }
    usable_after_reset(&ctl, &mut inst);
    // The plant takes any step up to the bound, on the grid or not.
    let mut p = plant.import.instantiate_cs("p", false, true).unwrap();
    init(&mut p);
    CoSimulation::do_step(&p, 0.0, 0.01, true).expect("ten periods");
    CoSimulation::do_step(&p, 0.01, 0.0015, true).expect("one and a half periods");
    let msgs = logged(|| assert!(CoSimulation::do_step(&p, 0.0115, 5000.0, true).is_err()));
    assert!(has(&msgs, &["fmu.max_samples_per_step"]), "{msgs:?}");
}

/// Work is bounded (docs/scenarios.md, Limits): before the limits, `fmi2DoStep(1e9)` ran 10¹²
/// RK4 steps, `simulation.substeps = 1e9` was accepted and `simulation.h = 1e305` hung the
/// controller's `fmi2EnterInitializationMode` in 2³¹ matrix squarings.
#[test]
fn steps_periods_and_substeps_beyond_the_limits_are_refused() {
    let _g = lock();
    let plant = Fmu::load("amsim_plant");
    let mut p = plant.import.instantiate_cs("p", false, true).unwrap();
    init(&mut p);
    let msgs = logged(|| assert!(CoSimulation::do_step(&p, 0.0, 1e9, true).is_err()));
    assert!(
        has(&msgs, &["fmi2DoStep", "fmu.max_samples_per_step = 1000000"]),
        "{msgs:?}"
    );
    // After the error only fmi2Reset (or a saved state) revives the instance (docs/fmu.md).
    Common::reset(&mut p).unwrap();
    init(&mut p);
    CoSimulation::do_step(&p, 0.0, 0.001, true).expect("one period after the reset");
    Common::reset(&mut p).unwrap();
    Common::set_integer(&mut p, &[plant.vr["simulation.substeps"]], &[1_000_000_000]).unwrap();
    let msgs = logged(|| assert!(Common::enter_initialization_mode(&mut p).is_err()));
    assert!(
        has(&msgs, &["simulation.substeps", "above the limit of 1000"]),
        "{msgs:?}"
    );

    let ctl = Fmu::load("amsim_controller");
    let mut c = ctl.import.instantiate_cs("c", false, true).unwrap();
    Common::set_real(&mut c, &[ctl.vr["simulation.h"]], &[1e305]).unwrap();
    let msgs = logged(|| assert!(Common::enter_initialization_mode(&mut c).is_err()));
    assert!(
        has(&msgs, &["simulation.h", "outside the limits"]),
        "{msgs:?}"
    );
    usable_after_reset(&ctl, &mut c);
}

#[test]
fn invalid_parameters_are_named_at_initialization() {
    let _g = lock();
    let ctl = Fmu::load("amsim_controller");
    let mut inst = ctl.import.instantiate_cs("c", false, true).unwrap();
    Common::set_real(&mut inst, &[ctl.vr["cngftsm.position.epsilon"]], &[-0.5]).unwrap();
    let msgs = logged(|| assert!(Common::enter_initialization_mode(&mut inst).is_err()));
    assert!(
        has(&msgs, &["cngftsm.position.epsilon=-0.5", "> 0"]),
        "{msgs:?}"
    );
    Common::reset(&mut inst).unwrap();
    let kind = CString::new("pid").unwrap();
    Common::set_string(&mut inst, &[ctl.vr["controller"]], &[kind]).unwrap();
    let msgs = logged(|| assert!(Common::enter_initialization_mode(&mut inst).is_err()));
    assert!(has(&msgs, &["parameter controller", "\"pid\""]), "{msgs:?}");
    Common::reset(&mut inst).unwrap();
    let sw = CString::new("smooth").unwrap();
    Common::set_string(&mut inst, &[ctl.vr["options.switching"]], &[sw]).unwrap();
    let msgs = logged(|| assert!(Common::enter_initialization_mode(&mut inst).is_err()));
    assert!(has(&msgs, &["options.switching", "smooth"]), "{msgs:?}");
    usable_after_reset(&ctl, &mut inst);
}

#[test]
fn unsupported_functions_log_and_leave_the_instance_alone() {
    let _g = lock();
    let ctl = Fmu::load("amsim_controller");
    let mut inst = ctl.import.instantiate_cs("c", false, true).unwrap();
    init(&mut inst);
    let msgs = logged(|| {
        assert!(Common::get_directional_derivative(
            &inst,
            &[ctl.vr["U1"]],
            &[ctl.vr["x"]],
            &[1.0],
            &mut [0.0]
        )
        .is_err())
    });
    assert!(
        has(&msgs, &["fmi2GetDirectionalDerivative", "not supported"]),
        "{msgs:?}"
    );
    assert!(CoSimulation::cancel_step(&inst).is_err());
    CoSimulation::do_step(&inst, 0.0, 0.001, true).expect("still usable");
    assert_eq!(
        CoSimulation::last_successful_time(&mut inst).unwrap(),
        0.001
    );
}

/// FMI 2.0 §4.2.3 through the real library: a diverging plant step returns `fmi2Discard`,
/// keeps its last finite state (outputs finite, last successful time = the time of that
/// state), says through `fmi2GetBooleanStatus(fmi2Terminated)` that it wants to stop and logs
/// why; further steps are refused and `fmi2Terminate` is accepted.
#[test]
fn a_diverging_plant_discards_the_step_and_asks_to_terminate() {
    let _g = lock();
    let plant = Fmu::load("amsim_plant");
    let ctl = Fmu::load("amsim_controller");
    let mut p = plant.import.instantiate_cs("p", false, true).unwrap();
    // An absurd inertia: the attitude blows up within a few steps under the paper wind.
    Common::set_real(&mut p, &[plant.vr["plant.ix"]], &[1e-300]).unwrap();
    init(&mut p);
    let c = ctl.start("c", &[]);
    let mut lp = Loop::wire(&plant, &ctl, p, c);
    let mut failed_at = None;
    let msgs = logged(|| {
        for _ in 0..1000 {
            let row = lp.exchange();
            assert!(
                row.values().iter().all(|v| v.is_finite()),
                "non-finite output at {}",
                row.t
            );
            assert!(!CoSimulation::terminated(&mut lp.plant).unwrap());
            let t = lp.k as f64 * lp.h;
            match CoSimulation::do_step(&lp.plant, t, lp.h, true) {
                Ok(_) => {}
                Err(Fmi2Error::Discard) => {
                    failed_at = Some(lp.k);
                    break;
                }
                Err(e) => panic!("the diverging step returned {e:?}, not fmi2Discard"),
            }
            CoSimulation::do_step(&lp.ctl, t, lp.h, true).unwrap();
            lp.k += 1;
        }
    });
    let k = failed_at.expect("the plant never reported the divergence");
    assert!(
        has(
            &msgs,
            &[
                "fmi2DoStep",
                "the plant diverged",
                "non-finite",
                "asks to terminate"
            ]
        ),
        "{msgs:?}"
    );
    assert!(CoSimulation::terminated(&mut lp.plant).unwrap());
    assert_eq!(
        CoSimulation::last_successful_time(&mut lp.plant).unwrap(),
        k as f64 * lp.h
    );
    // The state stayed at the last finite one and further steps are refused.
    let mut x = [0.0; 12];
    Common::get_real(&mut lp.plant, &plant.vrs(&support::STATE), &mut x).unwrap();
    assert!(
        x.iter().all(|v| v.is_finite()),
        "{x:?} after divergence at sample {k}"
    );
    let msgs = logged(|| {
        assert!(matches!(
            CoSimulation::do_step(&lp.plant, k as f64 * lp.h, lp.h, true),
            Err(Fmi2Error::Error)
        ))
    });
    assert!(has(&msgs, &["not allowed in state stepFailed"]), "{msgs:?}");
    Common::terminate(&mut lp.plant).expect("fmi2Terminate after fmi2Discard");
}

/// A diverging plant step of several periods keeps the last finite period: its last successful
/// time lies inside the communication step, and it and the state there are those of the same
/// run stepped one period at a time.
#[test]
fn a_long_diverging_step_keeps_the_last_finite_period() {
    let _g = lock();
    let plant = Fmu::load("amsim_plant");
    let u = plant.vrs(&["U1", "U2", "U3", "U4"]);
    let start = || {
        let mut p = plant.import.instantiate_cs("p", false, true).unwrap();
        // A tiny roll inertia and a roll torque: roll runs away within a fraction of a second.
        Common::set_real(&mut p, &[plant.vr["plant.ix"]], &[1e-6]).unwrap();
        init(&mut p);
        Common::set_real(&mut p, &u, &[17.64, 0.1, 0.0, 0.0]).unwrap();
        p
    };
    let state = |p: &mut InstanceCS| {
        let mut x = [0.0; 12];
        Common::get_real(p, &plant.vrs(&support::STATE), &mut x).unwrap();
        x
    };
    let mut long = start();
    assert!(matches!(
        CoSimulation::do_step(&long, 0.0, 1.0, true),
        Err(Fmi2Error::Discard)
    ));
    let t = CoSimulation::last_successful_time(&mut long).unwrap();
    assert!(t > 0.0 && t < 1.0, "last successful time {t}");
    let x = state(&mut long);
    assert!(x.iter().all(|v| v.is_finite()), "{x:?}");

    let mut short = start();
    let h = 0.001;
    let mut k = 0u32;
    while CoSimulation::do_step(&short, f64::from(k) * h, h, true).is_ok() {
        k += 1;
        assert!(k < 1000, "the one-period run never diverged");
    }
    assert_eq!(CoSimulation::last_successful_time(&mut short).unwrap(), t);
    let y = state(&mut short);
    assert_eq!(x.map(f64::to_bits), y.map(f64::to_bits));
}

/// The controller stepped without its outputs being read (as a Jacobi master does) on
/// measurements that make the command non-finite: the step returns `fmi2Discard`, the sample
/// is not committed (last successful time stays t = 0) and the slave asks to terminate; reading
/// that command is an `fmi2Error`, never a non-finite `fmi2OK`.
#[test]
fn a_diverging_controller_step_discards_without_committing_the_sample() {
    let _g = lock();
    let ctl = Fmu::load("amsim_controller");
    let mut c = ctl.import.instantiate_cs("c", false, true).unwrap();
    init(&mut c);
    let huge = [1e300; 12];
    Common::set_real(&mut c, &ctl.vrs(&support::STATE), &huge).unwrap();
    let msgs = logged(|| {
        assert!(matches!(
            CoSimulation::do_step(&c, 0.0, 0.001, true),
            Err(Fmi2Error::Discard)
        ))
    });
    assert!(
        has(
            &msgs,
            &[
                "fmi2DoStep",
                "the controller diverged at t = 0 s",
                "asks to terminate"
            ]
        ),
        "{msgs:?}"
    );
    assert!(CoSimulation::terminated(&mut c).unwrap());
    assert_eq!(CoSimulation::last_successful_time(&mut c).unwrap(), 0.0);
    let msgs = logged(|| assert!(Common::get_real(&mut c, &ctl.vrs(&["U1"]), &mut [0.0]).is_err()));
    assert!(has(&msgs, &["`U1`", "diverged"]), "{msgs:?}");
}
