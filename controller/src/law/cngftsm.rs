//! CNGFTSM, the paper's law (MODEL.md §5): NGFTSM brackets in both loops, the ESO estimates
//! compensated. Its gains (Tables 2 and 3, section `[cngftsm]`) also serve GFTSM and the
//! attitude loop of CNSM.

use super::param::{Bound, GainParam, Gains};
use super::surface::switch;
use super::bracket::{Compensation, Law};
use amsim_plant::maths;
use crate::options::{Options, SurfaceDerivative, Switching};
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

/// CNGFTSM (and GFTSM) gains, section `[cngftsm]`.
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

type P = GainParam<CngftsmGains>;

impl Gains for CngftsmGains {
    #[rustfmt::skip]
    const PARAMS: &'static [P] = &[
        P::real("cngftsm.position.lambda", Some("m/s2"), Bound::NonNegative,
            |g| g.position.lambda, |g, v| g.position.lambda = v,
            "Position NGFTSM: switching gain lambda (Table 2)"),
        P::real("cngftsm.position.gamma", Some("1/s"), Bound::NonNegative,
            |g| g.position.gamma, |g, v| g.position.gamma = v,
            "Position NGFTSM: proportional reaching gain gamma"),
        P::real("cngftsm.position.alpha", Some("1/s"), Bound::Positive,
            |g| g.position.alpha, |g, v| g.position.alpha = v,
            "Position NGFTSM: linear surface gain alpha"),
        P::real("cngftsm.position.beta", None, Bound::Positive,
            |g| g.position.beta, |g, v| g.position.beta = v,
            "Position NGFTSM: terminal surface gain beta (term scaled by 1/beta; unit m^(1-p/q) s)"),
        P::odd("cngftsm.position.p", |g| g.position.p, |g, v| g.position.p = v,
            "Position NGFTSM: exponent numerator p (positive odd)"),
        P::odd("cngftsm.position.q", |g| g.position.q, |g, v| g.position.q = v,
            "Position NGFTSM: exponent denominator q (positive odd)"),
        P::real("cngftsm.position.epsilon", Some("m/s"), Bound::Positive,
            |g| g.position.epsilon, |g, v| g.position.epsilon = v,
            "Position NGFTSM: boundary layer epsilon"),
        P::real("cngftsm.attitude.lambda", Some("rad/s2"), Bound::NonNegative,
            |g| g.attitude.lambda, |g, v| g.attitude.lambda = v,
            "Attitude NGFTSM: switching gain lambda (Table 3)"),
        P::real("cngftsm.attitude.gamma", Some("1/s"), Bound::NonNegative,
            |g| g.attitude.gamma, |g, v| g.attitude.gamma = v,
            "Attitude NGFTSM: proportional reaching gain gamma"),
        P::real("cngftsm.attitude.alpha", Some("1/s"), Bound::Positive,
            |g| g.attitude.alpha, |g, v| g.attitude.alpha = v,
            "Attitude NGFTSM: linear surface gain alpha"),
        P::real("cngftsm.attitude.beta", None, Bound::Positive,
            |g| g.attitude.beta, |g, v| g.attitude.beta = v,
            "Attitude NGFTSM: terminal surface gain beta"),
        P::odd("cngftsm.attitude.p", |g| g.attitude.p, |g, v| g.attitude.p = v,
            "Attitude NGFTSM: exponent numerator p (positive odd)"),
        P::odd("cngftsm.attitude.q", |g| g.attitude.q, |g, v| g.attitude.q = v,
            "Attitude NGFTSM: exponent denominator q (positive odd)"),
        P::real("cngftsm.attitude.epsilon", Some("rad/s"), Bound::Positive,
            |g| g.attitude.epsilon, |g, v| g.attitude.epsilon = v,
            "Attitude NGFTSM: boundary layer epsilon"),
    ];
}

/// Precomputed NGFTSM channel law for one gain set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ngftsm {
    g: SmcGains<false>,
    /// p/q.
    ratio: f64,
    inv_beta: f64,
    switching: Switching,
    derivative: SurfaceDerivative,
}

impl Ngftsm {
    /// The law for gains `g` and the two bracket options.
    pub fn new<const A: bool>(
        g: SmcGains<A>,
        switching: Switching,
        derivative: SurfaceDerivative,
    ) -> Self {
        let g = SmcGains::<false> {
            lambda: g.lambda,
            gamma: g.gamma,
            alpha: g.alpha,
            beta: g.beta,
            p: g.p,
            q: g.q,
            epsilon: g.epsilon,
        };
        Self {
            g,
            ratio: f64::from(g.p) / f64::from(g.q),
            inv_beta: 1.0 / g.beta,
            switching,
            derivative,
        }
    }

    /// `(v, s)` for error `e` and error rate `de`:
    /// `s = ė + α e + (1/β)|e|^(p/q) sgn e`,
    /// `v = γ s + λ sw(s) + α ė + (1/β)(p/q)|e|^(p/q−1) ė` (× sgn e with the printed option).
    #[inline]
    pub fn bracket(&self, e: f64, de: f64) -> (f64, f64) {
        let g = &self.g;
        let ae = e.abs();
        // |e|^(p/q − 1); p = q gives exactly 1 (also at e = 0, where |e|^0 = 1).
        let pw = if g.p == g.q {
            1.0
        } else {
            maths::powf(ae, self.ratio - 1.0)
        };
        let terminal = pw * e; // |e|^(p/q) sgn e
        let s = de + g.alpha * e + self.inv_beta * terminal;
        let mut last = self.inv_beta * self.ratio * pw * de;
        if self.derivative == SurfaceDerivative::PrintedSgn {
            last *= if e > 0.0 {
                1.0
            } else if e < 0.0 {
                -1.0
            } else {
                0.0
            };
        }
        let v = g.gamma * s + g.lambda * switch(s, g.epsilon, self.switching) + g.alpha * de + last;
        (v, s)
    }
}

/// The CNGFTSM brackets: NGFTSM with the position gains in x, y, z, with the attitude gains
/// in φ, θ, ψ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cngftsm {
    position: Ngftsm,
    attitude: Ngftsm,
}

impl Cngftsm {
    /// The brackets of `gains` under `options`.
    pub fn new(gains: &CngftsmGains, options: &Options) -> Self {
        let (sw, der) = (options.switching, options.surface_derivative);
        Self {
            position: Ngftsm::new(gains.position, sw, der),
            attitude: Ngftsm::new(gains.attitude, sw, der),
        }
    }
}

impl Law for Cngftsm {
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

    /// The bracket's non-reaching terms are the time derivative of the surface's error terms:
    /// d/dt(α e + (1/β)|e|^(p/q) sgn e) = α ė + (1/β)(p/q)|e|^(p/q−1) ė — the identity behind
    /// eq. (17) (and the reason the printed extra sgn(e) is dropped). Checked by central
    /// differences along e(t) = 0.3 sin(2t) − 0.05, which crosses zero with both signs.
    #[test]
    fn surface_derivative_identity_of_eq_17_holds_numerically() {
        let g = SmcGains {
            gamma: 0.0,
            lambda: 0.0,
            ..SmcGains::<false>::PAPER
        };
        let law = Ngftsm::new(g, Switching::Sat, SurfaceDerivative::Exact);
        let e = |t: f64| 0.3 * maths::sin(2.0 * t) - 0.05;
        let de = |t: f64| 0.6 * maths::cos(2.0 * t);
        let surface_terms = |t: f64| {
            let ee = e(t);
            g.alpha * ee + maths::powf(ee.abs(), 5.0 / 3.0).copysign(ee) / g.beta
        };
        let dt = 1e-6;
        for i in 0..200 {
            let t = i as f64 * 0.0137;
            let numeric = (surface_terms(t + dt) - surface_terms(t - dt)) / (2.0 * dt);
            // γ = λ = 0 leaves exactly α ė + (1/β)(p/q)|e|^(p/q−1) ė in v.
            let (analytic, _) = law.bracket(e(t), de(t));
            assert!(
                (numeric - analytic).abs() < 1e-7,
                "t={t}: {numeric} vs {analytic}"
            );
        }
        // With the printed sgn(e), the identity breaks wherever e < 0.
        let printed = Ngftsm::new(g, Switching::Sat, SurfaceDerivative::PrintedSgn);
        let (v_exact, _) = law.bracket(-0.2, 0.5);
        let (v_printed, _) = printed.bracket(-0.2, 0.5);
        assert!((v_exact - v_printed).abs() > 1e-3);
    }

    /// Closed loop of a double integrator ë = −v: the sliding variable obeys
    /// ṡ = −γ s − λ sat(s/ε), the reaching law the Lyapunov argument (27) uses.
    #[test]
    fn closed_loop_sliding_variable_obeys_the_reaching_law() {
        let g = SmcGains::<false>::PAPER;
        let law = Ngftsm::new(g, Switching::Sat, SurfaceDerivative::Exact);
        let (mut e, mut de) = (0.8_f64, 0.0_f64);
        let h = 1e-4;
        let mut prev_s = law.bracket(e, de).1;
        for k in 0..50_000 {
            let (v, s) = law.bracket(e, de);
            if k > 0 && k % 1000 == 0 {
                let ds = (s - prev_s) / h;
                let expect = -g.gamma * s - g.lambda * (s / g.epsilon).clamp(-1.0, 1.0);
                assert!(
                    (ds - expect).abs() < 1e-2 * (1.0 + expect.abs()),
                    "{ds} vs {expect}"
                );
            }
            prev_s = s;
            // semi-implicit Euler on ë = −v
            de += -v * h;
            e += de * h;
        }
        assert!(e.abs() < 1e-3, "error converges: {e}");
    }

    fn err(text: &str) -> String {
        Scenario::parse(text, "bad.toml", &[])
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn a_partial_section_overrides_only_its_keys() {
        let s = Scenario::parse("[cngftsm.position]\nlambda = 12\n", "mine.toml", &[]).unwrap();
        assert_eq!(s.cngftsm.position.lambda, 12.0);
        assert_eq!(s.cngftsm.position.alpha, 20.0);
        assert_eq!(s.cngftsm.attitude, Scenario::default().cngftsm.attitude);
        let s = Scenario::parse("", "x", &["cngftsm.position.lambda=12".into()]).unwrap();
        assert_eq!(s.cngftsm.position.lambda, 12.0);
    }

    #[test]
    fn an_even_exponent_and_a_negative_epsilon_are_rejected_with_line_and_key() {
        let e = err("[cngftsm.attitude]\np = 4\n");
        assert!(
            e.contains("line 2") && e.contains("p = 4") && e.contains("positive odd"),
            "{e}"
        );
        let e = err("[cngftsm.position]\nalpha = 1\nepsilon = -0.5\n");
        assert!(
            e.contains("line 3") && e.contains("epsilon") && e.contains("> 0"),
            "{e}"
        );
    }
}
