//! Tunable parameters of the controller FMU, through the export layer's own API bodies
//! ([`amsim_fmi2::host::Slave`], the code the shared library runs): a law gain or the force
//! set-point changed with `fmi2SetReal` between steps of the Gauss-Seidel loop equals the
//! in-process loop (`ControllerStack`, `PlantStack`) whose controller is rebuilt with the new
//! value at that sample and continues from the same observer and law state, bit for bit; a
//! fixed parameter set after initialization is refused naming it; a tunable value outside the
//! validator's range is refused at the next read naming it.

use amsim_controller::closed_loop::{ControllerStack, PlantStack};
use amsim_controller::signals::Command;
use amsim_controller::{ControllerKind, Scenario};
use amsim_fmi2::host::Slave;
use amsim_fmi2::variable::{Causality, Variability};
use amsim_fmi2::VariableTable;
use amsim_fmu_models::{ControllerFmu, PlantFmu};

fn vr<M: VariableTable>(name: &str) -> u32 {
    M::variables()
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}")) as u32
}

fn vrs<M: VariableTable>(names: &[&str]) -> Vec<u32> {
    names.iter().map(|n| vr::<M>(n)).collect()
}

const U: [&str; 4] = ["U1", "U2", "U3", "U4"];

/// The commands U1–U4 of samples 0 ..= `last` of the FMU pair in the Gauss-Seidel loop
/// (MODEL.md §7), with `change = (sample, parameter, value)` set on the controller with
/// `fmi2SetReal` at that sample, before its exchange.
fn fmu_run(last: u64, change: (u64, &str, f64)) -> Vec<[f64; 4]> {
    let mut plant = Slave::<PlantFmu>::new("plant").unwrap();
    let mut ctl = Slave::<ControllerFmu>::new("controller").unwrap();
    plant.initialize(0.0).unwrap();
    ctl.initialize(0.0).unwrap();
    let state = vrs::<PlantFmu>(&amsim_plant::STATE_NAMES);
    let ctl_state = vrs::<ControllerFmu>(&amsim_plant::STATE_NAMES);
    let (ctl_u, plant_u) = (vrs::<ControllerFmu>(&U), vrs::<PlantFmu>(&U));
    let h = Scenario::paper().simulation.h;
    let mut rows = Vec::new();
    for k in 0..=last {
        if k == change.0 {
            ctl.set_real(&[vr::<ControllerFmu>(change.1)], &[change.2])
                .unwrap();
        }
        let mut x = [0.0; 12];
        plant.get_real(&state, &mut x).unwrap();
        ctl.set_real(&ctl_state, &x).unwrap();
        let mut u = [0.0; 4];
        ctl.get_real(&ctl_u, &mut u).unwrap();
        plant.set_real(&plant_u, &u).unwrap();
        rows.push(u);
        if k < last {
            let t = k as f64 * h;
            plant.do_step(t, h).unwrap();
            ctl.do_step(t, h).unwrap();
        }
    }
    rows
}

/// The same loop in process: at sample `at` the controller becomes the stack of `retuned`,
/// restored to the state the running one has reached.
fn in_process(last: u64, at: u64, retuned: &Scenario) -> Vec<[f64; 4]> {
    let sc = Scenario::paper();
    let kind = ControllerKind::Cngftsm;
    let mut plant = PlantStack::from_scenario(&sc);
    let mut ctl = ControllerStack::from_scenario(&sc, kind);
    let mut applied = Command::default();
    let mut rows = Vec::new();
    for k in 0..=last {
        if k == at {
            let state = ctl.snapshot();
            ctl = ControllerStack::from_scenario(retuned, kind);
            ctl.restore(&state);
        }
        let out = ctl.sample(&plant.measure(k), &applied);
        rows.push(out.command.u);
        if k < last {
            plant.advance(k, &out.command).unwrap();
        }
        applied = out.command;
    }
    rows
}

fn first_difference(got: &[[f64; 4]], want: &[[f64; 4]]) -> Option<String> {
    assert_eq!(got.len(), want.len());
    got.iter().zip(want).enumerate().find_map(|(k, (g, w))| {
        (0..4).find(|&i| g[i].to_bits() != w[i].to_bits()).map(|i| {
            format!(
                "sample {k}, {}: FMU {:?}, in-process {:?}",
                U[i], g[i], w[i]
            )
        })
    })
}

fn retuned(key: &str, value: f64) -> Scenario {
    Scenario::parse("", "retuned", &[format!("{key}={value:?}")]).unwrap()
}

#[test]
fn a_gain_changed_between_steps_acts_from_that_sample_as_in_process() {
    let (last, at) = (8000, 5000);
    let key = "cngftsm.position.lambda";
    let lambda = Scenario::paper().cngftsm.position.lambda;
    let new = 3.0 * lambda;
    let got = fmu_run(last, (at, key, new));
    let want = in_process(last, at, &retuned(key, new));
    assert_eq!(first_difference(&got, &want), None);
    // The change acts exactly from that sample: before it the run is the untuned one, from it
    // on it differs (the y/z channels are off their references while the disturbance ramps).
    let untuned = in_process(last, last + 1, &Scenario::paper());
    assert_eq!(
        first_difference(&got[..at as usize], &untuned[..at as usize]),
        None
    );
    assert!(
        got[at as usize..]
            .iter()
            .zip(&untuned[at as usize..])
            .any(|(a, b)| a != b),
        "tripling {key} changed no command"
    );
}

#[test]
fn the_force_set_point_changed_in_force_mode_acts_from_that_sample_as_in_process() {
    // Force mode starts at 10 s and F_d ramps at 0.5 N/s to 5 N (at 20 s): lower the final
    // force to 3 N at 15 s, mid-ramp (F_d = 2.5 N there).
    let (last, at) = (17_000, 15_000);
    let key = "reference.force_max";
    let got = fmu_run(last, (at, key, 3.0));
    let want = in_process(last, at, &retuned(key, 3.0));
    assert_eq!(first_difference(&got, &want), None);
    let untuned = in_process(last, last + 1, &Scenario::paper());
    assert_ne!(
        got.last(),
        untuned.last(),
        "the set-point change had no effect"
    );
}

#[test]
fn gains_and_set_points_are_tunable_and_model_state_fixed() {
    let vars = ControllerFmu::variables();
    let variability = |name: &str| vars[vr::<ControllerFmu>(name) as usize].variability;
    for p in Scenario::paper().gain_params() {
        assert_eq!(variability(p.key), Variability::Tunable, "{}", p.key);
    }
    for name in [
        "reference.force_max",
        "reference.z_d",
        "options.force_kp",
        "options.force_ki",
    ] {
        assert_eq!(variability(name), Variability::Tunable, "{name}");
    }
    // Observer gains (the ESO's matrix exponential), the sample period, the controller model
    // and the law choice stay fixed.
    for name in [
        "observer.eta1",
        "observer.eta2",
        "observer.eta3",
        "observer.eta4",
        "simulation.h",
        "plant.m",
        "controller",
        "options.eso_input",
    ] {
        assert_eq!(variability(name), Variability::Fixed, "{name}");
    }
    // The plant has no tunable parameter.
    assert!(PlantFmu::variables()
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
        .all(|v| v.variability == Variability::Fixed));
}

#[test]
fn setting_a_fixed_parameter_after_initialization_is_an_error_naming_it() {
    for (name, value) in [
        ("observer.eta1", -30.0),
        ("plant.m", 2.0),
        ("simulation.h", 0.002),
    ] {
        // Before the end of initialization it is accepted.
        let mut ctl = Slave::<ControllerFmu>::new("controller").unwrap();
        ctl.set_real(&[vr::<ControllerFmu>(name)], &[value])
            .unwrap();
        ctl.initialize(0.0).unwrap();
        // After it, refused.
        let e = ctl
            .set_real(&[vr::<ControllerFmu>(name)], &[value])
            .unwrap_err();
        let text = e.to_string();
        assert_eq!(e.status, amsim_fmi2::types::Fmi2Status::Error, "{text}");
        assert!(
            text.contains(&format!("`{name}`")) && text.contains("fixed parameter"),
            "{text}"
        );
    }
    // A tunable one is accepted in the same state.
    let mut ctl = Slave::<ControllerFmu>::new("controller").unwrap();
    ctl.initialize(0.0).unwrap();
    ctl.set_real(&[vr::<ControllerFmu>("cngftsm.attitude.lambda")], &[4.0])
        .unwrap();
}

#[test]
fn a_tunable_value_outside_the_validator_range_is_refused_at_the_next_read_naming_it() {
    let mut ctl = Slave::<ControllerFmu>::new("controller").unwrap();
    ctl.initialize(0.0).unwrap();
    ctl.set_integer(&[vr::<ControllerFmu>("cngftsm.position.p")], &[4])
        .unwrap();
    let mut u = [0.0; 4];
    let e = ctl
        .get_real(&vrs::<ControllerFmu>(&U), &mut u)
        .unwrap_err()
        .to_string();
    assert!(e.contains("cngftsm.position.p"), "{e}");
}
