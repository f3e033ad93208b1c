//! `amsim_plant.fmu`: the 6-DoF plant of MODEL.md §1 with its disturbance profile.
//!
//! At communication point t_k = k·h the outputs are the state x(t_k), the true disturbances at
//! t_k and the contact force; `fmi2DoStep(t_k, n·h)` integrates n RK4 periods with the inputs
//! U1–U4 held, through `PlantStack::advance` (the in-process loop's own code). Any other step
//! integrates to the exact communication point: the interval is cut at the sample boundaries
//! t_k, whole periods are `PlantStack::advance` and the parts before the first and after the
//! last boundary are shorter integrations (`PlantStack::advance_part`); between samples the
//! outputs are the state at that time, with the sensor noise of the last sample and the force
//! sensor's held reading. A step that would cross more than `fmu.max_samples_per_step`
//! sample periods is refused. A state that becomes non-finite is not kept: the step returns
//! `fmi2Discard` ([`ModelError::Diverged`]) and the plant stays at the last finite part,
//! whose time is the last successful time.
//!
//! The realism parameters (`sensors.*`, `actuators.*`, `mismatch.*`) configure the same
//! [`PlantStack`] as a scenario file: the state outputs are then the noisy measurement
//! (`PlantStack::measure`, a pure function of seed, channel and sample, so a restored state
//! needs no generator state), and the four rotor lag states are part of the FMU state. States
//! serialized by the first interface ([`guid::GUID_V1`], no realism parameters) still load: they
//! are upgraded with every realism parameter at its start value (off).

pub mod configuration;
pub mod guid;
pub mod intro;
mod legacy;
pub mod model;
mod outputs;
pub mod state;
mod step;
pub mod variables;

pub use guid::{GUID, GUID_V1, GUID_V2};
pub use model::{Plant, PlantFmu};

use crate::adapter::{Saved, ScenarioModel};
use amsim_controller::closed_loop::PlantStack;
use amsim_controller::Scenario;
use amsim_fmi2::snapshot::Snapshot;
use amsim_fmi2::{ModelError, ModelInfo, Variable};
use model::{Inputs, Run};
use state::PlantState;

impl ScenarioModel for Plant {
    const NAME: &'static str = "plant";

    const INFO: ModelInfo = crate::metadata::info(
        "amsim_plant",
        GUID,
        "Aerial manipulator plant: 6-DoF quadrotor with a fixed arm under the eq. (29) wind, fixed-step RK4",
    );

    type Inputs = Inputs;
    type Config = Scenario;
    type Run = Run;
    type State = PlantState;

    fn variables() -> &'static [Variable<PlantFmu>] {
        variables::VARIABLES
    }

    fn is_scenario_key(name: &str) -> bool {
        configuration::is_scenario_key(name)
    }

    fn configure(m: &PlantFmu, scenario: Scenario) -> Result<Scenario, ModelError> {
        configuration::configure(m, scenario)
    }

    fn period(sc: &Scenario) -> f64 {
        sc.simulation.h
    }

    fn start(sc: Scenario, k: u64) -> Run {
        Run {
            stack: PlantStack::from_scenario(&sc),
            k,
            offset: 0.0,
            truth: None,
        }
    }

    fn do_step(m: &mut PlantFmu, t: f64, step: f64) -> Result<(), ModelError> {
        step::do_step(m, t, step)
    }

    const CAN_HANDLE_VARIABLE_STEP: bool = true;

    fn time(run: &Run) -> f64 {
        run.stack.time(run.k) + run.offset
    }

    fn save(_: &Inputs, run: Option<&Run>) -> PlantState {
        PlantState {
            run: run.map(|r| (r.k, *r.stack.plant().state(), r.stack.sensor_hold())),
            rotors: run.and_then(|r| r.stack.plant().rotor_thrusts()),
            offset: run.map_or(0.0, |r| r.offset),
        }
    }

    fn has_run(state: &PlantState) -> bool {
        state.run.is_some()
    }

    fn restore(_: &mut Inputs, run: Option<&mut Run>, s: &PlantState) {
        if let (Some(run), Some((k, x, hold))) = (run, s.run) {
            run.k = k;
            run.offset = s.offset;
            run.stack.plant_mut().set_state(x);
            run.stack.set_sensor_hold(hold);
            if let Some(t) = s.rotors {
                run.stack.plant_mut().set_rotor_thrusts(t);
            }
        }
    }

    const LEGACY_GUIDS: &'static [&'static str] = &[GUID_V1, GUID_V2];

    fn upgrade(which: usize, payload: &[u8]) -> Result<Snapshot<Saved<PlantState>>, ModelError> {
        match which {
            0 => legacy::upgrade_v1(payload),
            1 => legacy::upgrade_v2(payload),
            _ => Err(ModelError::State {
                reason: format!("unknown earlier interface {which}"),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use amsim_fmi2::host::Slave;
    use amsim_fmi2::types::Fmi2Status;
    use amsim_fmi2::VariableTable;

    fn vr(name: &str) -> u32 {
        PlantFmu::variables()
            .iter()
            .position(|v| v.name == name)
            .unwrap_or_else(|| panic!("no variable {name}")) as u32
    }

    #[test]
    fn an_output_that_overflows_is_an_error_not_a_value() {
        // F = m g tan θ: with m = 1e308 and a tilted start, m·g overflows to inf.
        let mut s = Slave::<PlantFmu>::new("p").unwrap();
        s.set_real(&[vr("plant.m"), vr("initial.theta")], &[1e308, 0.1])
            .unwrap();
        s.initialize(0.0).unwrap();
        let mut f = [0.0];
        let e = s.get_real(&[vr("F")], &mut f).unwrap_err();
        assert_eq!(e.status, Fmi2Status::Error, "{e}");
        assert!(
            e.messages
                .iter()
                .any(|m| m.contains("`F`") && m.contains("non-finite")),
            "{e}"
        );
        // A finite mass gives a finite F.
        let mut s = Slave::<PlantFmu>::new("p").unwrap();
        s.set_real(&[vr("initial.theta")], &[0.1]).unwrap();
        s.initialize(0.0).unwrap();
        s.get_real(&[vr("F")], &mut f).unwrap();
        assert!(f[0].is_finite() && f[0] > 0.0, "{}", f[0]);
    }
}
