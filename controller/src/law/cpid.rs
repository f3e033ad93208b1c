//! CPID (MODEL.md §6): ESO + PID in both loops. Section `[cpid]`. Its sliding variables are
//! reported as 0.

use super::param::{Bound, GainParam, Gains};
use super::bracket::{Compensation, Law};
use amsim_plant::validate;
use serde::{Deserialize, Serialize};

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

type P = GainParam<CpidGains>;

impl Gains for CpidGains {
    #[rustfmt::skip]
    const PARAMS: &'static [P] = &[
        P::real("cpid.position.kp", Some("1/s2"), Bound::NonNegative,
            |g| g.position.kp, |g, v| g.position.kp = v, "CPID position Kp"),
        P::real("cpid.position.ki", Some("1/s3"), Bound::NonNegative,
            |g| g.position.ki, |g, v| g.position.ki = v, "CPID position Ki"),
        P::real("cpid.position.kd", Some("1/s"), Bound::NonNegative,
            |g| g.position.kd, |g, v| g.position.kd = v, "CPID position Kd"),
        P::real("cpid.attitude.kp", Some("1/s2"), Bound::NonNegative,
            |g| g.attitude.kp, |g, v| g.attitude.kp = v, "CPID attitude Kp"),
        P::real("cpid.attitude.ki", Some("1/s3"), Bound::NonNegative,
            |g| g.attitude.ki, |g, v| g.attitude.ki = v, "CPID attitude Ki"),
        P::real("cpid.attitude.kd", Some("1/s"), Bound::NonNegative,
            |g| g.attitude.kd, |g, v| g.attitude.kd = v, "CPID attitude Kd"),
    ];
}

/// PID: `v = Kp e + Ki ∫e + Kd ė`. Reports s = 0 (no sliding surface).
#[inline]
pub fn pid<const A: bool>(g: &PidGains<A>, e: f64, de: f64, integral: f64) -> (f64, f64) {
    (g.kp * e + g.ki * integral + g.kd * de, 0.0)
}

/// The CPID brackets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cpid(CpidGains);

impl Cpid {
    /// The CPID brackets for `gains`.
    pub fn new(gains: CpidGains) -> Self {
        Self(gains)
    }
}

impl Law for Cpid {
    const COMPENSATION: Compensation = Compensation::Estimates;
    const INTEGRATES: bool = true;

    #[inline]
    fn position(&self, e: f64, de: f64, integral: f64) -> (f64, f64) {
        pid(&self.0.position, e, de, integral)
    }

    #[inline]
    fn attitude(&self, e: f64, de: f64, integral: f64) -> (f64, f64) {
        pid(&self.0.attitude, e, de, integral)
    }
}
