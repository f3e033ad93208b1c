//! What an imported FMU is wired to, by name (docs/fmu-import.md): a controller FMU's inputs
//! are the measured state `x … r`, `F_meas`, the time `t` and the references `x_d, y_d, z_d,
//! psi_d, F_d, dF_d, force_mode` (also under amsim's controller FMU's names `F_d_ref,
//! dF_d_ref`) and amsim's observer's estimates `Dhat_x_m … Lhat_psi`; its outputs `U1 … U4` (required) and the optional diagnostic CSV columns. A
//! plant FMU takes `U1 … U4` and gives `x … r` (required), `F_meas, F, F_contact, Dx_m … Dz_m,
//! L_phi … L_psi` (optional).

use amsim_controller::signals::{Command, Estimates, Measurement, ReferenceSample};
use amsim_fmu_import::wiring::{Source, Wanted};
use amsim_fmu_import::VarType;

const fn real(name: &'static str) -> Source<'static> {
    Source {
        name,
        ty: VarType::Real,
    }
}

const fn out(name: &'static str, required: bool) -> Wanted<'static> {
    Wanted {
        name,
        ty: VarType::Real,
        required,
    }
}

/// The state columns, in [`amsim_plant::State`] order.
pub const STATE: [&str; 12] = [
    "x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r",
];

/// Signals a controller FMU's inputs take, in the order of [`controller_source_values`].
pub const CONTROLLER_SOURCES: &[Source<'static>] = &[
    real("x"),
    real("y"),
    real("z"),
    real("phi"),
    real("theta"),
    real("psi"),
    real("vx"),
    real("vy"),
    real("vz"),
    real("p"),
    real("q"),
    real("r"),
    real("F_meas"),
    real("t"),
    real("x_d"),
    real("y_d"),
    real("z_d"),
    real("psi_d"),
    real("F_d"),
    real("dF_d"),
    real("F_d_ref"),
    real("dF_d_ref"),
    Source {
        name: "force_mode",
        ty: VarType::Boolean,
    },
    real("Dhat_x_m"),
    real("Dhat_y_m"),
    real("Dhat_z_m"),
    real("Lhat_phi"),
    real("Lhat_theta"),
    real("Lhat_psi"),
];

/// The values of [`CONTROLLER_SOURCES`] (the Boolean `force_mode` as 0/1), with amsim's
/// observer's estimates `e`.
pub fn controller_source_values(m: &Measurement, r: &ReferenceSample, e: &Estimates) -> [f64; 29] {
    let s = &m.state.0;
    [
        s[0],
        s[1],
        s[2],
        s[3],
        s[4],
        s[5],
        s[6],
        s[7],
        s[8],
        s[9],
        s[10],
        s[11],
        m.force,
        m.t,
        r.pos[0],
        r.pos[1],
        r.pos[2],
        r.psi,
        r.force,
        r.force_rate,
        r.force,
        r.force_rate,
        f64::from(u8::from(r.force_mode)),
        e.d_m[0],
        e.d_m[1],
        e.d_m[2],
        e.l[0],
        e.l[1],
        e.l[2],
    ]
}

/// Outputs read from a controller FMU, in this order (indices in [`ctl`]).
pub const CONTROLLER_WANTED: &[Wanted<'static>] = &[
    out("U1", true),
    out("U2", true),
    out("U3", true),
    out("U4", true),
    out("ux_cmd", false),
    out("uy_cmd", false),
    out("uz_cmd", false),
    out("phi_d", false),
    out("theta_d", false),
    out("F_d", false),
    out("Dhat_x_m", false),
    out("Dhat_y_m", false),
    out("Dhat_z_m", false),
    out("Lhat_phi", false),
    out("Lhat_theta", false),
    out("Lhat_psi", false),
    out("s_x", false),
    out("s_y", false),
    out("s_z", false),
    out("s_phi", false),
    out("s_theta", false),
    out("s_psi", false),
];

/// Indices into [`CONTROLLER_WANTED`].
pub mod ctl {
    /// `U1`; `U2 … U4` follow.
    pub const U: usize = 0;
    /// `ux_cmd`; `uy_cmd, uz_cmd` follow.
    pub const VIRT: usize = 4;
    /// `phi_d`.
    pub const PHI_D: usize = 7;
    /// `theta_d`.
    pub const THETA_D: usize = 8;
    /// `F_d`.
    pub const F_D: usize = 9;
    /// `Dhat_x_m`; y, z follow.
    pub const DHAT: usize = 10;
    /// `Lhat_phi`; theta, psi follow.
    pub const LHAT: usize = 13;
    /// `s_x`; y, z, phi, theta, psi follow.
    pub const S: usize = 16;
}

/// Signals a plant FMU's inputs take: the command.
pub const PLANT_SOURCES: &[Source<'static>] = &[real("U1"), real("U2"), real("U3"), real("U4")];

/// The values of [`PLANT_SOURCES`].
pub fn plant_source_values(c: &Command) -> [f64; 4] {
    c.u
}

/// Outputs read from a plant FMU, in this order (indices in [`plt`]).
pub const PLANT_WANTED: &[Wanted<'static>] = &[
    out("x", true),
    out("y", true),
    out("z", true),
    out("phi", true),
    out("theta", true),
    out("psi", true),
    out("vx", true),
    out("vy", true),
    out("vz", true),
    out("p", true),
    out("q", true),
    out("r", true),
    out("F_meas", false),
    out("F", false),
    out("F_contact", false),
    out("Dx_m", false),
    out("Dy_m", false),
    out("Dz_m", false),
    out("L_phi", false),
    out("L_theta", false),
    out("L_psi", false),
];

/// Indices into [`PLANT_WANTED`].
pub mod plt {
    /// `x`; the 12 state columns follow in [`super::STATE`] order.
    pub const STATE: usize = 0;
    /// `F_meas`.
    pub const F_MEAS: usize = 12;
    /// `F`.
    pub const F: usize = 13;
    /// `F_contact`.
    pub const F_CONTACT: usize = 14;
    /// `Dx_m`; y, z follow.
    pub const D_M: usize = 15;
    /// `L_phi`; theta, psi follow.
    pub const L: usize = 18;
}
