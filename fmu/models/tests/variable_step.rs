//! Any communication step (MODEL.md §7, docs/fmu.md "Timing contract"), run in process through
//! the export layer's own API bodies (`amsim_fmi2::host::Slave`, the code of the libraries):
//!
//! - the controller samples on its own grid: a step [t, t + Δ) runs every sample t_k in it
//!   from the inputs set at t, and between samples it holds the last sample's output; checked
//!   against `ControllerStack::sample` driven by hand with those held inputs;
//! - the plant integrates to the exact communication point, cut at the samples: checked
//!   against `PlantStack::advance` / `advance_part` called by hand, and against the 1 ms run at
//!   the grid points (whole periods are the same steps, bit for bit; a cut period agrees to the
//!   integrator's accuracy);
//! - a step of exactly h is the one-sample step of before; a step over the
//!   `fmu.max_samples_per_step` bound is refused and changes nothing.

use amsim_controller::closed_loop::{ControllerStack, PlantStack};
use amsim_controller::signals::{Command, Measurement};
use amsim_controller::{ControllerKind, Scenario};
use amsim_fmi2::host::Slave;
use amsim_fmi2::VariableTable;
use amsim_fmu_models::{ControllerFmu, PlantFmu};
use amsim_plant::State;

fn vrs<M: VariableTable>(names: &[&str]) -> Vec<u32> {
    names
        .iter()
        .map(|n| M::variables().iter().position(|v| v.name == *n).unwrap() as u32)
        .collect()
}

const U: [&str; 4] = ["U1", "U2", "U3", "U4"];

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// A measured state near the paper's start, so the law produces non-trivial commands.
fn measurement() -> [f64; 12] {
    let mut x = Scenario::paper().initial.state().0;
    x[1] += 0.3;
    x[2] += 0.2;
    x[4] = 0.01;
    x
}

/// The in-process controller fed the same measurement at every sample: the commands of
/// samples 0 ..= last.
fn held_input_commands(x: [f64; 12], last: u64) -> Vec<[f64; 4]> {
    let sc = Scenario::paper();
    let mut ctl = ControllerStack::from_scenario(&sc, ControllerKind::Cngftsm);
    let mut applied = Command::default();
    (0..=last)
        .map(|k| {
            let meas = Measurement {
                t: k as f64 * sc.simulation.h,
                state: State(x),
                force: 0.0,
            };
            let out = ctl.sample(&meas, &applied);
            applied = out.command;
            out.command.u
        })
        .collect()
}

fn controller(x: [f64; 12]) -> Slave<ControllerFmu> {
    let mut c = Slave::<ControllerFmu>::new("c").unwrap();
    c.initialize(0.0).unwrap();
    c.set_real(&vrs::<ControllerFmu>(&amsim_plant::STATE_NAMES), &x)
        .unwrap();
    c
}

fn read_u(c: &mut Slave<ControllerFmu>) -> [f64; 4] {
    let mut u = [0.0; 4];
    c.get_real(&vrs::<ControllerFmu>(&U), &mut u).unwrap();
    u
}

#[test]
fn the_controller_samples_on_its_own_grid_whatever_the_step() {
    let x = measurement();
    let want = held_input_commands(x, 400);
    // Steps of 0.1 s, 0.064 s, 1.5 h, 0.7 h and a mix: at a grid point the output is that
    // sample's command, between samples the last committed sample's.
    for steps in [
        vec![0.1; 4],
        vec![0.064; 6],
        vec![0.0015; 200],
        vec![0.0007; 500],
        vec![0.0003, 0.05, 0.0127, 0.001, 0.001, 0.0999, 0.00001, 0.2],
    ] {
        let mut c = controller(x);
        let mut t = 0.0;
        assert_eq!(bits(&read_u(&mut c)), bits(&want[0]));
        for dt in &steps {
            c.do_step(t, *dt)
                .unwrap_or_else(|e| panic!("{steps:?} at {t}: {e}"));
            t += dt;
            if t > 0.4 {
                break;
            }
            // The last sample at or before t (a point within the tolerance is that sample).
            let k = ((t / 0.001) + 1e-6).floor() as usize;
            assert_eq!(
                bits(&read_u(&mut c)),
                bits(&want[k]),
                "steps {steps:?}: at t = {t} the output is not sample {k}'s"
            );
        }
    }
}

#[test]
fn a_step_of_h_is_the_one_sample_step_and_a_multiple_equals_its_samples() {
    let x = measurement();
    let mut one = controller(x);
    let mut ten = controller(x);
    for k in 0..100 {
        one.do_step(k as f64 * 0.001, 0.001).unwrap();
    }
    ten.do_step(0.0, 0.1).unwrap();
    assert_eq!(bits(&read_u(&mut one)), bits(&read_u(&mut ten)));
    assert_eq!(
        one.serialize_state().unwrap(),
        ten.serialize_state().unwrap(),
        "100 steps of h and one step of 100 h leave different states"
    );
}

#[test]
fn the_plant_integrates_to_the_exact_communication_point() {
    let sc = Scenario::paper();
    let h = sc.simulation.h;
    let u = [17.0, 0.01, -0.02, 0.003];
    let cmd = Command { u, virt: [0.0; 3] };
    let state = vrs::<PlantFmu>(&amsim_plant::STATE_NAMES);
    let mut p = Slave::<PlantFmu>::new("p").unwrap();
    p.initialize(0.0).unwrap();
    p.set_real(&vrs::<PlantFmu>(&U), &u).unwrap();
    // [0, 0.0025]: two whole periods and a half; then [0.0025, 0.0042]: the rest of period 2,
    // period 3, and 0.2 of period 4.
    p.do_step(0.0, 0.0025).unwrap();
    let mut by_hand = PlantStack::from_scenario(&sc);
    by_hand.advance(0, &cmd).unwrap();
    by_hand.advance(1, &cmd).unwrap();
    by_hand
        .advance_part(2, 0.0, 0.0025 - 2.0 * h, &cmd)
        .unwrap();
    let mut got = [0.0; 12];
    p.get_real(&state, &mut got).unwrap();
    assert_eq!(bits(&got), bits(&by_hand.plant().state().0));
    p.do_step(0.0025, 0.0017).unwrap();
    by_hand
        .advance_part(2, 0.0025 - 2.0 * h, h - (0.0025 - 2.0 * h), &cmd)
        .unwrap();
    by_hand.advance(3, &cmd).unwrap();
    by_hand
        .advance_part(4, 0.0, (0.0025 + 0.0017) - 4.0 * h, &cmd)
        .unwrap();
    p.get_real(&state, &mut got).unwrap();
    assert_eq!(bits(&got), bits(&by_hand.plant().state().0));
}

#[test]
fn plant_steps_off_the_grid_agree_with_the_1ms_run_at_the_grid_points() {
    let u = [17.64, 0.0, 0.0, 0.0];
    let state = vrs::<PlantFmu>(&amsim_plant::STATE_NAMES);
    let start = |name: &str| {
        let mut p = Slave::<PlantFmu>::new(name).unwrap();
        p.initialize(0.0).unwrap();
        p.set_real(&vrs::<PlantFmu>(&U), &u).unwrap();
        p
    };
    let mut fine = start("fine");
    let mut reference = Vec::new();
    for k in 0..=1000u32 {
        let mut x = [0.0; 12];
        fine.get_real(&state, &mut x).unwrap();
        reference.push(x);
        if k < 1000 {
            fine.do_step(f64::from(k) * 0.001, 0.001).unwrap();
        }
    }
    // Whole multiples of h are the same RK4 periods: bit for bit.
    let mut coarse = start("coarse");
    for m in 0..10u32 {
        coarse.do_step(f64::from(m) * 0.1, 0.1).unwrap();
    }
    let mut x = [0.0; 12];
    coarse.get_real(&state, &mut x).unwrap();
    assert_eq!(bits(&x), bits(&reference[1000]));
    // 0.0125 s steps cut every 13th period in two: at t = 0.1 s (8 steps) the state agrees
    // with the 1 ms run to RK4's accuracy, and the plant is back on the grid.
    let mut cut = start("cut");
    for m in 0..8u32 {
        cut.do_step(f64::from(m) * 0.0125, 0.0125).unwrap();
    }
    cut.get_real(&state, &mut x).unwrap();
    for (i, (a, b)) in x.iter().zip(&reference[100]).enumerate() {
        assert!(
            (a - b).abs() <= 1e-9 * (1.0 + b.abs()),
            "state {i}: {a} after cut periods, {b} after whole ones"
        );
    }
    cut.do_step(0.1, 0.001).expect("on the grid again at 0.1 s");
}

#[test]
fn a_step_over_the_sample_bound_is_refused_and_changes_nothing() {
    let x = measurement();
    let mut c = controller(x);
    let e = c.do_step(0.0, 2000.0).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("2000000 samples") && text.contains("fmu.max_samples_per_step = 1000000"),
        "{text}"
    );
    assert_eq!(e.status, amsim_fmi2::types::Fmi2Status::Error);
    let mut p = Slave::<PlantFmu>::new("p").unwrap();
    p.initialize(0.0).unwrap();
    let e = p.do_step(0.0, 1500.5).unwrap_err();
    assert!(e.to_string().contains("fmu.max_samples_per_step"), "{e}");
    // The bound is a parameter.
    let mut small = Slave::<ControllerFmu>::new("small").unwrap();
    small
        .set_integer(&vrs::<ControllerFmu>(&["fmu.max_samples_per_step"]), &[10])
        .unwrap();
    small.initialize(0.0).unwrap();
    small.do_step(0.0, 0.01).expect("ten samples");
    assert!(small.do_step(0.01, 0.011).is_err());
    // ... bounded by the run limit whatever it is set to.
    let mut huge = Slave::<PlantFmu>::new("huge").unwrap();
    huge.set_integer(&vrs::<PlantFmu>(&["fmu.max_samples_per_step"]), &[i32::MAX])
        .unwrap();
    let e = huge.initialize(0.0).unwrap_err();
    assert!(
        e.to_string().contains("fmu.max_samples_per_step") && e.to_string().contains("100000000"),
        "{e}"
    );
    for m in amsim_fmu_models::MODELS {
        assert!(
            (m.model_description)().contains(r#"canHandleVariableCommunicationStepSize="true""#),
            "{} does not declare variable communication steps",
            m.identifier
        );
    }
}
