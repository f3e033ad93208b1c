//! `amsim_controller.fmu`: both extended state observers and the selectable control law.
//!
//! Sampling contract (MODEL.md §7 across two FMUs). At communication point t_k = k·h the
//! outputs are the command for sample k, computed on first read from the inputs as they are
//! then (direct feedthrough: the measured state → U1–U4) and recomputed if the inputs change
//! before the next read. `fmi2DoStep(t_k, h)` commits the sample that was **last published**
//! (read), or computes it from the current inputs if none was read, and moves to k + 1.
//!
//! Any other communication step: the controller samples on its own grid. `fmi2DoStep(t, Δ)`
//! runs every sample k with t ≤ t_k < t + Δ, in order, each from the inputs as they were set
//! at t (the first one, if t is a sample, is the one published at t), and commits them. A
//! communication point between samples publishes the output of the last sample committed
//! (zero-order hold; inputs set there reach the next sample). A step of exactly h from a
//! sample is the one-sample step above, bit for bit. A step that would run more than
//! `fmu.max_samples_per_step` samples is refused and changes nothing.
//!
//! Tunable parameters (the law gains, `reference.*`, `options.force_kp/ki`) set between steps
//! act from the next sample computed: at the next read or step the adapter has the stack
//! rebuilt with them and restored to the running one's observer and law state
//! (`Controller::retune`); a sample already read is committed as read. Everything the ESO's
//! precomputed discretization depends on is fixed.
//!
//! - A Gauss-Seidel master (set plant outputs → read controller outputs → set plant inputs →
//!   step both) therefore runs exactly the in-process loop, bit for bit.
//! - A Jacobi master (read every output after the step, then set every input, then step: what
//!   libcosim's fixed-step algorithm does) reads the controller at t_k before the measurement
//!   of t_k has been set, so sample k sees the measurement of t_{k−1}: one sample of
//!   measurement delay, consistently for the plant and for the observer's realized-input term
//!   (the observer is fed the command the plant actually received).

pub mod guid;
pub mod intro;
mod legacy;
pub mod model;
pub mod state;
mod step;
pub mod variables;

pub use guid::{GUID, GUID_V1, GUID_V2, GUID_V3};
pub use model::{Controller, ControllerConfig, ControllerFmu};

use crate::adapter::{Saved, ScenarioModel};
use crate::params;
use amsim_controller::{ControllerKind, ControllerStack, Scenario};
use amsim_fmi2::snapshot::Snapshot;
use amsim_fmi2::{ModelError, ModelInfo, Variable};
use model::{Inputs, Run};
use state::{ControllerState, RunState};

impl ScenarioModel for Controller {
    const NAME: &'static str = "controller";

    const INFO: ModelInfo = crate::metadata::info(
        "amsim_controller",
        GUID,
        concat!(
            "Aerial-manipulator controller: position and attitude ESOs with the ",
            amsim_controller::law_text!(paper_label),
            " law (or ",
            amsim_controller::law_text!(other_labels, ", "),
            "), sampled every simulation.h"
        ),
    );

    type Inputs = Inputs;
    type Config = ControllerConfig;
    type Run = Run;
    type State = ControllerState;

    fn variables() -> &'static [Variable<ControllerFmu>] {
        variables::VARIABLES.as_slice()
    }

    fn is_scenario_key(name: &str) -> bool {
        !variables::NON_SCENARIO.contains(&name)
    }

    fn configure(m: &ControllerFmu, scenario: Scenario) -> Result<ControllerConfig, ModelError> {
        let kind: ControllerKind =
            params::string_param(m, "controller")
                .parse()
                .map_err(|e| ModelError::Parameter {
                    name: "controller".to_string(),
                    reason: format!("{e}"),
                })?;
        Ok(ControllerConfig {
            scenario,
            kind,
            external: params::bool_param(m, "external_references"),
        })
    }

    fn period(config: &ControllerConfig) -> f64 {
        config.scenario.simulation.h
    }

    fn start(config: ControllerConfig, k: u64) -> Run {
        let stack = ControllerStack::from_scenario(&config.scenario, config.kind);
        let base = stack.snapshot();
        Run {
            stack,
            h: config.scenario.simulation.h,
            external: config.external,
            k,
            applied: Default::default(),
            base,
            published: None,
            published_finite: true,
            off_grid: None,
        }
    }

    /// Tunable parameters (the law gains, `reference.*`, `options.force_kp/ki`: what may be
    /// set after initialization): the stack of the new configuration continues from the
    /// current dynamic state (sample counter, applied command, observer and law state), so
    /// the new values act from the next sample computed. A sample already published (read)
    /// is still committed as read; its outputs, read again, are recomputed with the new
    /// values. Nothing precomputed depends on a tunable value: the observer's matrix
    /// exponential uses only the observer gains, `simulation.h` and the controller model,
    /// which are fixed.
    fn retune(
        run: &mut Run,
        inputs: &mut Inputs,
        config: ControllerConfig,
    ) -> Result<(), ControllerConfig> {
        let mut stack = ControllerStack::from_scenario(&config.scenario, config.kind);
        stack.restore(&run.stack.snapshot());
        run.stack = stack;
        inputs.inputs_changed = true;
        Ok(())
    }

    fn do_step(m: &mut ControllerFmu, t: f64, step: f64) -> Result<(), ModelError> {
        step::do_step(m, t, step)
    }

    const CAN_HANDLE_VARIABLE_STEP: bool = true;

    fn time(run: &Run) -> f64 {
        run.off_grid.as_ref().map_or(run.k as f64 * run.h, |o| o.t)
    }

    fn save(inputs: &Inputs, run: Option<&Run>) -> ControllerState {
        ControllerState {
            inputs_changed: inputs.inputs_changed,
            run: run.map(|r| RunState {
                k: r.k,
                applied: r.applied,
                stack: r.stack.snapshot(),
                base: r.base,
                published: r.published,
                off_grid: r.off_grid,
            }),
        }
    }

    fn has_run(state: &ControllerState) -> bool {
        state.run.is_some()
    }

    fn restore(inputs: &mut Inputs, run: Option<&mut Run>, s: &ControllerState) {
        inputs.inputs_changed = s.inputs_changed;
        if let (Some(run), Some(rs)) = (run, &s.run) {
            run.k = rs.k;
            run.applied = rs.applied;
            run.stack.restore(&rs.stack);
            run.base = rs.base;
            run.published = rs.published;
            run.off_grid = rs.off_grid;
            run.published_finite = run.published.as_ref().is_none_or(step::all_finite);
        }
    }

    const REAL_INPUT_BLOCK: (u32, u32) = variables::REAL_INPUT_BLOCK;

    #[inline]
    fn real_input_slots(inputs: &mut Inputs) -> &mut [f64] {
        &mut inputs.real
    }

    #[inline]
    fn real_inputs_stored(inputs: &mut Inputs) {
        inputs.inputs_changed = true;
    }

    const REAL_OUTPUT_BLOCK: (u32, u32) = variables::REAL_OUTPUT_BLOCK;

    #[inline]
    fn real_output_values(m: &mut ControllerFmu) -> Result<&[f64], ModelError> {
        let values = model::real_output_values(step::output(m)?);
        let inputs = m.inputs_mut();
        inputs.outputs = values;
        Ok(&inputs.outputs)
    }

    const LEGACY_GUIDS: &'static [&'static str] = &[GUID_V1, GUID_V2, GUID_V3];

    fn upgrade(
        which: usize,
        payload: &[u8],
    ) -> Result<Snapshot<Saved<ControllerState>>, ModelError> {
        match which {
            0 => legacy::upgrade_v1(payload),
            1 => legacy::upgrade_v2(payload),
            2 => legacy::upgrade_v3(payload),
            _ => Err(ModelError::State {
                reason: format!("unknown earlier interface {which}"),
            }),
        }
    }
}
