//! The loop of MODEL.md §7 with an imported FMU on one side (or both): the FMU master.
//!
//! Gauss-Seidel, in the order of the in-process loop, at each sample t_k = k·h:
//! 1. **measure**: the plant's state at t_k (`fmi2GetReal` of a plant FMU's outputs, or
//!    `PlantStack::measure` of amsim's plant);
//! 2. **set**: the measurement and the references into the controller (`fmi2SetReal` /
//!    `fmi2SetBoolean` of a controller FMU's inputs);
//! 3. **read**: the command (`fmi2GetReal` of `U1 … U4` and the diagnostics: direct
//!    feedthrough, so the command of t_k from the measurement of t_k), then the log row;
//! 4. **step**: the command into the plant (`fmi2SetReal` of `U1 … U4`) and
//!    `fmi2DoStep(t_k, h)` of the plant and then of the controller (none after the last sample).
//!
//! With amsim's own controller and plant FMUs every number is the in-process loop's, so the
//! CSV is byte-identical to `amsim simulate`'s (tests/fmu_import.rs).

use amsim_controller::closed_loop::{assemble_sample, ControllerStack};
use amsim_controller::observer::Observer;
use amsim_controller::reference::ReferenceConfig;
use amsim_controller::signals::{Command, Estimates};
use amsim_controller::{ControllerKind, Divergence, Sample, Scenario};
use amsim_fmu_cosim::{FmuController, PlantSide, PreparedFmu};
use amsim_fmu_import::ImportError;
use amsim_plant::PlantParams;

pub use amsim_fmu_cosim::Stop;

/// The controller side.
#[derive(Debug)]
pub enum ControllerSide {
    /// amsim's observer and law.
    Native(Box<ControllerStack>),
    /// A controller FMU, with amsim's observer beside it unless the FMU has its own
    /// estimator (docs/fmu-import.md).
    Fmu(Box<FmuController>, Option<Box<Observer>>),
}

/// What one call of [`FmuLoop::step_logged`] gives.
#[derive(Debug)]
pub enum StepResult {
    /// A row; the run goes on.
    Row(Sample),
    /// The last row of a run stopped by the error.
    LastRow(Sample, Stop),
    /// Stopped without a row (an FMU call failed before the row could be formed).
    Failed(Stop),
    /// Every sample ran.
    Done,
}

/// The estimates given to a controller FMU that has its own estimator (no observer runs).
const NO_ESTIMATES: Estimates = Estimates {
    d_m: [f64::NAN; 3],
    l: [f64::NAN; 3],
};

/// The FMU master's loop.
#[derive(Debug)]
pub struct FmuLoop {
    controller: ControllerSide,
    plant: PlantSide,
    reference: ReferenceConfig,
    params: PlantParams,
    applied: Command,
    h: f64,
    k: u64,
    intervals: u64,
}

impl FmuLoop {
    /// The loop of `sc`: the controller FMU `controller` if given, else law `kind`; the plant
    /// FMU `plant` if given, else amsim's plant. Instantiates and initialises the FMUs.
    pub fn new(
        sc: &Scenario,
        kind: ControllerKind,
        controller: Option<&PreparedFmu>,
        plant: Option<&PreparedFmu>,
    ) -> Result<Self, ImportError> {
        let controller = match controller {
            Some(p) => {
                let observer =
                    (!p.has_own_estimator()).then(|| Box::new(Observer::from_scenario(sc)));
                ControllerSide::Fmu(Box::new(FmuController::new(p)?), observer)
            }
            None => ControllerSide::Native(Box::new(ControllerStack::from_scenario(sc, kind))),
        };
        let plant = PlantSide::new(sc, plant)?;
        Ok(Self {
            params: plant.params(sc),
            controller,
            plant,
            reference: sc.reference.clone(),
            applied: Command::default(),
            h: sc.simulation.h,
            k: 0,
            intervals: sc.intervals(),
        })
    }

    /// Rows a complete run logs.
    pub fn rows(&self) -> u64 {
        self.intervals + 1
    }

    /// The native law's `cφ cθ` guard hits (0 for a controller FMU).
    pub fn tilt_guard_hits(&self) -> u64 {
        match &self.controller {
            ControllerSide::Native(c) => c.law().snapshot().tilt_guard_hits,
            ControllerSide::Fmu(..) => 0,
        }
    }

    /// One sample: measure → set → read → step.
    pub fn step_logged(&mut self) -> StepResult {
        let k = self.k;
        if k > self.intervals {
            return StepResult::Done;
        }
        let t = k as f64 * self.h;
        let (meas, truth, force_f) = match self.plant.measure(k, t) {
            Ok(r) => (r.meas, r.truth, r.force_f),
            Err(e) => return StepResult::Failed(e.into()),
        };
        let out = match &mut self.controller {
            ControllerSide::Native(c) => c.sample(&meas, &self.applied),
            ControllerSide::Fmu(c, observer) => {
                let est = match observer {
                    Some(o) => o.update(&meas, &self.applied),
                    None => NO_ESTIMATES,
                };
                match c.sample(&meas, self.reference.at(meas.t), &est) {
                    Ok(o) => o,
                    Err(e) => return StepResult::Failed(e.into()),
                }
            }
        };
        let mut row = assemble_sample(&self.params, &meas, &truth, &out);
        if let Some(f) = force_f {
            row.F = f;
        }
        if let Some(channel) = truth.state.first_non_finite() {
            return StepResult::LastRow(row, Divergence { t, k, channel }.into());
        }
        match self.finish(k, t, &out.command) {
            Ok(()) => StepResult::Row(row),
            Err(e) => StepResult::LastRow(row, e),
        }
    }

    fn finish(&mut self, k: u64, t: f64, cmd: &Command) -> Result<(), Stop> {
        amsim_fmu_cosim::plant_side::check_command(k, t, cmd)?;
        if k < self.intervals {
            self.plant.advance(k, t, self.h, cmd)?;
            if let ControllerSide::Fmu(c, _) = &mut self.controller {
                c.commit(t, self.h)?;
            }
        }
        self.applied = *cmd;
        self.k = k + 1;
        Ok(())
    }
}
