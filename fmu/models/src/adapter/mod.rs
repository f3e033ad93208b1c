//! The generic FMU adapter: what every amsim FMU model does the same way, in one place.
//!
//! A model (a folder under `fmu/models/src/`) implements [`ScenarioModel`]: its variable
//! table, how the scenario its parameters describe becomes a running loop, its step and its
//! dynamic state. [`Adapter<M>`] is then the [`Model`] the export layer exports. It owns:
//!
//! - the parameter store (every parameter by value reference, at its start value until set);
//! - the parameters → scenario path: the scenario-key parameters are set on the scenario as
//!   typed values ([`crate::params::scenario`]), validated by the scenario itself;
//! - lazy rebuilding: a `fmi2Set*` only stores the value; the next read or step that needs the
//!   running loop applies what changed ([`Adapter::running`]): a change of tunable
//!   parameters only is offered to the model to retune its running loop
//!   ([`ScenarioModel::retune`]), anything else rebuilds it;
//! - the experiment's start time: the first sample is the start time's index on the model's
//!   period grid (a start time off the grid is refused), and the time before initialization;
//! - the FMU state's frame ([`Saved`]: the start time, then the model's part) and the
//!   rebuild-then-restore of `fmi2SetFMUstate`.

mod saved;

pub use saved::Saved;

use crate::params;
use crate::timing::index_of;
use amsim_controller::Scenario;
use amsim_fmi2::snapshot::{Snapshot, Value};
use amsim_fmi2::store::{HasParams, ParamStore};
use amsim_fmi2::{Bounds, Model, ModelError, ModelInfo, Variability, Variable, VariableTable};
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::fmt::Debug;

/// What one FMU model provides to [`Adapter`]: only what is its own.
pub trait ScenarioModel: Sized + Send + 'static {
    /// The model's name in errors ("controller").
    const NAME: &'static str;

    /// Names, GUID, units and the default experiment.
    const INFO: ModelInfo;

    /// The input values (set through the variable table).
    type Inputs: Debug + Clone + Default + Send;

    /// What the parameters describe: the scenario and the model's other settings.
    type Config;

    /// The running loop.
    type Run: Debug + Clone + Send;

    /// The model's part of the FMU state (after the start time, see [`Saved`]).
    type State: Serialize + DeserializeOwned + Clone + Send;

    /// Every variable, value reference = index.
    fn variables() -> &'static [Variable<Adapter<Self>>];

    /// Whether the parameter called `name` is a scenario key (set on the scenario as it is);
    /// the others the model reads itself in [`ScenarioModel::configure`].
    fn is_scenario_key(name: &str) -> bool;

    /// The configuration of `m`'s parameters, given the scenario their scenario keys describe.
    fn configure(m: &Adapter<Self>, scenario: Scenario) -> Result<Self::Config, ModelError>;

    /// The sample period of a configuration, s (the grid the start time must be on).
    fn period(config: &Self::Config) -> f64;

    /// A running loop of `config` at sample `k` (the start time's).
    fn start(config: Self::Config, k: u64) -> Self::Run;

    /// Apply `config`, which differs from the one `run` was built or last retuned from in
    /// tunable parameters only, to the running loop; `Err(config)` to have it rebuilt
    /// instead (the default).
    fn retune(
        run: &mut Self::Run,
        inputs: &mut Self::Inputs,
        config: Self::Config,
    ) -> Result<(), Self::Config> {
        let _ = (run, inputs);
        Err(config)
    }

    /// `fmi2DoStep` from `t` over `step` (see [`Model::do_step`]).
    fn do_step(m: &mut Adapter<Self>, t: f64, step: f64) -> Result<(), ModelError>;

    /// See [`Model::CAN_HANDLE_VARIABLE_STEP`].
    const CAN_HANDLE_VARIABLE_STEP: bool = false;

    /// The time the running loop has reached, s.
    fn time(run: &Self::Run) -> f64;

    /// The model's part of the FMU state.
    fn save(inputs: &Self::Inputs, run: Option<&Self::Run>) -> Self::State;

    /// Whether `state` was saved with a running loop (the adapter then builds one before
    /// [`ScenarioModel::restore`]).
    fn has_run(state: &Self::State) -> bool;

    /// Restore the model's part of the FMU state into the inputs and, if `state` has one, the
    /// freshly built running loop.
    fn restore(inputs: &mut Self::Inputs, run: Option<&mut Self::Run>, state: &Self::State);

    /// See [`Model::REAL_INPUT_BLOCK`].
    const REAL_INPUT_BLOCK: (u32, u32) = (0, 0);

    /// See [`Model::real_input_slots`].
    fn real_input_slots(inputs: &mut Self::Inputs) -> &mut [f64] {
        let _ = inputs;
        &mut []
    }

    /// See [`Model::real_inputs_stored`].
    fn real_inputs_stored(inputs: &mut Self::Inputs) {
        let _ = inputs;
    }

    /// See [`Model::REAL_OUTPUT_BLOCK`].
    const REAL_OUTPUT_BLOCK: (u32, u32) = (0, 0);

    /// See [`Model::real_output_values`].
    fn real_output_values(m: &mut Adapter<Self>) -> Result<&[f64], ModelError> {
        let _ = m;
        Ok(&[])
    }

    /// See [`Model::LEGACY_GUIDS`].
    const LEGACY_GUIDS: &'static [&'static str] = &[];

    /// See [`Model::upgrade`].
    fn upgrade(which: usize, payload: &[u8]) -> Result<Snapshot<Saved<Self::State>>, ModelError> {
        let _ = payload;
        Err(ModelError::State {
            reason: format!("no upgrade from earlier interface {which}"),
        })
    }
}

/// One instance of the FMU of model `M`.
#[derive(Debug, Clone)]
pub struct Adapter<M: ScenarioModel> {
    params: ParamStore,
    /// The parameter values the running loop was built or last retuned from.
    applied: ParamStore,
    inputs: M::Inputs,
    run: Option<M::Run>,
    start_time: f64,
}

impl<M: ScenarioModel> Adapter<M> {
    /// The configuration the parameters describe (the scenario-key parameters set on the
    /// scenario, then the model's own reading of the others).
    pub fn configuration(&self) -> Result<M::Config, ModelError> {
        let scenario = params::scenario(self, M::INFO.model_identifier, M::is_scenario_key, false)?;
        M::configure(self, scenario)
    }

    /// The input values.
    #[inline]
    pub fn inputs(&self) -> &M::Inputs {
        &self.inputs
    }

    /// The input values, mutably.
    #[inline]
    pub fn inputs_mut(&mut self) -> &mut M::Inputs {
        &mut self.inputs
    }

    /// The running loop as it is (without applying changed parameters), if built.
    #[inline]
    pub fn run(&self) -> Option<&M::Run> {
        self.run.as_ref()
    }

    /// The running loop and the inputs as they are (without applying changed parameters);
    /// an error before the loop is built.
    #[inline]
    pub fn started(&mut self) -> Result<(&mut M::Run, &mut M::Inputs), ModelError> {
        match &mut self.run {
            Some(run) => Ok((run, &mut self.inputs)),
            None => Err(ModelError::NotInitialized { model: M::NAME }),
        }
    }

    /// The running loop, built or updated first if parameters were set since it was
    /// (lazily: setting a parameter only stores it).
    #[inline]
    pub fn running(&mut self) -> Result<&mut M::Run, ModelError> {
        self.running_with_inputs().map(|(run, _)| run)
    }

    /// [`Adapter::running`] with the inputs.
    #[inline]
    pub fn running_with_inputs(&mut self) -> Result<(&mut M::Run, &mut M::Inputs), ModelError> {
        if self.run.is_none() || self.params.changed() {
            self.apply()?;
        }
        self.started()
    }

    /// Apply the parameters: retune the running loop if only tunable ones differ from those
    /// it was built from (and the model can), else rebuild it.
    #[cold]
    fn apply(&mut self) -> Result<(), ModelError> {
        let config = self.configuration()?;
        let config = match &mut self.run {
            Some(run) if only_tunable_changed::<M>(&self.applied, &self.params) => {
                match M::retune(run, &mut self.inputs, config) {
                    Ok(()) => {
                        self.mark_applied();
                        return Ok(());
                    }
                    Err(config) => config,
                }
            }
            _ => config,
        };
        self.build_with(config)
    }

    /// Build the running loop from the parameters.
    fn build(&mut self) -> Result<(), ModelError> {
        let config = self.configuration()?;
        self.build_with(config)
    }

    /// Build the running loop of `config` at the start time's sample.
    fn build_with(&mut self, config: M::Config) -> Result<(), ModelError> {
        params::validate_max_samples(self)?;
        let h = M::period(&config);
        let k = index_of(self.start_time, h).ok_or(ModelError::StartTime {
            start: self.start_time,
            period: h,
        })?;
        self.run = Some(M::start(config, k));
        self.mark_applied();
        Ok(())
    }

    fn mark_applied(&mut self) {
        self.params.mark_applied();
        self.applied.clone_from(&self.params);
    }
}

/// Whether every parameter that differs between `old` and `new` is tunable.
fn only_tunable_changed<M: ScenarioModel>(old: &ParamStore, new: &ParamStore) -> bool {
    let vars = M::variables();
    new.iter().all(|(vr, v): (u32, &Value)| {
        old.get(vr) == Some(v) || vars[vr as usize].variability == Variability::Tunable
    })
}

impl<M: ScenarioModel> VariableTable for Adapter<M> {
    fn variables() -> &'static [Variable<Self>] {
        M::variables()
    }

    fn bounds(vr: usize) -> Bounds {
        params::parameter_bounds::<Self>(vr, M::is_scenario_key)
    }
}

impl<M: ScenarioModel> HasParams for Adapter<M> {
    fn params(&self) -> &ParamStore {
        &self.params
    }
    fn params_mut(&mut self) -> &mut ParamStore {
        &mut self.params
    }
}

impl<M: ScenarioModel> Model for Adapter<M> {
    const INFO: ModelInfo = M::INFO;

    type State = Saved<M::State>;

    fn new() -> Self {
        let params = ParamStore::new::<Self>();
        Self {
            applied: params.clone(),
            params,
            inputs: M::Inputs::default(),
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
        M::do_step(self, t, step)
    }

    const CAN_HANDLE_VARIABLE_STEP: bool = M::CAN_HANDLE_VARIABLE_STEP;

    fn time(&self) -> f64 {
        self.run.as_ref().map_or(self.start_time, M::time)
    }

    fn save(&self) -> Saved<M::State> {
        Saved {
            start_time: self.start_time,
            model: M::save(&self.inputs, self.run.as_ref()),
        }
    }

    fn restore(&mut self, s: &Saved<M::State>) -> Result<(), ModelError> {
        self.start_time = s.start_time;
        if M::has_run(&s.model) {
            self.build()?;
        } else {
            self.run = None;
            self.params.mark_changed();
        }
        M::restore(&mut self.inputs, self.run.as_mut(), &s.model);
        Ok(())
    }

    const REAL_INPUT_BLOCK: (u32, u32) = M::REAL_INPUT_BLOCK;

    #[inline]
    fn real_input_slots(&mut self) -> &mut [f64] {
        M::real_input_slots(&mut self.inputs)
    }

    #[inline]
    fn real_inputs_stored(&mut self) {
        M::real_inputs_stored(&mut self.inputs)
    }

    const REAL_OUTPUT_BLOCK: (u32, u32) = M::REAL_OUTPUT_BLOCK;

    #[inline]
    fn real_output_values(&mut self) -> Result<&[f64], ModelError> {
        M::real_output_values(self)
    }

    const LEGACY_GUIDS: &'static [&'static str] = M::LEGACY_GUIDS;

    fn upgrade(which: usize, payload: &[u8]) -> Result<Snapshot<Saved<M::State>>, ModelError> {
        M::upgrade(which, payload)
    }
}
