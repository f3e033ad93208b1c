//! CNSM (MODEL.md §6): ESO + nonsingular terminal sliding mode in the position loop, the
//! CNGFTSM attitude law. Section `[cnsm]` holds the surface; γ, λ, ε come from
//! `[cngftsm.position]`.

use super::cngftsm::{CngftsmGains, Ngftsm, SmcGains};
use super::param::{Bound, GainParam, Gains};
use super::surface::{sig, switch};
use super::bracket::{Compensation, Law};
use crate::options::{Options, Switching};
use amsim_plant::validate;
use serde::{Deserialize, Serialize};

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

type P = GainParam<CnsmGains>;

impl Gains for CnsmGains {
    #[rustfmt::skip]
    const PARAMS: &'static [P] = &[
        P::real("cnsm.b", None, Bound::Positive, |g| g.b, |g, v| g.b = v,
            "CNSM position surface gain b (s = e + |de|^(p/q) sgn(de) / b)"),
        P::odd("cnsm.p", |g| g.p, |g, v| g.p = v,
            "CNSM exponent numerator p (positive odd, 1 < p/q < 2)"),
        P::odd("cnsm.q", |g| g.q, |g, v| g.q = v,
            "CNSM exponent denominator q (positive odd)"),
    ];
}

/// CNSM position bracket: `s = e + (1/b)|ė|^(p/q) sgn ė`,
/// `v = b (q/p)|ė|^(2 − p/q) sgn ė + γ s + λ sw(s)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CnsmBracket {
    b: f64,
    ratio: f64,
    gamma: f64,
    lambda: f64,
    epsilon: f64,
    switching: Switching,
}

impl CnsmBracket {
    /// CNSM with its own `(b, p, q)` and the reaching gains γ, λ, ε of `reach`.
    pub fn new(g: CnsmGains, reach: SmcGains<false>, switching: Switching) -> Self {
        Self {
            b: g.b,
            ratio: f64::from(g.p) / f64::from(g.q),
            gamma: reach.gamma,
            lambda: reach.lambda,
            epsilon: reach.epsilon,
            switching,
        }
    }

    /// `(v, s)` for error `e` and error rate `de`.
    #[inline]
    pub fn bracket(&self, e: f64, de: f64) -> (f64, f64) {
        let s = e + sig(de, self.ratio) / self.b;
        let v = self.b / self.ratio * sig(de, 2.0 - self.ratio)
            + self.gamma * s
            + self.lambda * switch(s, self.epsilon, self.switching);
        (v, s)
    }
}

/// The CNSM brackets: [`CnsmBracket`] in x, y, z, the CNGFTSM attitude NGFTSM in φ, θ, ψ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cnsm {
    position: CnsmBracket,
    attitude: Ngftsm,
}

impl Cnsm {
    /// The CNSM brackets for its gains `cnsm`, the CNGFTSM gains `smc` it shares (the position
    /// reaching law, the attitude channels) and `options`.
    pub fn new(cnsm: &CnsmGains, smc: &CngftsmGains, options: &Options) -> Self {
        let o = options;
        Self {
            position: CnsmBracket::new(*cnsm, smc.position, o.switching),
            attitude: Ngftsm::new(smc.attitude, o.switching, o.surface_derivative),
        }
    }
}

impl Law for Cnsm {
    const COMPENSATION: Compensation = Compensation::Estimates;
    const INTEGRATES: bool = false;

    #[inline]
    fn position(&self, e: f64, de: f64, _integral: f64) -> (f64, f64) {
        self.position.bracket(e, de)
    }

    #[inline]
    fn attitude(&self, e: f64, de: f64, _integral: f64) -> (f64, f64) {
        self.attitude.bracket(e, de)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;
    use amsim_plant::maths;

    #[test]
    fn cnsm_sliding_variable_obeys_its_reaching_law() {
        // ṡ = ė + (1/b)(p/q)|ė|^(p/q−1) ë with ë = −v gives ṡ = −(1/b)(p/q)|ė|^(p/q−1)(γ s + λ sat).
        let law = CnsmBracket::new(
            CnsmGains::default(),
            SmcGains::<false>::PAPER,
            Switching::Sat,
        );
        let (e, de) = (0.3, -0.4);
        let (v, s) = law.bracket(e, de);
        let dde = -v;
        let ratio = 5.0 / 3.0;
        let ds = de + (1.0 / 1.5) * ratio * maths::powf(de.abs(), ratio - 1.0) * dde;
        let expect =
            -(1.0 / 1.5) * ratio * maths::powf(de.abs(), ratio - 1.0) * (2.0 * s + 10.0 * (s / 2.0));
        assert!((ds - expect).abs() < 1e-12);
    }

    #[test]
    fn an_even_exponent_override_is_rejected_naming_itself() {
        let e = Scenario::parse("", "x", &["cnsm.p=2".into()])
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("--set cnsm.p=2:") && e.contains("positive odd"),
            "{e}"
        );
    }
}
