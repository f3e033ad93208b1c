//! Four rotors between the controller's command and the rigid body: mixer, per-motor thrust
//! limits and first-order motor lag (an extension; off in the paper scenario).
//!
//! The model's inputs are `U1` (total thrust, N), `U2`, `U3` (force differences in N that the
//! plant multiplies by the arm `l`: roll and pitch torques are `l U2`, `l U3`) and `U4` (the
//! yaw input, torque `l U4`, MODEL.md §1). Rotor `i` produces thrust `T_i` along body z and a
//! reaction (drag) torque `±c T_i` about body z, with `c` = [`ActuatorConfig::drag_torque`] in m
//! (the ratio k_Q / k_T of the rotor's torque and thrust coefficients).
//!
//! Layouts (rotor 1 first, counted anticlockwise seen from above; rotors 1 and 3 turn
//! clockwise, so their reaction torque about +z is positive):
//!
//! - `plus`: rotors on the body axes at distance `l` — 1 front (+x), 2 left (+y), 3 back (−x),
//!   4 right (−y). `U1 = ΣT`, `U2 = T2 − T4`, `U3 = T3 − T1`, `U4 = (c/l)(T1 − T2 + T3 − T4)`.
//! - `x`: rotors on the diagonals at distance `l` from the centre — 1 front-right, 2 front-left,
//!   3 back-left, 4 back-right, each `l/√2` from both axes. `U2 = (−T1 + T2 + T3 − T4)/√2`,
//!   `U3 = (−T1 − T2 + T3 + T4)/√2`, `U1`, `U4` as for `plus` (with 1 and 3 clockwise).
//!
//! Each sample period the command is mixed into four rotor thrusts. If one leaves
//! `[thrust_min, thrust_max]`, [`Desaturation::YawFirst`] (the default, as common flight stacks
//! do) first gives up yaw: U4 is scaled by the largest factor in [0, 1] that brings every rotor
//! within its limits while U1–U3 are kept (yaw needs large thrust differences: with c = 0.016 m
//! and l = 0.25 m, a yaw torque of 0.15 N·m — the paper's 0.5 rad/s² yaw disturbance — takes
//! 9.6 N of thrust difference). Whatever still exceeds a limit is clamped per rotor
//! ([`Desaturation::Clip`] only clamps). Each rotor follows the clamped command through a first-order
//! lag `τ dT/dt = T_cmd − T`, discretised exactly for a command held over the period (zero-order
//! hold): `T(t_k + h) = T_cmd + (T(t_k) − T_cmd) e^{−h/τ}`. The body sees, over the period, the
//! constant thrust that delivers the same impulse as the exact exponential, the interval mean
//! `T_cmd + (T(t_k) − T_cmd)(τ/h)(1 − e^{−h/τ})`, mapped back to `[U1 … U4]` through the mixer.
//! With `τ = 0` the rotors follow the clamped command at once.

use crate::maths;
use crate::validate;
use serde::{Deserialize, Serialize};

/// Where the four rotors sit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Layout {
    /// Rotors on the body axes (front, left, back, right).
    #[default]
    Plus,
    /// Rotors on the diagonals (front-right, front-left, back-left, back-right).
    X,
}

/// What to do when the mixed command exceeds a rotor's limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Desaturation {
    /// Reduce U4 as far as needed (keeping U1–U3), then clamp.
    #[default]
    YawFirst,
    /// Clamp each rotor.
    Clip,
}

/// Actuator settings (scenario section `[actuators]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ActuatorConfig {
    /// Model the four rotors at all (off: the command reaches the body unchanged, as in the
    /// paper).
    pub enabled: bool,
    /// Rotor layout.
    pub layout: Layout,
    /// Lower thrust limit per rotor, N.
    #[serde(deserialize_with = "validate::finite")]
    pub thrust_min: f64,
    /// Upper thrust limit per rotor, N (must exceed `thrust_min`).
    #[serde(deserialize_with = "validate::finite")]
    pub thrust_max: f64,
    /// Motor time constant τ, s (0: no lag).
    #[serde(deserialize_with = "validate::non_negative")]
    pub tau: f64,
    /// Rotor drag-torque coefficient c = k_Q / k_T, m (reaction torque per newton of thrust).
    #[serde(deserialize_with = "validate::positive")]
    pub drag_torque: f64,
    /// Saturation strategy.
    pub desaturation: Desaturation,
}

impl Default for ActuatorConfig {
    /// Off; when enabled: `+` layout, 0–15 N per rotor (thrust-to-weight 3.4 for the 1.8 kg
    /// vehicle), τ = 20 ms, c = 0.016 m (a typical 10-inch propeller).
    fn default() -> Self {
        Self {
            enabled: false,
            layout: Layout::Plus,
            thrust_min: 0.0,
            thrust_max: 15.0,
            tau: 0.02,
            drag_torque: 0.016,
            desaturation: Desaturation::YawFirst,
        }
    }
}

/// Rotor thrusts `[T1, T2, T3, T4]`, N.
pub type Thrusts = [f64; 4];

/// The linear map between rotor thrusts and `[U1 … U4]` of one layout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mixer {
    layout: Layout,
    /// c / l.
    yaw: f64,
}

impl Mixer {
    /// The mixer of `layout` for arm `l` and drag-torque coefficient `c`.
    pub fn new(layout: Layout, l: f64, c: f64) -> Self {
        Self { layout, yaw: c / l }
    }

    /// `[U1 … U4]` produced by rotor thrusts `t`.
    #[inline]
    pub fn forward(&self, t: &Thrusts) -> [f64; 4] {
        let [t1, t2, t3, t4] = *t;
        let u4 = self.yaw * ((t1 + t3) - (t2 + t4));
        match self.layout {
            Layout::Plus => [(t1 + t3) + (t2 + t4), t2 - t4, t3 - t1, u4],
            Layout::X => {
                let s = std::f64::consts::FRAC_1_SQRT_2;
                [
                    (t1 + t3) + (t2 + t4),
                    s * ((t2 + t3) - (t1 + t4)),
                    s * ((t3 + t4) - (t1 + t2)),
                    u4,
                ]
            }
        }
    }

    /// The rotor thrusts that produce `u` exactly (the inverse of [`Mixer::forward`]).
    #[inline]
    pub fn inverse(&self, u: &[f64; 4]) -> Thrusts {
        let [u1, u2, u3, u4] = *u;
        // S = T1 − T2 + T3 − T4 from the yaw row; then T1 + T3 = (U1 + S)/2, T2 + T4 = (U1 − S)/2.
        let s = u4 / self.yaw;
        let odd = 0.25 * (u1 + s); // (T1 + T3) / 2
        let even = 0.25 * (u1 - s); // (T2 + T4) / 2
        match self.layout {
            Layout::Plus => [
                odd - 0.5 * u3,
                even + 0.5 * u2,
                odd + 0.5 * u3,
                even - 0.5 * u2,
            ],
            Layout::X => {
                // U2 √2 = (T2 − T4) + (T3 − T1), U3 √2 = (T3 − T1) + (T4 − T2).
                let r = std::f64::consts::SQRT_2 * 0.25;
                let a = r * (u2 + u3); // (T3 − T1) / 2
                let b = r * (u2 - u3); // (T2 − T4) / 2
                [odd - a, even + b, odd + a, even - b]
            }
        }
    }
}

/// The four rotors with their lag states.
#[derive(Debug, Clone, PartialEq)]
pub struct Actuators {
    config: ActuatorConfig,
    mixer: Mixer,
    /// Rotor thrusts at the start of the next period, N.
    thrust: Thrusts,
    /// `(h bits, e^{−h/τ}, (τ/h)(1 − e^{−h/τ}))` for the last period length.
    decay: (u64, f64, f64),
}

impl Actuators {
    /// Rotors of `config` on arm `l`, all four starting at thrust `initial` N (clamped to the
    /// limits).
    pub fn new(config: ActuatorConfig, l: f64, initial: f64) -> Self {
        let t0 = initial.clamp(config.thrust_min, config.thrust_max);
        Self {
            config,
            mixer: Mixer::new(config.layout, l, config.drag_torque),
            thrust: [t0; 4],
            decay: (f64::NAN.to_bits(), 0.0, 0.0),
        }
    }

    /// The configuration.
    pub fn config(&self) -> &ActuatorConfig {
        &self.config
    }

    /// The mixer.
    pub fn mixer(&self) -> &Mixer {
        &self.mixer
    }

    /// The rotor thrusts now (the lag states), N.
    pub fn thrusts(&self) -> Thrusts {
        self.thrust
    }

    /// Replace the lag states (used to restore a saved state).
    pub fn set_thrusts(&mut self, t: Thrusts) {
        self.thrust = t;
    }

    /// The rotor thrusts commanded by `u` after desaturation and the limits.
    #[inline]
    pub fn clamped(&self, u: &[f64; 4]) -> Thrusts {
        let (lo, hi) = (self.config.thrust_min, self.config.thrust_max);
        let t = self.mixer.inverse(u);
        if t.iter().all(|x| (lo..=hi).contains(x)) {
            return t;
        }
        let t = match self.config.desaturation {
            Desaturation::Clip => t,
            Desaturation::YawFirst => {
                // T_i(a) = base_i + a·yaw_i is linear in the yaw fraction a: find the largest
                // a ∈ [0, 1] that keeps every rotor within [lo, hi] (0 if none does).
                let base = self.mixer.inverse(&[u[0], u[1], u[2], 0.0]);
                let mut a: f64 = 1.0;
                for (b, x) in base.iter().zip(&t) {
                    let d = x - b;
                    if b < &lo || b > &hi {
                        a = 0.0;
                    } else if *x > hi {
                        a = a.min((hi - b) / d);
                    } else if *x < lo {
                        a = a.min((lo - b) / d);
                    }
                }
                let a = a.clamp(0.0, 1.0);
                self.mixer.inverse(&[u[0], u[1], u[2], a * u[3]])
            }
        };
        t.map(|x| x.clamp(lo, hi))
    }

    /// Hold the command `u` over a period `h`: returns the `[U1 … U4]` the body sees over the
    /// period and advances the lag states to its end.
    #[inline]
    pub fn apply(&mut self, u: &[f64; 4], h: f64) -> [f64; 4] {
        let cmd = self.clamped(u);
        let tau = self.config.tau;
        if tau <= 0.0 {
            self.thrust = cmd;
            return self.mixer.forward(&cmd);
        }
        if self.decay.0 != h.to_bits() {
            let e = maths::exp(-h / tau);
            // (τ/h)(1 − e^{−h/τ}) with exp_m1 for accuracy when h ≪ τ.
            self.decay = (h.to_bits(), e, -(tau / h) * maths::exp_m1(-h / tau));
        }
        let (_, e, mean) = self.decay;
        let start = self.thrust;
        let avg: Thrusts = std::array::from_fn(|i| cmd[i] + (start[i] - cmd[i]) * mean);
        self.thrust = std::array::from_fn(|i| cmd[i] + (start[i] - cmd[i]) * e);
        self.mixer.forward(&avg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f64; 4], b: &[f64; 4], tol: f64) -> bool {
        a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= tol * (1.0 + y.abs()))
    }

    #[test]
    fn plus_mixer_rows_are_the_torques_of_the_rotor_positions() {
        // Independent expectation: r × F for a rotor at r = (rx, ry, 0) with thrust T along z
        // gives the torque (ry T, −rx T, 0); U2 = τx / l, U3 = τy / l.
        let (l, c) = (0.25, 0.016);
        let m = Mixer::new(Layout::Plus, l, c);
        let pos = [(l, 0.0), (0.0, l), (-l, 0.0), (0.0, -l)];
        let spin = [1.0, -1.0, 1.0, -1.0];
        for i in 0..4 {
            let mut t = [0.0; 4];
            t[i] = 2.0;
            let u = m.forward(&t);
            let (rx, ry) = pos[i];
            let want = [2.0, ry * 2.0 / l, -rx * 2.0 / l, spin[i] * c * 2.0 / l];
            assert!(close(&u, &want, 1e-15), "rotor {i}: {u:?} vs {want:?}");
        }
    }

    #[test]
    fn x_mixer_rows_are_the_torques_of_the_diagonal_rotor_positions() {
        let (l, c) = (0.25, 0.016);
        let m = Mixer::new(Layout::X, l, c);
        let d = l * std::f64::consts::FRAC_1_SQRT_2;
        let pos = [(d, -d), (d, d), (-d, d), (-d, -d)];
        let spin = [1.0, -1.0, 1.0, -1.0];
        for i in 0..4 {
            let mut t = [0.0; 4];
            t[i] = 3.0;
            let u = m.forward(&t);
            let (rx, ry) = pos[i];
            let want = [3.0, ry * 3.0 / l, -rx * 3.0 / l, spin[i] * c * 3.0 / l];
            assert!(close(&u, &want, 1e-15), "rotor {i}: {u:?} vs {want:?}");
        }
    }

    #[test]
    fn the_mixer_inverts_exactly_when_no_limit_is_active() {
        for layout in [Layout::Plus, Layout::X] {
            let m = Mixer::new(layout, 0.25, 0.016);
            for u in [
                [17.64, 0.3, -0.2, 0.01],
                [30.0, -4.0, 2.5, -0.3],
                [1.0, 0.0, 0.0, 0.0],
            ] {
                let back = m.forward(&m.inverse(&u));
                assert!(
                    close(&back, &u, 4.0 * f64::EPSILON),
                    "{layout:?}: {back:?} vs {u:?}"
                );
            }
            let t = [4.0, 5.5, 3.25, 6.0];
            assert!(close(&m.inverse(&m.forward(&t)), &t, 4.0 * f64::EPSILON));
        }
        // Through the actuator with wide limits and no lag: the body sees the command.
        let cfg = ActuatorConfig {
            enabled: true,
            tau: 0.0,
            thrust_min: -1e6,
            thrust_max: 1e6,
            ..ActuatorConfig::default()
        };
        let mut a = Actuators::new(cfg, 0.25, 0.0);
        let u = [20.0, 0.7, -1.1, 0.05];
        assert!(close(&a.apply(&u, 0.001), &u, 4.0 * f64::EPSILON));
    }

    #[test]
    fn a_saturated_motor_never_exceeds_its_limit() {
        let cfg = ActuatorConfig {
            enabled: true,
            thrust_min: 0.5,
            thrust_max: 8.0,
            ..ActuatorConfig::default()
        };
        let mut a = Actuators::new(cfg, 0.25, 4.0);
        for k in 0..2000 {
            let t = k as f64 * 0.001;
            let u = [
                60.0 * maths::sin(t),
                40.0 * maths::cos(3.0 * t),
                -25.0,
                3.0 * maths::sin(7.0 * t),
            ];
            let clamped = a.clamped(&u);
            assert!(
                clamped.iter().all(|&x| (0.5..=8.0).contains(&x)),
                "{clamped:?}"
            );
            let seen = a.apply(&u, 0.001);
            // What the body sees is a mix of in-limit rotor thrusts.
            let rotors = a.mixer().inverse(&seen);
            assert!(
                rotors
                    .iter()
                    .all(|x| (0.5 - 1e-12..=8.0 + 1e-12).contains(x)),
                "{rotors:?}"
            );
            assert!(a.thrusts().iter().all(|&x| (0.5..=8.0).contains(&x)));
            assert!(seen[0] <= 32.0 + 1e-12 && seen[0] >= 2.0 - 1e-12);
        }
    }

    #[test]
    fn yaw_first_desaturation_keeps_thrust_and_tilt_torques_and_gives_up_yaw() {
        let cfg = ActuatorConfig {
            enabled: true,
            thrust_min: 0.0,
            thrust_max: 10.0,
            tau: 0.0,
            ..ActuatorConfig::default()
        };
        let a = Actuators::new(cfg, 0.25, 0.0);
        // 20 N total, a little roll, a yaw request of 1.5 (S = 23.4 N of thrust difference:
        // rotors 1 and 3 would need ≈ 11 N).
        let u = [20.0, 1.0, -0.5, 1.5];
        let t = a.clamped(&u);
        assert!(t.iter().all(|x| (0.0..=10.0).contains(x)), "{t:?}");
        let got = a.mixer().forward(&t);
        for i in 0..3 {
            assert!(
                (got[i] - u[i]).abs() < 1e-12,
                "U{}: {} vs {}",
                i + 1,
                got[i],
                u[i]
            );
        }
        assert!(got[3] > 0.0 && got[3] < u[3], "{}", got[3]);
        // The yaw kept is the most the limits allow: one rotor sits on a limit.
        assert!(t.iter().any(|&x| x == 0.0 || x == 10.0), "{t:?}");
        // Clip instead distorts the other channels.
        let clip = Actuators::new(
            ActuatorConfig {
                desaturation: Desaturation::Clip,
                ..cfg
            },
            0.25,
            0.0,
        );
        let c = clip.mixer().forward(&clip.clamped(&u));
        assert!((0..3).any(|i| (c[i] - u[i]).abs() > 1e-3), "{c:?}");
    }

    #[test]
    fn the_lag_step_response_is_one_minus_exp_sampled_at_h() {
        let tau = 0.03;
        let h = 0.001;
        let cfg = ActuatorConfig {
            enabled: true,
            tau,
            thrust_min: 0.0,
            thrust_max: 100.0,
            ..ActuatorConfig::default()
        };
        let mut a = Actuators::new(cfg, 0.25, 0.0);
        let step = [4.0, 0.0, 0.0, 0.0]; // 1 N per rotor
        let mut impulse = 0.0;
        for k in 1..=200 {
            let seen = a.apply(&step, h);
            impulse += seen[0] / 4.0 * h;
            let t = k as f64 * h;
            let want = 1.0 - maths::exp(-t / tau);
            for th in a.thrusts() {
                assert!((th - want).abs() < 1e-13, "k = {k}: {th} vs {want}");
            }
            // The impulse delivered so far is the integral of 1 − e^{−t/τ}.
            let want_impulse = t - tau * (1.0 - maths::exp(-t / tau));
            assert!((impulse - want_impulse).abs() < 1e-13, "k = {k}");
        }
    }
}
