//! Gains of the five control laws and the observers (Tables 2–4 and MODEL.md §6).

use amsim_plant::validate;
use serde::{Deserialize, Serialize};

/// Gains of one NGFTSM channel group: surface `s = ė + α e + (1/β)|e|^(p/q) sgn e`,
/// reaching law `γ s + λ sw(s/ε)`.
///
/// `ATTITUDE` only selects the paper preset used for keys a scenario file leaves out
/// (Table 2 for position, Table 3 for attitude), so a file may override single gains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(
    default,
    deny_unknown_fields,
    bound(deserialize = "SmcGains<ATTITUDE>: Default")
)]
pub struct SmcGains<const ATTITUDE: bool> {
    /// Switching gain λ.
    #[serde(deserialize_with = "validate::non_negative")]
    pub lambda: f64,
    /// Proportional reaching gain γ.
    #[serde(deserialize_with = "validate::non_negative")]
    pub gamma: f64,
    /// Linear surface gain α.
    #[serde(deserialize_with = "validate::positive")]
    pub alpha: f64,
    /// Terminal surface gain β (the term is scaled by 1/β).
    #[serde(deserialize_with = "validate::positive")]
    pub beta: f64,
    /// Exponent numerator p (positive odd).
    #[serde(deserialize_with = "validate::odd_positive")]
    pub p: u32,
    /// Exponent denominator q (positive odd).
    #[serde(deserialize_with = "validate::odd_positive")]
    pub q: u32,
    /// Boundary-layer width ε of the saturation.
    #[serde(deserialize_with = "validate::positive")]
    pub epsilon: f64,
}

/// NGFTSM gains of the position channels (default: Table 2).
pub type PositionSmcGains = SmcGains<false>;
/// NGFTSM gains of the attitude channels (default: Table 3).
pub type AttitudeSmcGains = SmcGains<true>;

impl Default for PositionSmcGains {
    fn default() -> Self {
        Self::PAPER
    }
}

impl Default for AttitudeSmcGains {
    fn default() -> Self {
        Self::PAPER
    }
}

impl PositionSmcGains {
    /// Table 2: position system.
    pub const PAPER: Self = Self {
        lambda: 10.0,
        gamma: 2.0,
        alpha: 20.0,
        beta: 50.0,
        p: 5,
        q: 3,
        epsilon: 2.0,
    };
}

impl AttitudeSmcGains {
    /// Table 3: attitude system.
    pub const PAPER: Self = Self {
        lambda: 20.0,
        gamma: 80.0,
        alpha: 100.0,
        beta: 200.0,
        p: 3,
        q: 3,
        epsilon: 2.0,
    };
}

/// CNGFTSM (and GFTSM) gains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CngftsmGains {
    /// Position channels x, y, z (Table 2).
    pub position: PositionSmcGains,
    /// Attitude channels φ, θ, ψ (Table 3); also the attitude law of CNSM.
    pub attitude: AttitudeSmcGains,
}

impl Default for CngftsmGains {
    fn default() -> Self {
        Self {
            position: PositionSmcGains::PAPER,
            attitude: AttitudeSmcGains::PAPER,
        }
    }
}

/// CNSM position-loop gains: `s = e + (1/b)|ė|^(p/q) sgn ė` (γ, λ, ε from CNGFTSM position).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CnsmGains {
    /// Surface gain b.
    #[serde(deserialize_with = "validate::positive")]
    pub b: f64,
    /// Exponent numerator p (positive odd, 1 < p/q < 2).
    #[serde(deserialize_with = "validate::odd_positive")]
    pub p: u32,
    /// Exponent denominator q (positive odd).
    #[serde(deserialize_with = "validate::odd_positive")]
    pub q: u32,
}

impl Default for CnsmGains {
    fn default() -> Self {
        Self { b: 1.5, p: 5, q: 3 }
    }
}

/// PID gains of one channel group: `v = Kp e + Ki ∫e + Kd ė` (`ATTITUDE` selects the preset).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(
    default,
    deny_unknown_fields,
    bound(deserialize = "PidGains<ATTITUDE>: Default")
)]
pub struct PidGains<const ATTITUDE: bool> {
    /// Proportional gain.
    #[serde(deserialize_with = "validate::non_negative")]
    pub kp: f64,
    /// Integral gain.
    #[serde(deserialize_with = "validate::non_negative")]
    pub ki: f64,
    /// Derivative gain.
    #[serde(deserialize_with = "validate::non_negative")]
    pub kd: f64,
}

/// CPID gains.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CpidGains {
    /// Position channels.
    pub position: PidGains<false>,
    /// Attitude channels.
    pub attitude: PidGains<true>,
}

impl Default for PidGains<false> {
    /// Kp = 30, Ki = 15, Kd = 12.
    fn default() -> Self {
        Self {
            kp: 30.0,
            ki: 15.0,
            kd: 12.0,
        }
    }
}

impl Default for PidGains<true> {
    /// Kp = 2700, Ki = 27000, Kd = 90 (triple pole at −30).
    fn default() -> Self {
        Self {
            kp: 2700.0,
            ki: 27000.0,
            kd: 90.0,
        }
    }
}

/// Integral-backstepping gains of one channel group (`ATTITUDE` selects the preset).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(
    default,
    deny_unknown_fields,
    bound(deserialize = "IbcChannelGains<ATTITUDE>: Default")
)]
pub struct IbcChannelGains<const ATTITUDE: bool> {
    /// c1.
    #[serde(deserialize_with = "validate::positive")]
    pub c1: f64,
    /// c2.
    #[serde(deserialize_with = "validate::positive")]
    pub c2: f64,
    /// λ1 (integral gain).
    #[serde(deserialize_with = "validate::non_negative")]
    pub lambda1: f64,
}

/// IBC gains.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IbcGains {
    /// Position channels.
    pub position: IbcChannelGains<false>,
    /// Attitude channels.
    pub attitude: IbcChannelGains<true>,
}

impl Default for IbcChannelGains<false> {
    /// c1 = 2, c2 = 10, λ1 = 4.
    fn default() -> Self {
        Self {
            c1: 2.0,
            c2: 10.0,
            lambda1: 4.0,
        }
    }
}

impl Default for IbcChannelGains<true> {
    /// c1 = c2 = 40, λ1 = 1600.
    fn default() -> Self {
        Self {
            c1: 40.0,
            c2: 40.0,
            lambda1: 1600.0,
        }
    }
}

/// Extended-state-observer gains (Table 4). Negative gains multiply (estimate − measurement).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObserverGains {
    /// Position ESO η1.
    #[serde(deserialize_with = "validate::negative")]
    pub eta1: f64,
    /// Position ESO η2.
    #[serde(deserialize_with = "validate::negative")]
    pub eta2: f64,
    /// Attitude ESO η3.
    #[serde(deserialize_with = "validate::negative")]
    pub eta3: f64,
    /// Attitude ESO η4.
    #[serde(deserialize_with = "validate::negative")]
    pub eta4: f64,
}

impl Default for ObserverGains {
    fn default() -> Self {
        Self {
            eta1: -20.0,
            eta2: -400.0,
            eta3: -60.0,
            eta4: -900.0,
        }
    }
}

/// The gains of every law, so one scenario serves all five controllers.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AllGains {
    /// CNGFTSM / GFTSM.
    pub cngftsm: CngftsmGains,
    /// CNSM.
    pub cnsm: CnsmGains,
    /// CPID.
    pub cpid: CpidGains,
    /// IBC.
    pub ibc: IbcGains,
}
