//! The fixed-size `#[repr(C)]` messages exchanged over iceoryx2 shared memory.
//!
//! Every message carries the sample index `k` and time `t = k·h`, plus monotonic-clock
//! timestamps (ns, `CLOCK_MONOTONIC`, comparable across processes) that feed the latency
//! statistics and never the simulation. Each type has an explicit `type_name` so that two
//! binaries built from different crate paths agree on it.
//!
//! Every payload starts with a `u32` layout version, [`LAYOUT_VERSION`]: a reader refuses a
//! message of another version (a reordered or retyped field that keeps the size would
//! otherwise be misread silently). The published contract — `ipc/include/amsim_ipc.h`,
//! `python/amsim_ipc.py` and docs/ipc-protocol.md — mirrors these types field for field
//! (`ipc/tests/contract.rs` checks sizes, alignments, offsets and type names).

use amsim_controller::closed_loop::ControllerOutput;
use amsim_controller::sample::{Sample, NUM_COLUMNS};
use amsim_controller::signals::{Command, Estimates, LawDiagnostics, Measurement, ReferenceSample};
use amsim_plant::State;
use iceoryx2::prelude::ZeroCopySend;

/// The layout version of every payload (its first field). Bump it whenever a field of any
/// payload moves, changes type or meaning.
pub const LAYOUT_VERSION: u32 = 1;

/// A command in wire form: `[U1..U4]` and the virtual inputs.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("amsim::WireCommand")]
pub struct WireCommand {
    /// `[U1, U2, U3, U4]`, N and N·m.
    pub u: [f64; 4],
    /// Virtual inputs `[u_x, u_y, u_z]`, m/s².
    pub virt: [f64; 3],
}

impl From<Command> for WireCommand {
    fn from(c: Command) -> Self {
        Self {
            u: c.u,
            virt: c.virt,
        }
    }
}

impl From<WireCommand> for Command {
    fn from(c: WireCommand) -> Self {
        Self {
            u: c.u,
            virt: c.virt,
        }
    }
}

/// Plant → observer, controller: the measurement of sample `k`.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("amsim::MeasurementMsg")]
pub struct MeasurementMsg {
    /// [`LAYOUT_VERSION`].
    pub layout: u32,
    /// Padding (always 0).
    pub _pad: u32,
    /// Sample index.
    pub k: u64,
    /// Sample time t_k = k·h, s.
    pub t: f64,
    /// Measured state.
    pub state: [f64; 12],
    /// The board sensor's force reading F_meas, N.
    pub force: f64,
    /// The command the plant actually held over [t_{k-1}, t_k] (the observer's input;
    /// all zeros at k = 0, like the in-process loop).
    pub applied: WireCommand,
    /// When the plant published it, ns on the monotonic clock.
    pub sent_ns: u64,
}

impl MeasurementMsg {
    /// The measurement as the core types see it.
    pub fn measurement(&self) -> Measurement {
        Measurement {
            t: self.t,
            state: State(self.state),
            force: self.force,
        }
    }
}

/// Observer → controller: the estimates at sample `k`.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("amsim::EstimateMsg")]
pub struct EstimateMsg {
    /// [`LAYOUT_VERSION`].
    pub layout: u32,
    /// Padding (always 0).
    pub _pad: u32,
    /// Sample index.
    pub k: u64,
    /// Sample time, s.
    pub t: f64,
    /// D̂/m of x, y, z, m/s².
    pub d_m: [f64; 3],
    /// L̂ of φ, θ, ψ, rad/s².
    pub l: [f64; 3],
    /// Timestamps carried along: [`MeasurementMsg::sent_ns`] of the measurement it answers.
    pub meas_sent_ns: u64,
    /// When the observer woke up with that measurement, ns.
    pub obs_recv_ns: u64,
    /// When the observer published this message, ns.
    pub sent_ns: u64,
}

impl EstimateMsg {
    /// The estimates as the core types see them.
    pub fn estimates(&self) -> Estimates {
        Estimates {
            d_m: self.d_m,
            l: self.l,
        }
    }
}

/// Controller → plant: the command for sample `k`, with everything the controller side
/// produced (so the plant can log the same row as the in-process loop).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("amsim::CommandMsg")]
pub struct CommandMsg {
    /// [`LAYOUT_VERSION`].
    pub layout: u32,
    /// Padding (always 0).
    pub _pad0: u32,
    /// Sample index.
    pub k: u64,
    /// Sample time, s.
    pub t: f64,
    /// The command to hold over [t_k, t_k + h].
    pub command: WireCommand,
    /// Estimates the law used.
    pub d_m: [f64; 3],
    /// Lumped attitude estimates the law used.
    pub l: [f64; 3],
    /// Position references `[x_d, y_d, z_d]`, m.
    pub ref_pos: [f64; 3],
    /// ψ_d, F_d, dF_d/dt.
    pub ref_psi_force_rate: [f64; 3],
    /// 1 if the x channel is in force mode.
    pub force_mode: u8,
    /// 1 if the controller's own law computed a non-finite command (a divergence of the law,
    /// reported as such); a non-finite command without this mark did not come from the law.
    pub law_diverged: u8,
    /// Padding (always 0).
    pub _pad: [u8; 6],
    /// φ_d, θ_d.
    pub desired_angles: [f64; 2],
    /// Sliding variables.
    pub s: [f64; 6],
    /// Timestamps of the chain: measurement sent, observer woke, estimate sent.
    pub chain_ns: [u64; 3],
    /// When the controller woke up with the estimate, ns.
    pub ctl_recv_ns: u64,
    /// When the controller published this message, ns.
    pub sent_ns: u64,
}

impl CommandMsg {
    /// Pack a controller output.
    pub fn new(k: u64, t: f64, out: &ControllerOutput, est: &EstimateMsg) -> Self {
        let r = &out.reference;
        Self {
            layout: LAYOUT_VERSION,
            _pad0: 0,
            k,
            t,
            command: out.command.into(),
            d_m: out.estimates.d_m,
            l: out.estimates.l,
            ref_pos: r.pos,
            ref_psi_force_rate: [r.psi, r.force, r.force_rate],
            force_mode: u8::from(r.force_mode),
            law_diverged: u8::from(out.command.u.iter().any(|v| !v.is_finite())),
            _pad: [0; 6],
            desired_angles: [out.diagnostics.phi_d, out.diagnostics.theta_d],
            s: out.diagnostics.s,
            chain_ns: [est.meas_sent_ns, est.obs_recv_ns, est.sent_ns],
            ctl_recv_ns: 0,
            sent_ns: 0,
        }
    }

    /// Unpack into the controller output it carries.
    pub fn output(&self) -> ControllerOutput {
        ControllerOutput {
            reference: ReferenceSample {
                pos: self.ref_pos,
                psi: self.ref_psi_force_rate[0],
                force: self.ref_psi_force_rate[1],
                force_rate: self.ref_psi_force_rate[2],
                force_mode: self.force_mode != 0,
            },
            estimates: Estimates {
                d_m: self.d_m,
                l: self.l,
            },
            command: self.command.into(),
            diagnostics: LawDiagnostics {
                phi_d: self.desired_angles[0],
                theta_d: self.desired_angles[1],
                s: self.s,
            },
        }
    }
}

/// What the orchestrator tells the nodes (blackboard: the latest value is what counts).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("amsim::ControlMsg")]
pub struct ControlMsg {
    /// [`LAYOUT_VERSION`] (0 before the orchestrator first wrote the board).
    pub layout: u32,
    /// [`Phase::Starting`], [`Phase::Running`] (go) or [`Phase::Stopping`] (stop now).
    pub phase: u32,
    /// Realtime mode: the monotonic time of sample 0, ns (0 in lockstep).
    pub t0_ns: u64,
}

/// What a node reports about itself (blackboard: the latest value is what counts).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("amsim::StatusMsg")]
pub struct StatusMsg {
    /// [`LAYOUT_VERSION`] (0 before the node first wrote the board).
    pub layout: u32,
    /// The node's [`Phase`].
    pub phase: u32,
    /// Samples the node has completed (its last sample index + 1).
    pub done: u64,
    /// Process id of the node.
    pub pid: u64,
    /// CPU the node is pinned to, -1 if not pinned.
    pub cpu: i32,
    /// SCHED_FIFO priority obtained, 0 if none.
    pub fifo: i32,
    /// Stalls of the node so far (its process did not run for a while, [`crate::node::stall`]).
    pub stalls: u64,
    /// Its longest stall, ns.
    pub stall_longest_ns: u64,
    /// When its longest stall ended, monotonic ns.
    pub stall_longest_end_ns: u64,
}

/// Plant → anyone (`amsim/progress`, a blackboard): the loop's counters and its
/// sensor → actuator latency so far, refreshed by the plant at most every
/// [`crate::services::PROGRESS_EVERY`] of wall time (and at the end), for `amsim run`'s
/// progress line and `amsim watch`. An outside plant need not write it (it then stays at
/// layout 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("amsim::ProgressMsg")]
pub struct ProgressMsg {
    /// [`LAYOUT_VERSION`] (0 before the plant first wrote the board).
    pub layout: u32,
    /// Padding (always 0).
    pub _pad: u32,
    /// Rows logged so far.
    pub done: u64,
    /// Realtime: samples whose command missed its deadline so far.
    pub deadline_misses: u64,
    /// Realtime: commands that arrived after their deadline so far.
    pub late_commands: u64,
    /// Sensor → actuator latencies recorded so far.
    pub latency_count: u64,
    /// Their median, ns.
    pub latency_p50_ns: u64,
    /// Their 99th percentile, ns.
    pub latency_p99_ns: u64,
    /// Their 99.9th percentile, ns.
    pub latency_p999_ns: u64,
    /// Their largest value, ns.
    pub latency_max_ns: u64,
    /// When the plant wrote this, monotonic ns.
    pub updated_ns: u64,
}

/// Plant → anyone (`amsim/telemetry`): one whole row of the run's CSV, in `COLUMNS` order
/// (MODEL.md §9), published as the plant logs it.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("amsim::TelemetryMsg")]
pub struct TelemetryMsg {
    /// [`LAYOUT_VERSION`].
    pub layout: u32,
    /// Number of values in `row` ([`NUM_COLUMNS`]).
    pub columns: u32,
    /// Sample index.
    pub k: u64,
    /// The row's values, in CSV column order.
    pub row: [f64; NUM_COLUMNS],
}

impl TelemetryMsg {
    /// The telemetry message of row `k`.
    pub fn new(k: u64, row: &Sample) -> Self {
        Self {
            layout: LAYOUT_VERSION,
            columns: NUM_COLUMNS as u32,
            k,
            row: row.values(),
        }
    }
}

impl Default for TelemetryMsg {
    fn default() -> Self {
        Self {
            layout: LAYOUT_VERSION,
            columns: NUM_COLUMNS as u32,
            k: 0,
            row: [0.0; NUM_COLUMNS],
        }
    }
}

/// Life-cycle phases of the control and status blackboards.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Phase {
    /// Not yet ready (ports not all created).
    Starting = 0,
    /// Ports created, waiting for go.
    Ready = 1,
    /// In the loop.
    Running = 2,
    /// Told to stop / stopping.
    Stopping = 3,
    /// Finished normally.
    Done = 4,
    /// Failed (see the node's exit status and stderr).
    Failed = 5,
}

impl Phase {
    /// Decode a wire value (unknown values read as `Failed`).
    pub fn from_u32(v: u32) -> Self {
        match v {
            0 => Self::Starting,
            1 => Self::Ready,
            2 => Self::Running,
            3 => Self::Stopping,
            4 => Self::Done,
            _ => Self::Failed,
        }
    }
}

/// The check every reader makes on a payload's first field: `Ok` if `layout` is
/// [`LAYOUT_VERSION`], otherwise the reason, naming `what` was read.
pub fn check_layout(what: &str, layout: u32) -> std::result::Result<(), String> {
    if layout == LAYOUT_VERSION {
        Ok(())
    } else {
        Err(format!(
            "{what} has layout version {layout}, this amsim speaks {LAYOUT_VERSION}"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use iceoryx2::prelude::ZeroCopySend;

    #[test]
    fn type_names_are_explicit() {
        // SAFETY: type_name only reads a constant.
        unsafe {
            assert_eq!(MeasurementMsg::type_name(), "amsim::MeasurementMsg");
            assert_eq!(EstimateMsg::type_name(), "amsim::EstimateMsg");
            assert_eq!(CommandMsg::type_name(), "amsim::CommandMsg");
        }
    }

    #[test]
    fn command_message_round_trips_the_controller_output() {
        let out = ControllerOutput {
            reference: ReferenceSample {
                pos: [1.0, 2.0, 3.0],
                psi: 0.1,
                force: -2.5,
                force_rate: 0.25,
                force_mode: true,
            },
            estimates: Estimates {
                d_m: [0.1, 0.2, 0.3],
                l: [1e-3, 2e-3, 3e-3],
            },
            command: Command {
                u: [20.0, 0.01, -0.02, 0.003],
                virt: [0.5, 0.6, 0.7],
            },
            diagnostics: LawDiagnostics {
                phi_d: 0.01,
                theta_d: -0.02,
                s: [1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
            },
        };
        let m = CommandMsg::new(7, 0.007, &out, &EstimateMsg::default());
        assert_eq!(m.output(), out);
        assert_eq!(m.k, 7);
    }
}
