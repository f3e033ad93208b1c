//! IBC (MODEL.md §6): integral backstepping, no ESO; the known gyroscopic term replaces L̂.
//! Section `[ibc]`. Its sliding variables report the backstepping error e2.

use super::param::{Bound, GainParam, Gains};
use super::bracket::{Compensation, Law};
use amsim_plant::validate;
use serde::{Deserialize, Serialize};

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

type P = GainParam<IbcGains>;

impl Gains for IbcGains {
    #[rustfmt::skip]
    const PARAMS: &'static [P] = &[
        P::real("ibc.position.c1", Some("1/s"), Bound::Positive,
            |g| g.position.c1, |g, v| g.position.c1 = v, "IBC position c1"),
        P::real("ibc.position.c2", Some("1/s"), Bound::Positive,
            |g| g.position.c2, |g, v| g.position.c2 = v, "IBC position c2"),
        P::real("ibc.position.lambda1", Some("1/s2"), Bound::NonNegative,
            |g| g.position.lambda1, |g, v| g.position.lambda1 = v,
            "IBC position integral gain lambda1"),
        P::real("ibc.attitude.c1", Some("1/s"), Bound::Positive,
            |g| g.attitude.c1, |g, v| g.attitude.c1 = v, "IBC attitude c1"),
        P::real("ibc.attitude.c2", Some("1/s"), Bound::Positive,
            |g| g.attitude.c2, |g, v| g.attitude.c2 = v, "IBC attitude c2"),
        P::real("ibc.attitude.lambda1", Some("1/s2"), Bound::NonNegative,
            |g| g.attitude.lambda1, |g, v| g.attitude.lambda1 = v,
            "IBC attitude integral gain lambda1"),
    ];
}

/// Integral backstepping (Bouabdallah & Siegwart 2007). With e1 = −e, χ = ∫e1 = −∫e,
/// e2 = c1 e1 + λ1 χ − ė: acceleration command `a = (1 − c1² + λ1) e1 + (c1 + c2) e2 − c1 λ1 χ`,
/// `v = −a`. Reports e2 as its sliding-variable analogue.
#[inline]
pub fn ibc<const A: bool>(g: &IbcChannelGains<A>, e: f64, de: f64, integral: f64) -> (f64, f64) {
    let e1 = -e;
    let chi = -integral;
    let e2 = g.c1 * e1 + g.lambda1 * chi - de;
    let a = (1.0 - g.c1 * g.c1 + g.lambda1) * e1 + (g.c1 + g.c2) * e2 - g.c1 * g.lambda1 * chi;
    (-a, e2)
}

/// The IBC brackets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ibc(IbcGains);

impl Ibc {
    /// The IBC brackets for `gains`.
    pub fn new(gains: IbcGains) -> Self {
        Self(gains)
    }
}

impl Law for Ibc {
    const COMPENSATION: Compensation = Compensation::Gyroscopic;
    const INTEGRATES: bool = true;

    #[inline]
    fn position(&self, e: f64, de: f64, integral: f64) -> (f64, f64) {
        ibc(&self.0.position, e, de, integral)
    }

    #[inline]
    fn attitude(&self, e: f64, de: f64, integral: f64) -> (f64, f64) {
        ibc(&self.0.attitude, e, de, integral)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ibc_is_the_backstepping_acceleration() {
        let g = IbcChannelGains::<false> {
            c1: 2.0,
            c2: 10.0,
            lambda1: 4.0,
        };
        // Zero integral: a = (1 − c1² + λ1) e1 + (c1 + c2)(c1 e1 − ė).
        let (v, e2) = ibc(&g, 0.1, 0.2, 0.0);
        let e1 = -0.1;
        assert!((e2 - (2.0 * e1 - 0.2)).abs() < 1e-15);
        assert!((v + ((1.0 - 4.0 + 4.0) * e1 + 12.0 * e2)).abs() < 1e-15);
    }
}
