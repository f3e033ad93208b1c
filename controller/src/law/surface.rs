//! Per-channel control brackets `v(e, ė)` of the five laws (MODEL.md §5, §6).
//!
//! Every law closes a channel as `ë = −v + (disturbance − estimate)`; these functions compute
//! `v` and the law's sliding variable for one channel.

use crate::gains::{CnsmGains, IbcChannelGains, PidGains, SmcGains};
use crate::maths;
use crate::options::{SurfaceDerivative, Switching};

/// `|x|^a sgn(x)`.
#[inline]
pub fn sig(x: f64, a: f64) -> f64 {
    maths::powf(x.abs(), a).copysign(x)
}

/// The switching function: `sat(s/ε)` or `sgn(s/ε)` (with sgn 0 = 0).
#[inline]
pub fn switch(s: f64, epsilon: f64, kind: Switching) -> f64 {
    match kind {
        Switching::Sat => (s / epsilon).clamp(-1.0, 1.0),
        Switching::Sign => {
            if s > 0.0 {
                1.0
            } else if s < 0.0 {
                -1.0
            } else {
                0.0
            }
        }
    }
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

/// CNSM position law: `s = e + (1/b)|ė|^(p/q) sgn ė`,
/// `v = b (q/p)|ė|^(2 − p/q) sgn ė + γ s + λ sw(s)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cnsm {
    b: f64,
    ratio: f64,
    gamma: f64,
    lambda: f64,
    epsilon: f64,
    switching: Switching,
}

impl Cnsm {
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

/// PID: `v = Kp e + Ki ∫e + Kd ė`. Reports s = 0 (no sliding surface).
#[inline]
pub fn pid<const A: bool>(g: &PidGains<A>, e: f64, de: f64, integral: f64) -> (f64, f64) {
    (g.kp * e + g.ki * integral + g.kd * de, 0.0)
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

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn cnsm_sliding_variable_obeys_its_reaching_law() {
        // ṡ = ė + (1/b)(p/q)|ė|^(p/q−1) ë with ë = −v gives ṡ = −(1/b)(p/q)|ė|^(p/q−1)(γ s + λ sat).
        let law = Cnsm::new(
            CnsmGains::default(),
            SmcGains::<false>::PAPER,
            Switching::Sat,
        );
        let (e, de) = (0.3, -0.4);
        let (v, s) = law.bracket(e, de);
        let dde = -v;
        let ratio = 5.0 / 3.0;
        let ds = de + (1.0 / 1.5) * ratio * maths::powf(de.abs(), ratio - 1.0) * dde;
        let expect = -(1.0 / 1.5)
            * ratio
            * maths::powf(de.abs(), ratio - 1.0)
            * (2.0 * s + 10.0 * (s / 2.0));
        assert!((ds - expect).abs() < 1e-12);
    }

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
