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
    /// The Real inputs in value-reference order (`variables::REAL_INPUT_BLOCK`): the
    /// measured state in [`amsim_plant::STATE_NAMES`] order (from [`MEAS`]), the
    /// board sensor's force reading F_meas (at [`F_MEAS`], for
    /// `options.force_feedback = measured`) and the external references `[x_d, y_d, z_d,
    /// psi_d, F_d, dF_d/dt]` (from [`REFS`]).
    pub(crate) real: [f64; REAL_INPUTS],
    /// External force-mode flag.
    pub(crate) force_mode: bool,
    /// Inputs set since the last published output.
    pub(crate) inputs_changed: bool,
    /// The values `real_output_values` last handed out (scratch, not state).
    pub(crate) outputs: [f64; REAL_OUTPUTS],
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

/// How many Real inputs there are: `x … r`, `F_meas`, `x_d … dF_d_ref`.
pub const REAL_INPUTS: usize = 19;
/// Index of `x` (the measured state, 12 values) in the Real inputs.
pub const MEAS: usize = 0;
/// Index of `F_meas` in the Real inputs.
pub const F_MEAS: usize = 12;
/// Index of `x_d` (the six external references) in the Real inputs.
pub const REFS: usize = 13;
/// How many Real outputs there are: `U1 … U4` and the 18 diagnostics up to `s_psi`.
pub const REAL_OUTPUTS: usize = 22;
/// The Real outputs of `o` in value-reference order (what the getters of `U1 … s_psi` give).
#[inline]
pub fn real_output_values(o: &ControllerOutput) -> [f64; REAL_OUTPUTS] {
    let (c, e, d) = (&o.command, &o.estimates, &o.diagnostics);
    [
        c.u[0],
        c.u[1],
        c.u[2],
        c.u[3],
        c.virt[0],
        c.virt[1],
        c.virt[2],
        d.phi_d,
        d.theta_d,
        o.reference.force,
        e.d_m[0],
        e.d_m[1],
        e.d_m[2],
        e.l[0],
        e.l[1],
        e.l[2],
        d.s[0],
        d.s[1],
        d.s[2],
        d.s[3],
        d.s[4],
        d.s[5],
    ]
}
