//! The values exchanged between the pieces of the discrete loop (MODEL.md §7): measurement,
//! estimates, reference, command. Every runtime (in-process, FMU, IPC) passes exactly these.

use amsim_plant::State;

/// What the plant's sensors report at sample `k`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Measurement {
    /// Sample time t_k = k·h in s.
    pub t: f64,
    /// Measured state (exact in the paper scenario).
    pub state: State,
    /// The board sensor's contact-force reading F_meas, N (0 without a contact surface; only
    /// the `force_feedback = "measured"` option uses it).
    pub force: f64,
}

/// The observers' estimates at sample `k`.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Estimates {
    /// Position-channel disturbance estimates D̂/m in m/s² (x, y, z).
    pub d_m: [f64; 3],
    /// Lumped attitude-disturbance estimates L̂ in rad/s² (φ, θ, ψ).
    pub l: [f64; 3],
}

/// The control law's output: applied inputs and the virtual inputs behind them.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Command {
    /// `[U1, U2, U3, U4]`: thrust in N, torques in N·m.
    pub u: [f64; 4],
    /// Commanded virtual inputs `[u_x, u_y, u_z]` of eqs. (17)/(22), m/s². In force mode u_x is
    /// the x acceleration the commanded pitch implies, `U1 cos φ_d sin θ_d / m`.
    pub virt: [f64; 3],
}

/// References at sample `k` (MODEL.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct ReferenceSample {
    /// Position references `[x_d, y_d, z_d]` in m (x_d only used in position mode).
    pub pos: [f64; 3],
    /// Desired yaw ψ_d in rad.
    pub psi: f64,
    /// Desired contact force F_d in N.
    pub force: f64,
    /// dF_d/dt in N/s (for the analytic desired-pitch rate).
    pub force_rate: f64,
    /// Whether the x channel is in force mode.
    pub force_mode: bool,
}

/// Diagnostics the control law reports with each command.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct LawDiagnostics {
    /// Desired roll φ_d in rad.
    pub phi_d: f64,
    /// Desired pitch θ_d in rad.
    pub theta_d: f64,
    /// Sliding variables `[s_x, s_y, s_z, s_φ, s_θ, s_ψ]` (see [`crate::law`] for what laws
    /// without a sliding surface report).
    pub s: [f64; 6],
}
