//! The controller model's own types: [`Controller`] (what it gives the generic adapter),
//! [`ControllerFmu`] (the exported instance), its inputs, its configuration and its running
//! loop.

use super::state::OffGrid;
use crate::adapter::Adapter;
use amsim_controller::closed_loop::ControllerOutput;
use amsim_controller::law::LawState;
use amsim_controller::observer::ObserverState;
use amsim_controller::signals::Command;
use amsim_controller::{ControllerKind, ControllerStack, Scenario};

/// The controller model (its [`crate::adapter::ScenarioModel`] implementation is in the
/// `controller` module).
#[derive(Debug, Clone, Copy)]
pub struct Controller;

/// One instance of the controller FMU.
pub type ControllerFmu = Adapter<Controller>;

/// The controller's inputs.
#[derive(Debug, Clone, Default)]
pub struct Inputs {
    /// Measured state inputs, in [`amsim_plant::STATE_NAMES`] order.
    pub(crate) meas: [f64; 12],
    /// The board sensor's force reading F_meas (for `options.force_feedback = measured`).
    pub(crate) force_meas: f64,
    /// External references `[x_d, y_d, z_d, psi_d, F_d, dF_d/dt]`.
    pub(crate) refs: [f64; 6],
    /// External force-mode flag.
    pub(crate) force_mode: bool,
    /// Inputs set since the last published output.
    pub(crate) inputs_changed: bool,
}

/// What the controller's parameters describe.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerConfig {
    /// The scenario (law gains, observer, references, options).
    pub scenario: Scenario,
    /// The control law (`controller`).
    pub kind: ControllerKind,
    /// Whether the references are the inputs (`external_references`).
    pub external: bool,
}

/// The running loop of one instance.
#[derive(Debug, Clone)]
pub struct Run {
    /// Observers and law.
    pub(crate) stack: ControllerStack,
    /// The sample period, s.
    pub(crate) h: f64,
    /// Whether the references are the inputs.
    pub(crate) external: bool,
    /// The current sample.
    pub(crate) k: u64,
    /// The command held over the previous interval.
    pub(crate) applied: Command,
    /// Observer and law state before the current sample was computed.
    pub(crate) base: (ObserverState, LawState),
    /// The output computed (published) for sample `k`, if any.
    pub(crate) published: Option<ControllerOutput>,
    /// Whether every value of `published` is finite.
    pub(crate) published_finite: bool,
    /// Set while the communication point is between samples (then `k` is the next sample).
    pub(crate) off_grid: Option<OffGrid>,
}
