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
//! serialized by the first interface ([`GUID_V1`], no realism parameters) still load: they
//! are upgraded with every realism parameter at its start value (off).

mod legacy;

pub mod variables;

use crate::params;
use crate::timing::{index_of, is_sample, near, periods_of, position_of};
use amsim_controller::closed_loop::{PlantStack, Truth};
use amsim_controller::limits::MAX_SCENARIO_BYTES;
use amsim_controller::signals::Command;
use amsim_fmi2::store::{HasParams, ParamStore};
use amsim_fmi2::{Model, ModelError, ModelInfo, Variable, VariableTable};
use amsim_plant::dynamics::thrust_x;
use amsim_plant::{Disturbance, DisturbanceTerm, State};
use serde::{Deserialize, Serialize};

/// The plant's GUID. Change it (and the fingerprint test) whenever the variables or the
/// FMU-state layout change.
pub const GUID: &str = "amsim-plant-fmi2-v3-ie0b6a186823a44c4";

/// The GUID of the first interface (before the contact and realism parameters), whose serialized states
/// are still read.
pub const GUID_V1: &str = "amsim-plant-fmi2-v1-ic29e29067ec718c2";

/// The GUID of the second interface (before variable communication steps: no sub-sample time
/// in the state, no `fmu.max_samples_per_step`), whose serialized states are still read.
pub const GUID_V2: &str = "amsim-plant-fmi2-v2-i27166ff71124c36c";

const NOT_INITIALIZED: ModelError = ModelError::NotInitialized { model: "plant" };

#[derive(Debug, Clone)]
struct Run {
    stack: PlantStack,
    /// The sample period the plant is in: its time is t_k + `offset`.
    k: u64,
    /// Time since t_k, s (0 ≤ offset < h; exactly 0 on the grid).
    offset: f64,
    /// The truth of `(k, offset bits)`, computed once per communication point.
    truth: Option<(u64, u64, Truth)>,
}

/// One instance of the plant FMU.
#[derive(Debug, Clone)]
pub struct PlantFmu {
    params: ParamStore,
    /// Inputs U1–U4.
    pub(crate) u: [f64; 4],
    run: Option<Run>,
    start_time: f64,
}

/// The plant FMU's dynamic state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantState {
    /// Start time of the experiment, s.
    pub start_time: f64,
    /// `(k, state, held force-sensor reading)` once initialization has started.
    pub run: Option<(u64, State, f64)>,
    /// The rotor lag states (thrusts, N) when `actuators.enabled`.
    pub rotors: Option<[f64; 4]>,
    /// Time since sample k, s (0 on the grid; a master's communication point between samples).
    pub offset: f64,
}

impl VariableTable for PlantFmu {
    fn variables() -> &'static [Variable<Self>] {
        variables::VARIABLES
    }

    fn bounds(vr: usize) -> amsim_fmi2::Bounds {
        params::parameter_bounds::<Self>(vr, variables::is_scenario_key)
    }
}

impl HasParams for PlantFmu {
    fn params(&self) -> &ParamStore {
        &self.params
    }
    fn params_mut(&mut self) -> &mut ParamStore {
        &mut self.params
    }
}

impl PlantFmu {
    fn paper_term(&self, group: &str) -> DisturbanceTerm {
        let p = |k: &str| params::real_param(self, &format!("disturbance.{group}.{k}"));
        DisturbanceTerm::Paper {
            base: p("base"),
            amplitude: p("amplitude"),
            omega: p("omega"),
            t1: p("t1"),
            t2: p("t2"),
        }
    }

    /// The disturbance the `disturbance.*` parameters describe.
    pub fn disturbance(&self) -> Result<Disturbance, ModelError> {
        match params::string_param(self, "disturbance.profile").as_str() {
            "paper" => {
                let pos = vec![self.paper_term("position")];
                let att = vec![self.paper_term("attitude")];
                Ok(Disturbance {
                    x: pos.clone(),
                    y: pos.clone(),
                    z: pos,
                    phi: att.clone(),
                    theta: att.clone(),
                    psi: att,
                })
            }
            "none" => Ok(Disturbance::none()),
            "custom" => {
                let text = params::string_param(self, "disturbance.custom");
                if text.len() as u64 > MAX_SCENARIO_BYTES {
                    return Err(ModelError::Parameter {
                        name: "disturbance.custom".to_string(),
                        reason: format!(
                            "{} bytes is above the limit of {MAX_SCENARIO_BYTES} bytes \
                             (MAX_SCENARIO_BYTES, docs/scenarios.md)",
                            text.len()
                        ),
                    });
                }
                let mut d: Disturbance =
                    toml::from_str(&text).map_err(|e| ModelError::Parameter {
                        name: "disturbance.custom".to_string(),
                        reason: e.to_string().trim_end().to_string(),
                    })?;
                // Channels the text leaves out get no disturbance (not the paper's).
                let table: toml::Table = toml::from_str(&text).unwrap_or_default();
                let none = Disturbance::none();
                for (name, slot, empty) in [
                    ("x", &mut d.x, &none.x),
                    ("y", &mut d.y, &none.y),
                    ("z", &mut d.z, &none.z),
                    ("phi", &mut d.phi, &none.phi),
                    ("theta", &mut d.theta, &none.theta),
                    ("psi", &mut d.psi, &none.psi),
                ] {
                    if !table.contains_key(name) {
                        slot.clone_from(empty);
                    }
                }
                Ok(d)
            }
            other => Err(ModelError::Parameter {
                name: "disturbance.profile".to_string(),
                reason: format!("unknown profile {other:?}; expected paper, none or custom"),
            }),
        }
    }

    /// The scenario the parameters describe.
    pub fn configuration(&self) -> Result<amsim_controller::Scenario, ModelError> {
        let mut sc = params::scenario(self, "amsim_plant", variables::is_scenario_key, false)?;
        sc.disturbance = self.disturbance()?;
        let vector = |name: &str| {
            ["x", "y", "z"].map(|c| params::real_param(self, &format!("contact.{name}.{c}")))
        };
        sc.contact.point = vector("point");
        sc.contact.normal = vector("normal");
        let n = sc.contact.normal;
        if !(n.iter().all(|c| c.is_finite()) && n.iter().any(|&c| c != 0.0)) {
            return Err(ModelError::Parameter {
                name: "contact.normal.x/y/z".to_string(),
                reason: format!("must be a non-zero direction, got {n:?}"),
            });
        }
        if !sc.contact.point.iter().all(|c| c.is_finite()) {
            return Err(ModelError::Parameter {
                name: "contact.point.x/y/z".to_string(),
                reason: "must be finite".to_string(),
            });
        }
        Ok(sc)
    }

    fn build(&mut self) -> Result<(), ModelError> {
        let sc = self.configuration()?;
        params::validate_max_samples(self)?;
        let k = index_of(self.start_time, sc.simulation.h).ok_or(ModelError::StartTime {
            start: self.start_time,
            period: sc.simulation.h,
        })?;
        self.run = Some(Run {
            stack: PlantStack::from_scenario(&sc),
            k,
            offset: 0.0,
            truth: None,
        });
        self.params.mark_applied();
        Ok(())
    }

    fn running(&mut self) -> Result<&mut Run, ModelError> {
        if self.run.is_none() || self.params.changed() {
            self.build()?;
        }
        self.run.as_mut().ok_or(NOT_INITIALIZED)
    }

    /// The state the sensors report at the current sample (the true state without noise).
    pub(crate) fn measured(&mut self) -> Result<[f64; 12], ModelError> {
        let run = self.running()?;
        Ok(run.stack.measure_between(run.k, run.offset).state.0)
    }

    pub(crate) fn truth(&mut self) -> Result<Truth, ModelError> {
        let run = self.running()?;
        match run.truth {
            Some((k, off, t)) if k == run.k && off == run.offset.to_bits() => Ok(t),
            _ => {
                let t = run.stack.truth_between(run.k, run.offset);
                run.truth = Some((run.k, run.offset.to_bits(), t));
                Ok(t)
            }
        }
    }

    pub(crate) fn external_attitude(&mut self, j: usize) -> Result<f64, ModelError> {
        let run = self.running()?;
        let t = run.stack.time(run.k) + run.offset;
        Ok(run.stack.plant_mut().disturbance_at(t)[3 + j])
    }

    /// The paper's force estimate m g tan θ (output `F`).
    pub(crate) fn contact_force(&mut self) -> Result<f64, ModelError> {
        let run = self.running()?;
        let p = run.stack.plant().params();
        Ok(p.m * p.g * amsim_plant::maths::tan(run.stack.plant().state().0[4]))
    }

    /// Check that a step of `periods` sample periods is within `fmu.max_samples_per_step`.
    fn max_samples(&self, periods: u64, step: f64) -> Result<(), ModelError> {
        crate::params::check_max_samples(self, periods, step)
    }

    pub(crate) fn thrust_x(&mut self) -> Result<f64, ModelError> {
        let u1 = self.u[0];
        let run = self.running()?;
        Ok(thrust_x(u1, run.stack.plant().state().angles()))
    }
}

impl Run {
    /// Integrate the part [t_k + offset, t_k + to] of the current sample period (`to == h`
    /// ends it: the plant moves to the next sample). A divergence keeps the state (and the
    /// held sensor reading and rotor states) from before the part.
    fn part(&mut self, offset: f64, to: f64, cmd: &Command) -> Result<(), ModelError> {
        let h = self.stack.h();
        let dt = if offset == 0.0 { to } else { to - offset };
        let before: State = *self.stack.plant().state();
        let hold = self.stack.sensor_hold();
        let rotors = self.stack.plant().rotor_thrusts();
        if let Err(d) = self.stack.advance_part(self.k, offset, dt, cmd) {
            self.stack.plant_mut().set_state(before);
            self.stack.set_sensor_hold(hold);
            if let Some(r) = rotors {
                self.stack.plant_mut().set_rotor_thrusts(r);
            }
            return Err(ModelError::Diverged {
                what: "the plant diverged".to_string(),
                t: self.stack.time(self.k) + offset,
                source: Some(Box::new(d)),
            });
        }
        if to == h {
            self.k += 1;
            self.offset = 0.0;
        } else {
            self.offset = to;
        }
        Ok(())
    }
}

impl Model for PlantFmu {
    const INFO: ModelInfo = ModelInfo {
        model_name: "amsim_plant",
        model_identifier: "amsim_plant",
        guid: GUID,
        description: "Aerial manipulator plant: 6-DoF quadrotor with a fixed arm under the eq. (29) wind, fixed-step RK4",
        version: env!("CARGO_PKG_VERSION"),
        author: env!("CARGO_PKG_AUTHORS"),
        license: env!("CARGO_PKG_LICENSE"),
        copyright: crate::COPYRIGHT,
        default_experiment: (0.0, 50.0, 0.001),
        units: crate::units::UNITS,
    };

    type State = PlantState;

    fn new() -> Self {
        Self {
            params: ParamStore::new::<Self>(),
            u: [0.0; 4],
            run: None,
            start_time: 0.0,
        }
    }

    fn enter_initialization(&mut self, start_time: f64) -> Result<(), ModelError> {
        self.start_time = start_time;
        self.build()
    }

    fn exit_initialization(&mut self) -> Result<(), ModelError> {
        self.running().map(|_| ())
    }

    fn do_step(&mut self, t: f64, step: f64) -> Result<(), ModelError> {
        let u = self.u;
        let run = self.running()?;
        let h = run.stack.h();
        let now = run.stack.time(run.k) + run.offset;
        let here = if run.offset == 0.0 {
            is_sample(t, h, run.k)
        } else {
            near(t, now, h)
        };
        if !here {
            return Err(ModelError::CommunicationPoint {
                model: "plant",
                got: t,
                expected: now,
                sample: run.k,
            });
        }
        let whole = if run.offset != 0.0 {
            None
        } else if step == h {
            Some(1)
        } else {
            periods_of(step, h)
        };
        let cmd = Command { u, virt: [0.0; 3] };
        if let Some(n) = whole {
            // On the grid, whole periods: the in-process loop's own steps.
            if n > 1 {
                self.max_samples(n, step)?;
            }
            let run = self.run.as_mut().ok_or(NOT_INITIALIZED)?;
            for _ in 0..n {
                run.part(0.0, h, &cmd)?;
            }
            return Ok(());
        }
        // Any other step: to the exact communication point t + step, cut at the samples.
        let (end_k, end_offset) = position_of(t + step, h).ok_or_else(|| ModelError::StepSize {
            got: step,
            rule: format!("from t = {t} s ends beyond the plant's sample counter"),
        })?;
        let periods = end_k.saturating_sub(run.k) + u64::from(end_offset > 0.0);
        self.max_samples(periods, step)?;
        let run = self.run.as_mut().ok_or(NOT_INITIALIZED)?;
        while run.k < end_k {
            run.part(run.offset, h, &cmd)?;
        }
        if end_offset > run.offset {
            run.part(run.offset, end_offset, &cmd)?;
        }
        Ok(())
    }

    const CAN_HANDLE_VARIABLE_STEP: bool = true;

    fn time(&self) -> f64 {
        self.run
            .as_ref()
            .map(|r| r.stack.time(r.k) + r.offset)
            .unwrap_or(self.start_time)
    }

    fn save(&self) -> PlantState {
        PlantState {
            start_time: self.start_time,
            run: self
                .run
                .as_ref()
                .map(|r| (r.k, *r.stack.plant().state(), r.stack.sensor_hold())),
            rotors: self
                .run
                .as_ref()
                .and_then(|r| r.stack.plant().rotor_thrusts()),
            offset: self.run.as_ref().map_or(0.0, |r| r.offset),
        }
    }

    const LEGACY_GUIDS: &'static [&'static str] = &[GUID_V1, GUID_V2];

    fn upgrade(
        which: usize,
        payload: &[u8],
    ) -> Result<amsim_fmi2::snapshot::Snapshot<PlantState>, ModelError> {
        match which {
            0 => legacy::upgrade_v1(payload),
            1 => legacy::upgrade_v2(payload),
            _ => Err(ModelError::State {
                reason: format!("unknown earlier interface {which}"),
            }),
        }
    }

    fn restore(&mut self, s: &PlantState) -> Result<(), ModelError> {
        self.start_time = s.start_time;
        match s.run {
            None => {
                self.run = None;
                self.params.mark_changed();
            }
            Some((k, x, hold)) => {
                self.build()?;
                let run = self.run.as_mut().ok_or(NOT_INITIALIZED)?;
                run.k = k;
                run.offset = s.offset;
                run.stack.plant_mut().set_state(x);
                run.stack.set_sensor_hold(hold);
                if let Some(t) = s.rotors {
                    run.stack.plant_mut().set_rotor_thrusts(t);
                }
            }
        }
        Ok(())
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
