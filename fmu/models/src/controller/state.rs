//! Serializable mirrors of the controller's internal state (the core crate's snapshot types are
//! plain structs without serde). Conversions are exhaustive struct literals, so a field added to
//! the core breaks the build here instead of being silently dropped from FMU states.

use amsim_controller::closed_loop::ControllerOutput;
use amsim_controller::law::LawState;
use amsim_controller::observer::ObserverState;
use amsim_controller::signals::{Command, Estimates, LawDiagnostics, ReferenceSample};
use serde::{Deserialize, Serialize};

/// Observer and law state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StackState {
    /// ESO channels `[z1, z2]`.
    pub channels: [[f64; 2]; 6],
    /// Observer started.
    pub observer_started: bool,
    /// Integrators.
    pub integral: [f64; 6],
    /// Previous desired angles.
    pub prev_desired: [f64; 3],
    /// Filtered desired-angle rates.
    pub desired_rate: [f64; 3],
    /// Law started.
    pub law_started: bool,
    /// Tilt-guard counter.
    pub tilt_guard_hits: u64,
    /// Integral of the measured-force correction.
    pub force_integral: f64,
}

impl From<&(ObserverState, LawState)> for StackState {
    fn from((o, l): &(ObserverState, LawState)) -> Self {
        let ObserverState { channels, started } = *o;
        let LawState {
            integral,
            prev_desired,
            desired_rate,
            started: law_started,
            tilt_guard_hits,
            force_integral,
        } = *l;
        Self {
            channels,
            observer_started: started,
            integral,
            prev_desired,
            desired_rate,
            law_started,
            tilt_guard_hits,
            force_integral,
        }
    }
}

impl From<&StackState> for (ObserverState, LawState) {
    fn from(s: &StackState) -> Self {
        (
            ObserverState {
                channels: s.channels,
                started: s.observer_started,
            },
            LawState {
                integral: s.integral,
                prev_desired: s.prev_desired,
                desired_rate: s.desired_rate,
                started: s.law_started,
                tilt_guard_hits: s.tilt_guard_hits,
                force_integral: s.force_integral,
            },
        )
    }
}

/// A command.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CommandState {
    /// U1–U4.
    pub u: [f64; 4],
    /// Virtual inputs.
    pub virt: [f64; 3],
}

impl From<&Command> for CommandState {
    fn from(c: &Command) -> Self {
        let Command { u, virt } = *c;
        Self { u, virt }
    }
}

impl From<&CommandState> for Command {
    fn from(c: &CommandState) -> Self {
        Self {
            u: c.u,
            virt: c.virt,
        }
    }
}

/// A published controller output.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OutputState {
    /// Reference position.
    pub pos: [f64; 3],
    /// Reference yaw.
    pub psi: f64,
    /// F_d.
    pub force: f64,
    /// dF_d/dt.
    pub force_rate: f64,
    /// Force mode.
    pub force_mode: bool,
    /// D̂/m.
    pub d_m: [f64; 3],
    /// L̂.
    pub l: [f64; 3],
    /// Command.
    pub command: CommandState,
    /// φ_d.
    pub phi_d: f64,
    /// θ_d.
    pub theta_d: f64,
    /// Sliding variables.
    pub s: [f64; 6],
}

impl From<&ControllerOutput> for OutputState {
    fn from(o: &ControllerOutput) -> Self {
        let ReferenceSample {
            pos,
            psi,
            force,
            force_rate,
            force_mode,
        } = o.reference;
        let Estimates { d_m, l } = o.estimates;
        let LawDiagnostics { phi_d, theta_d, s } = o.diagnostics;
        Self {
            pos,
            psi,
            force,
            force_rate,
            force_mode,
            d_m,
            l,
            command: (&o.command).into(),
            phi_d,
            theta_d,
            s,
        }
    }
}

impl From<&OutputState> for ControllerOutput {
    fn from(o: &OutputState) -> Self {
        Self {
            reference: ReferenceSample {
                pos: o.pos,
                psi: o.psi,
                force: o.force,
                force_rate: o.force_rate,
                force_mode: o.force_mode,
            },
            estimates: Estimates { d_m: o.d_m, l: o.l },
            command: (&o.command).into(),
            diagnostics: LawDiagnostics {
                phi_d: o.phi_d,
                theta_d: o.theta_d,
                s: o.s,
            },
        }
    }
}

/// The controller FMU's dynamic state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerState {
    /// Start time of the experiment, s.
    pub start_time: f64,
    /// Inputs changed since the last published output.
    pub inputs_changed: bool,
    /// The running loop, once initialization has started.
    pub run: Option<RunState>,
}

/// A running controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunState {
    /// Sample index of the next (or current) sample.
    pub k: u64,
    /// The command held over the previous interval.
    pub applied: CommandState,
    /// Observer and law now.
    pub stack: StackState,
    /// Observer and law before the current sample was computed.
    pub base: StackState,
    /// The output published for sample k, if computed.
    pub published: Option<OutputState>,
}
