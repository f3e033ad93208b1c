//! The interpretation choices MODEL.md marks **[option]**, with the spec's defaults.
//!
//! The paper's printed equations have gaps and typos; MODEL.md decides a default for each and
//! requires the literal reading to stay selectable. Every enum here is one such decision.

use serde::{Deserialize, Serialize};

/// Reaching-law switching function `λ·sw(s)` (MODEL.md §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Switching {
    /// `sat(s/ε) = clamp(s/ε, −1, 1)` (default).
    #[default]
    Sat,
    /// The printed `sgn(s/ε)`: pure sign (chatters; flips the vehicle in the paper scenario).
    Sign,
}

/// The last term of the NGFTSM bracket, `(1/β)(p/q)|e|^(p/q−1) ė`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SurfaceDerivative {
    /// The exact derivative of the surface's terminal term (default).
    #[default]
    Exact,
    /// Keep the extra `sgn(e)` factor printed in eqs. (17), (22), (25).
    PrintedSgn,
}

/// How the desired roll and pitch are obtained from the virtual inputs (eqs. 20, 21, 23).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AngleInversion {
    /// `asin(clamp(·, −1, 1))` of (20)/(21) (default).
    #[default]
    Asin,
    /// `atan(·)` without a clamp (the literal function of eq. 23).
    Atan,
    /// Eq. (23) exactly as printed: ±π/2 outside [−1, 1], `atan` inside.
    AtanPiecewise,
    /// Exact thrust-vector inversion: θ_d = atan2(u_x, u_z), φ_d = atan2(−u_y cos θ_d, u_z).
    ThrustVector,
}

/// The desired-angle rate ω_d used in the attitude error rate ė = ω − ω_d.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DesiredRate {
    /// ω_d = 0: desired angles are treated as set-points (default).
    #[default]
    Zero,
    /// A dirty derivative of the desired angles (time constant `rate_filter_tau`), and the
    /// analytic dθ_d/dt in force mode.
    Filtered,
}

/// Scaling of the yaw torque U4 in eq. (25).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum U4Scaling {
    /// `U4 = −(L̂ψ + vψ) Iz / l`: the missing 1/l restored (default).
    #[default]
    Restored,
    /// `U4 = −(L̂ψ + vψ) Iz` as printed.
    Printed,
}

/// The virtual input `u_i` the position ESO is fed with (MODEL.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EsoInput {
    /// Realized: from the applied U1 and the measured attitude, eq. (6) (default).
    #[default]
    Realized,
    /// Commanded: the control law's u_i of (17)/(22).
    Commanded,
}

/// What the force law of eq. (5) regulates (MODEL.md §11.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ForceFeedback {
    /// The paper: θ_d = atan(F_d / (m g)), the estimate F = m g tan θ only (default).
    #[default]
    Estimate,
    /// θ_d = atan(F_c / (m g)) with F_c = F_d + k_p e + k_i ∫e, e = F_d − F_meas from the
    /// board's sensor (the integral runs only in force mode while F_meas > 10 % of F_d).
    Measured,
}

/// All interpretation options of one run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Options {
    /// Reaching-law switching function.
    pub switching: Switching,
    /// Last term of the NGFTSM bracket.
    pub surface_derivative: SurfaceDerivative,
    /// Desired-angle inversion.
    pub angle_inversion: AngleInversion,
    /// Desired-angle rate.
    pub desired_rate: DesiredRate,
    /// Time constant τ of the desired-angle dirty derivative, s.
    #[serde(deserialize_with = "amsim_plant::validate::positive")]
    pub rate_filter_tau: f64,
    /// U4 scaling.
    pub u4_scaling: U4Scaling,
    /// Position-ESO input.
    pub eso_input: EsoInput,
    /// What the force law regulates.
    pub force_feedback: ForceFeedback,
    /// Proportional gain k_p of the measured-force correction (dimensionless).
    #[serde(deserialize_with = "amsim_plant::validate::non_negative")]
    pub force_kp: f64,
    /// Integral gain k_i of the measured-force correction, 1/s.
    #[serde(deserialize_with = "amsim_plant::validate::non_negative")]
    pub force_ki: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            switching: Switching::Sat,
            surface_derivative: SurfaceDerivative::Exact,
            angle_inversion: AngleInversion::Asin,
            desired_rate: DesiredRate::Zero,
            rate_filter_tau: 0.01,
            u4_scaling: U4Scaling::Restored,
            eso_input: EsoInput::Realized,
            force_feedback: ForceFeedback::Estimate,
            force_kp: 0.0,
            force_ki: 1.0,
        }
    }
}
