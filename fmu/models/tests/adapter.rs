//! The generic adapter (`amsim_fmu_models::adapter`) with a model of its own: a probe that
//! counts how often its running loop is built and retuned, driven through the export layer's
//! API bodies (`amsim_fmi2::host::Slave`) and the `Model` trait. This is also the smallest
//! third FMU model: what a model provides is only its `ScenarioModel` implementation.
//!
//! Checked: setting parameters only stores them (nothing is built until initialization; a
//! tunable value set between steps is applied once, at the next read or step, by retuning the
//! running loop, which keeps its sample counter); a fixed parameter changed during
//! initialization rebuilds at the exit; the start time is the first sample of the period grid
//! (and a start time off the grid is refused naming both); the FMU state carries the start
//! time and the model's part, and restores into a fresh instance.

use amsim_controller::Scenario;
use amsim_fmi2::host::Slave;
use amsim_fmi2::store::HasParams;
use amsim_fmi2::{
    param, Access, Causality, Dependencies, Model, ModelError, ModelInfo, Variability, Variable,
    VariableTable,
};
use amsim_fmu_models::adapter::{Adapter, ScenarioModel};
use serde::{Deserialize, Serialize};
use std::cell::Cell;

thread_local! {
    static BUILDS: Cell<u32> = const { Cell::new(0) };
    static RETUNES: Cell<u32> = const { Cell::new(0) };
}

fn builds() -> u32 {
    BUILDS.with(Cell::get)
}
fn retunes() -> u32 {
    RETUNES.with(Cell::get)
}

/// The probe model.
struct Probe;

#[derive(Debug, Clone)]
struct ProbeRun {
    k: u64,
    h: f64,
    x_d: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct ProbeState {
    k: Option<u64>,
}

type ProbeFmu = Adapter<Probe>;

fn output(
    name: &'static str,
    get: fn(&mut ProbeFmu, u32) -> Result<f64, ModelError>,
) -> Variable<ProbeFmu> {
    Variable {
        name,
        description: "probe output",
        causality: Causality::Output,
        variability: Variability::Discrete,
        access: Access::Real {
            unit: None,
            start: 0.0,
            get,
            set: None,
        },
        dependencies: Dependencies::None,
    }
}

static VARIABLES: std::sync::LazyLock<Vec<Variable<ProbeFmu>>> = std::sync::LazyLock::new(|| {
    vec![
        param!(Real "simulation.h", None, 0.001, "sample period"),
        param!(tunable Real "reference.x_d", None, 0.0, "a tunable scenario key"),
        output("x_d_now", |m, _| m.running().map(|r| r.x_d)),
        output("t_now", |m, _| m.running().map(|r| r.k as f64 * r.h)),
    ]
});

impl ScenarioModel for Probe {
    const NAME: &'static str = "probe";
    const INFO: ModelInfo = ModelInfo {
        model_name: "probe",
        model_identifier: "probe",
        guid: "probe-v1",
        description: "counts builds and retunes",
        version: "0",
        author: "test",
        license: "MIT",
        copyright: "test",
        default_experiment: (0.0, 1.0, 0.25),
        units: &[],
    };
    type Inputs = ();
    type Config = Scenario;
    type Run = ProbeRun;
    type State = ProbeState;

    fn variables() -> &'static [Variable<ProbeFmu>] {
        VARIABLES.as_slice()
    }
    fn is_scenario_key(_: &str) -> bool {
        true
    }
    fn configure(_: &ProbeFmu, scenario: Scenario) -> Result<Scenario, ModelError> {
        Ok(scenario)
    }
    fn period(sc: &Scenario) -> f64 {
        sc.simulation.h
    }
    fn start(sc: Scenario, k: u64) -> ProbeRun {
        BUILDS.with(|b| b.set(b.get() + 1));
        ProbeRun {
            k,
            h: sc.simulation.h,
            x_d: sc.reference.x_d,
        }
    }
    fn retune(run: &mut ProbeRun, _: &mut (), sc: Scenario) -> Result<(), Scenario> {
        RETUNES.with(|r| r.set(r.get() + 1));
        run.x_d = sc.reference.x_d;
        Ok(())
    }
    fn do_step(m: &mut ProbeFmu, _t: f64, _step: f64) -> Result<(), ModelError> {
        m.running()?.k += 1;
        Ok(())
    }
    fn time(run: &ProbeRun) -> f64 {
        run.k as f64 * run.h
    }
    fn save(_: &(), run: Option<&ProbeRun>) -> ProbeState {
        ProbeState {
            k: run.map(|r| r.k),
        }
    }
    fn has_run(s: &ProbeState) -> bool {
        s.k.is_some()
    }
    fn restore(_: &mut (), run: Option<&mut ProbeRun>, s: &ProbeState) {
        if let (Some(run), Some(k)) = (run, s.k) {
            run.k = k;
        }
    }
}

fn vr(name: &str) -> u32 {
    ProbeFmu::variables()
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}")) as u32
}

fn read(s: &mut Slave<ProbeFmu>, name: &str) -> f64 {
    let mut v = [0.0];
    s.get_real(&[vr(name)], &mut v).unwrap();
    v[0]
}

#[test]
fn a_set_only_stores_and_the_next_read_or_step_applies_it_once() {
    let mut s = Slave::<ProbeFmu>::new("probe").unwrap();
    for h in [0.5, 0.1, 0.25] {
        s.set_real(&[vr("simulation.h")], &[h]).unwrap();
    }
    s.set_real(&[vr("reference.x_d")], &[1.5]).unwrap();
    assert_eq!(
        (builds(), retunes()),
        (0, 0),
        "nothing is built before initialization"
    );
    s.initialize(0.5).unwrap();
    assert_eq!((builds(), retunes()), (1, 0));
    assert_eq!(read(&mut s, "x_d_now"), 1.5);
    assert_eq!(
        read(&mut s, "t_now"),
        0.5,
        "the start time is sample 2 of h = 0.25"
    );
    s.do_step(0.5, 0.25).unwrap();
    // Tunable values set between steps: stored, then applied once by retuning.
    for x in [2.0, 3.0, 4.0] {
        s.set_real(&[vr("reference.x_d")], &[x]).unwrap();
    }
    assert_eq!((builds(), retunes()), (1, 0));
    assert_eq!(read(&mut s, "x_d_now"), 4.0);
    assert_eq!(read(&mut s, "x_d_now"), 4.0);
    assert_eq!((builds(), retunes()), (1, 1));
    assert_eq!(
        read(&mut s, "t_now"),
        0.75,
        "the retuned loop keeps its sample"
    );
    s.set_real(&[vr("reference.x_d")], &[5.0]).unwrap();
    s.do_step(0.75, 0.25).unwrap();
    assert_eq!((builds(), retunes()), (1, 2), "the step applied it");
    assert_eq!((read(&mut s, "x_d_now"), read(&mut s, "t_now")), (5.0, 1.0));
    // A fixed parameter may not be set now (the export layer refuses it).
    assert!(s.set_real(&[vr("simulation.h")], &[0.5]).is_err());
}

#[test]
fn a_fixed_parameter_changed_during_initialization_rebuilds_at_its_exit() {
    let mut m = <ProbeFmu as Model>::new();
    m.enter_initialization(0.0).unwrap();
    assert_eq!(builds(), 1);
    m.params_mut()
        .set(vr("simulation.h"), amsim_fmi2::snapshot::Value::Real(0.5));
    assert_eq!(builds(), 1);
    m.exit_initialization().unwrap();
    assert_eq!((builds(), retunes()), (2, 0));
    assert_eq!(m.run().map(|r| r.h), Some(0.5));
    m.exit_initialization().unwrap();
    assert_eq!(builds(), 2, "nothing changed: no rebuild");
}

#[test]
fn a_start_time_off_the_grid_is_refused_naming_it_and_the_period() {
    let mut m = <ProbeFmu as Model>::new();
    m.params_mut()
        .set(vr("simulation.h"), amsim_fmi2::snapshot::Value::Real(0.25));
    assert_eq!(m.time(), 0.0);
    let e = m.enter_initialization(0.3).unwrap_err().to_string();
    assert!(
        e.contains("start time 0.3 s") && e.contains("simulation.h = 0.25 s"),
        "{e}"
    );
    assert_eq!(
        m.time(),
        0.3,
        "before the loop is built, the time is the start time"
    );
    m.enter_initialization(1.25).unwrap();
    assert_eq!(m.time(), 1.25);
}

#[test]
fn the_state_frame_is_the_start_time_then_the_model_part_and_it_restores() {
    let mut m = <ProbeFmu as Model>::new();
    m.params_mut()
        .set(vr("simulation.h"), amsim_fmi2::snapshot::Value::Real(0.25));
    m.enter_initialization(0.5).unwrap();
    m.exit_initialization().unwrap();
    m.do_step(0.5, 0.25).unwrap();
    let saved = m.save();
    assert_eq!((saved.start_time, saved.model.k), (0.5, Some(3)));
    // Postcard: the start time's 8 bytes, then the model's fields.
    let bytes = postcard::to_allocvec(&saved).unwrap();
    let model = postcard::to_allocvec(&saved.model).unwrap();
    assert_eq!(bytes[..8], 0.5f64.to_le_bytes());
    assert_eq!(bytes[8..], model[..]);
    let mut fresh = <ProbeFmu as Model>::new();
    fresh
        .params_mut()
        .set(vr("simulation.h"), amsim_fmi2::snapshot::Value::Real(0.25));
    fresh.restore(&saved).unwrap();
    assert_eq!(fresh.time(), 0.75);
    // A state saved before initialization restores to "not built".
    let unbuilt = <ProbeFmu as Model>::new().save();
    fresh.restore(&unbuilt).unwrap();
    assert!(fresh.run().is_none());
    assert_eq!(fresh.time(), 0.0);
}
