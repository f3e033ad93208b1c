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
//! act from the next sample computed: the stack is rebuilt with them and restored to the
//! running one's observer and law state (`ControllerFmu::retune`); a sample already read is
//! committed as read. Everything the ESO's precomputed discretization depends on is fixed.
//!
//! - A Gauss-Seidel master (set plant outputs → read controller outputs → set plant inputs →
//!   step both) therefore runs exactly the in-process loop, bit for bit.
//! - A Jacobi master (read every output after the step, then set every input, then step: what
//!   libcosim's fixed-step algorithm does) reads the controller at t_k before the measurement
//!   of t_k has been set, so sample k sees the measurement of t_{k−1}: one sample of
//!   measurement delay, consistently for the plant and for the observer's realized-input term
//!   (the observer is fed the command the plant actually received).

mod legacy;
pub mod state;
pub mod variables;

use crate::params;
use crate::timing::{first_sample_from, index_of, is_one_period, is_sample, near, position_of};
use amsim_controller::closed_loop::ControllerOutput;
use amsim_controller::law::LawState;
use amsim_controller::observer::ObserverState;
use amsim_controller::signals::{Command, Measurement, ReferenceSample};
use amsim_controller::{ControllerKind, ControllerStack};
use amsim_fmi2::store::{HasParams, ParamStore};
use amsim_fmi2::{Model, ModelError, ModelInfo, Variability, Variable, VariableTable};
use amsim_plant::State;
use state::{ControllerState, OffGrid, RunState};

/// The running loop of one instance.
#[derive(Debug, Clone)]
struct Run {
    stack: ControllerStack,
    h: f64,
    external: bool,
    k: u64,
    applied: Command,
    base: (ObserverState, LawState),
    published: Option<ControllerOutput>,
    /// Whether every value of `published` is finite.
    published_finite: bool,
    /// Set while the communication point is between samples (then `k` is the next sample).
    off_grid: Option<OffGrid>,
    /// The parameter values the stack was built or last retuned from.
    params: ParamStore,
}

/// One instance of the controller FMU.
#[derive(Debug, Clone)]
pub struct ControllerFmu {
    params: ParamStore,
    /// The Real inputs in value-reference order ([`variables::REAL_INPUT_BLOCK`]): the
    /// measured state in [`amsim_plant::STATE_NAMES`] order (from [`variables::MEAS`]), the
    /// board sensor's force reading F_meas (at [`variables::F_MEAS`], for
    /// `options.force_feedback = measured`) and the external references `[x_d, y_d, z_d,
    /// psi_d, F_d, dF_d/dt]` (from [`variables::REFS`]).
    pub(crate) inputs: [f64; variables::REAL_INPUTS],
    /// External force-mode flag.
    pub(crate) force_mode: bool,
    /// Inputs set since the last published output.
    pub(crate) inputs_changed: bool,
    /// The values [`Model::real_output_values`] last handed out (scratch, not state).
    output_values: [f64; variables::REAL_OUTPUTS],
    run: Option<Run>,
    start_time: f64,
}

impl VariableTable for ControllerFmu {
    fn variables() -> &'static [Variable<Self>] {
        variables::VARIABLES.as_slice()
    }

    fn bounds(vr: usize) -> amsim_fmi2::Bounds {
        params::parameter_bounds::<Self>(vr, |n| !variables::NON_SCENARIO.contains(&n))
    }
}

impl HasParams for ControllerFmu {
    fn params(&self) -> &ParamStore {
        &self.params
    }
    fn params_mut(&mut self) -> &mut ParamStore {
        &mut self.params
    }
}

pub use legacy::GUID_V1;

/// The controller's GUID. Change it (and the fingerprint test) whenever the variables or the
/// FMU-state layout change.
pub const GUID: &str = "amsim-controller-fmi2-v4-i94e91adad0e7f9cd";

/// The GUID of the third interface (every parameter `fixed`), whose serialized states are
/// still read.
pub const GUID_V3: &str = "amsim-controller-fmi2-v3-i19a04a5287464401";

/// The GUID of the second interface (before variable communication steps), whose serialized
/// states are still read.
pub const GUID_V2: &str = "amsim-controller-fmi2-v2-icbe79ed09c32c7b0";

const NOT_INITIALIZED: ModelError = ModelError::NotInitialized {
    model: "controller",
};

/// [`NOT_INITIALIZED`], built only on the error path (`ok_or` would build and drop one on
/// every call of the hot paths).
#[cold]
fn not_initialized() -> ModelError {
    NOT_INITIALIZED
}

impl ControllerFmu {
    /// The scenario and law the parameters describe.
    pub fn configuration(
        &self,
    ) -> Result<(amsim_controller::Scenario, ControllerKind), ModelError> {
        let sc = params::scenario(
            self,
            "amsim_controller",
            |n| !variables::NON_SCENARIO.contains(&n),
            false,
        )?;
        let kind: ControllerKind =
            params::string_param(self, "controller")
                .parse()
                .map_err(|e| ModelError::Parameter {
                    name: "controller".to_string(),
                    reason: format!("{e}"),
                })?;
        Ok((sc, kind))
    }

    fn build(&mut self) -> Result<(), ModelError> {
        let (sc, kind) = self.configuration()?;
        params::validate_max_samples(self)?;
        let h = sc.simulation.h;
        let k = index_of(self.start_time, h).ok_or(ModelError::StartTime {
            start: self.start_time,
            period: h,
        })?;
        let stack = ControllerStack::from_scenario(&sc, kind);
        let base = stack.snapshot();
        self.run = Some(Run {
            stack,
            h,
            external: params::bool_param(self, "external_references"),
            k,
            applied: Command::default(),
            base,
            published: None,
            published_finite: true,
            off_grid: None,
            params: self.params.clone(),
        });
        self.params.mark_applied();
        Ok(())
    }

    /// The running loop, applying parameters set since it was built: a change of tunable
    /// parameters only (the law gains, `reference.*`, `options.force_kp/ki`: what may be set
    /// after initialization) retunes it, anything else (possible only until
    /// `fmi2ExitInitializationMode`) rebuilds it.
    fn running(&mut self) -> Result<&mut Run, ModelError> {
        match &self.run {
            None => self.build()?,
            Some(run) if self.params.changed() => {
                if only_tunable_changed(&run.params, &self.params) {
                    self.retune()?;
                } else {
                    self.build()?;
                }
            }
            Some(_) => {}
        }
        self.run.as_mut().ok_or_else(not_initialized)
    }

    /// Apply changed tunable parameters: the stack of the new configuration continues from the
    /// current dynamic state (sample counter, applied command, observer and law state), so
    /// the new values act from the next sample computed. A sample already published (read)
    /// is still committed as read; its outputs, read again, are recomputed with the new values.
    /// Nothing precomputed depends on a tunable value: the observer's matrix exponential uses
    /// only the observer gains, `simulation.h` and the controller model, which are fixed.
    fn retune(&mut self) -> Result<(), ModelError> {
        let (sc, kind) = self.configuration()?;
        let run = self.run.as_mut().ok_or_else(not_initialized)?;
        let mut stack = ControllerStack::from_scenario(&sc, kind);
        stack.restore(&run.stack.snapshot());
        run.stack = stack;
        run.params = self.params.clone();
        self.params.mark_applied();
        self.inputs_changed = true;
        Ok(())
    }

    /// The output for the current sample (computed on demand, see the module docs); an error
    /// if it is not finite.
    #[inline]
    pub(crate) fn output(&mut self) -> Result<&ControllerOutput, ModelError> {
        if self.params.changed() && self.run.is_some() {
            self.running()?;
        }
        let held =
            !self.params.changed() && self.run.as_ref().is_some_and(|r| r.off_grid.is_some());
        let cached = held
            || (!self.inputs_changed
                && !self.params.changed()
                && self.run.as_ref().is_some_and(|r| r.published.is_some()));
        if !cached {
            self.compute()?;
        }
        match &self.run {
            // Between samples: the last committed sample's output (always finite).
            Some(Run {
                off_grid: Some(o), ..
            }) if held => Ok(&o.held),
            Some(Run {
                published: Some(o),
                published_finite: true,
                ..
            }) => Ok(o),
            Some(r) => Err(ModelError::NonFinite {
                what: r.divergence(),
            }),
            None => Err(NOT_INITIALIZED),
        }
    }

    fn compute(&mut self) -> Result<(), ModelError> {
        use variables::{F_MEAS, MEAS, REFS};
        let state = State(std::array::from_fn(|i| self.inputs[MEAS + i]));
        let refs: [f64; 6] = std::array::from_fn(|i| self.inputs[REFS + i]);
        let force_mode = self.force_mode;
        let force_meas = self.inputs[F_MEAS];
        let run = self.running()?;
        if run.published.is_some() {
            run.stack.restore(&run.base);
        } else {
            run.base = run.stack.snapshot();
        }
        let meas = Measurement {
            t: run.k as f64 * run.h,
            state,
            force: force_meas,
        };
        let out = if run.external {
            let reference = ReferenceSample {
                pos: [refs[0], refs[1], refs[2]],
                psi: refs[3],
                force: refs[4],
                force_rate: refs[5],
                force_mode,
            };
            run.stack
                .sample_with_reference(&meas, &run.applied, reference)
        } else {
            run.stack.sample(&meas, &run.applied)
        };
        run.published_finite = all_finite(&out);
        run.published = Some(out);
        self.inputs_changed = false;
        Ok(())
    }

    /// Commit the current sample (the published output, or one computed now from the
    /// inputs) and move to the next; a non-finite sample is not committed.
    #[inline]
    fn commit(&mut self) -> Result<ControllerOutput, ModelError> {
        if self.run.as_ref().is_some_and(|r| r.published.is_none()) {
            self.compute()?;
        }
        // `compute` leaves `run` built (it fails otherwise), so this does not rebuild.
        let run = self.run.as_mut().ok_or_else(not_initialized)?;
        let out = match (&run.published, run.published_finite) {
            (Some(o), true) => *o,
            // The sample is not committed: the controller stays at t_k.
            _ => {
                return Err(ModelError::Diverged {
                    what: run.divergence(),
                    t: run.k as f64 * run.h,
                    source: None,
                })
            }
        };
        run.applied = out.command;
        run.k += 1;
        run.published = None;
        self.inputs_changed = false;
        Ok(out)
    }

    pub(crate) fn tilt_guard_hits(&mut self) -> Result<i32, ModelError> {
        self.output()?;
        let run = self.running()?;
        Ok(run
            .stack
            .law()
            .snapshot()
            .tilt_guard_hits
            .min(i32::MAX as u64) as i32)
    }
}

/// Whether every parameter that differs between `old` and `new` is tunable.
fn only_tunable_changed(old: &ParamStore, new: &ParamStore) -> bool {
    let vars = ControllerFmu::variables();
    new.iter().all(|(vr, v)| {
        old.get(vr) == Some(v) || vars[vr as usize].variability == Variability::Tunable
    })
}

/// Whether the command and every diagnostic are finite (`x · 0` is 0 exactly for finite `x`).
/// Plain array loops: a chained iterator compiles to a jump table per element here.
#[inline]
fn all_finite(o: &ControllerOutput) -> bool {
    let c = &o.command;
    let e = &o.estimates;
    let d = &o.diagnostics;
    let mut acc = d.phi_d * 0.0 + d.theta_d * 0.0;
    for v in c.u {
        acc += v * 0.0;
    }
    for v in c.virt {
        acc += v * 0.0;
    }
    for v in e.d_m {
        acc += v * 0.0;
    }
    for v in e.l {
        acc += v * 0.0;
    }
    for v in d.s {
        acc += v * 0.0;
    }
    acc == 0.0
}

impl Run {
    #[cold]
    fn divergence(&self) -> String {
        const NAMES: [&str; 4] = ["U1", "U2", "U3", "U4"];
        let t = self.k as f64 * self.h;
        let Some(o) = &self.published else {
            return format!("no output computed at t = {t} s");
        };
        match o.command.u.iter().position(|v| !v.is_finite()) {
            Some(i) => format!(
                "the controller diverged at t = {t} s: {} = {} (check the measured state inputs)",
                NAMES[i], o.command.u[i]
            ),
            None => {
                format!("the controller diverged at t = {t} s: a diagnostic output is non-finite")
            }
        }
    }
}

impl Model for ControllerFmu {
    const INFO: ModelInfo = ModelInfo {
        model_name: "amsim_controller",
        model_identifier: "amsim_controller",
        guid: GUID,
        description: concat!(
            "Aerial-manipulator controller: position and attitude ESOs with the ",
            amsim_controller::law_text!(paper_label),
            " law (or ",
            amsim_controller::law_text!(other_labels, ", "),
            "), sampled every simulation.h"
        ),
        version: env!("CARGO_PKG_VERSION"),
        author: env!("CARGO_PKG_AUTHORS"),
        license: env!("CARGO_PKG_LICENSE"),
        copyright: crate::COPYRIGHT,
        default_experiment: (0.0, 50.0, 0.001),
        units: crate::units::UNITS,
    };

    type State = ControllerState;

    fn new() -> Self {
        Self {
            params: ParamStore::new::<Self>(),
            inputs: [0.0; variables::REAL_INPUTS],
            force_mode: false,
            inputs_changed: false,
            output_values: [0.0; variables::REAL_OUTPUTS],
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
        let run = self.running()?;
        let (h, k) = (run.h, run.k);
        let here = match &run.off_grid {
            None => is_sample(t, h, k),
            Some(o) => near(t, o.t, h),
        };
        if !here {
            return Err(ModelError::CommunicationPoint {
                model: "controller",
                got: t,
                expected: run.off_grid.as_ref().map_or(k as f64 * h, |o| o.t),
                sample: k,
            });
        }
        if run.off_grid.is_none() && is_one_period(step, h) {
            self.commit()?;
            return Ok(());
        }
        // Any other step: every sample k with t ≤ t_k < t + step, then hold.
        let end = t + step;
        let end_k = first_sample_from(end, h).ok_or_else(|| ModelError::StepSize {
            got: step,
            rule: format!("from t = {t} s ends beyond the controller's sample counter"),
        })?;
        let count = end_k.saturating_sub(k);
        params::check_max_samples(self, count, step)?;
        let mut last = None;
        for _ in 0..count {
            last = Some(self.commit()?);
        }
        let run = self.run.as_mut().ok_or_else(not_initialized)?;
        let on_grid = position_of(end, h).is_some_and(|(j, off)| off == 0.0 && j == run.k);
        run.off_grid = if on_grid {
            None
        } else {
            let held = match (last, run.off_grid.take()) {
                (Some(o), _) => o,
                (None, Some(o)) => o.held,
                // A step shorter than the tolerance from a sample: still at that sample.
                (None, None) => return Ok(()),
            };
            Some(OffGrid { t: end, held })
        };
        Ok(())
    }

    const CAN_HANDLE_VARIABLE_STEP: bool = true;

    fn time(&self) -> f64 {
        self.run
            .as_ref()
            .map(|r| r.off_grid.as_ref().map_or(r.k as f64 * r.h, |o| o.t))
            .unwrap_or(self.start_time)
    }

    fn save(&self) -> ControllerState {
        ControllerState {
            start_time: self.start_time,
            inputs_changed: self.inputs_changed,
            run: self.run.as_ref().map(|r| RunState {
                k: r.k,
                applied: r.applied,
                stack: r.stack.snapshot(),
                base: r.base,
                published: r.published,
                off_grid: r.off_grid,
            }),
        }
    }

    const REAL_INPUT_BLOCK: (u32, u32) = variables::REAL_INPUT_BLOCK;

    #[inline]
    fn real_input_slots(&mut self) -> &mut [f64] {
        &mut self.inputs
    }

    #[inline]
    fn real_inputs_stored(&mut self) {
        self.inputs_changed = true;
    }

    const REAL_OUTPUT_BLOCK: (u32, u32) = variables::REAL_OUTPUT_BLOCK;

    #[inline]
    fn real_output_values(&mut self) -> Result<&[f64], ModelError> {
        let values = variables::real_output_values(self.output()?);
        self.output_values = values;
        Ok(&self.output_values)
    }

    const LEGACY_GUIDS: &'static [&'static str] = &[legacy::GUID_V1, GUID_V2, GUID_V3];

    fn upgrade(
        which: usize,
        payload: &[u8],
    ) -> Result<amsim_fmi2::snapshot::Snapshot<ControllerState>, ModelError> {
        match which {
            0 => legacy::upgrade_v1(payload),
            1 => legacy::upgrade_v2(payload),
            2 => legacy::upgrade_v3(payload),
            _ => Err(ModelError::State {
                reason: format!("unknown earlier interface {which}"),
            }),
        }
    }

    fn restore(&mut self, s: &ControllerState) -> Result<(), ModelError> {
        self.inputs_changed = s.inputs_changed;
        self.start_time = s.start_time;
        match &s.run {
            None => {
                self.run = None;
                self.params.mark_changed();
            }
            Some(rs) => {
                self.build()?;
                let run = self.run.as_mut().ok_or_else(not_initialized)?;
                run.k = rs.k;
                run.applied = rs.applied;
                run.stack.restore(&rs.stack);
                run.base = rs.base;
                run.published = rs.published;
                run.off_grid = rs.off_grid;
                run.published_finite = run.published.as_ref().is_none_or(all_finite);
            }
        }
        Ok(())
    }
}
