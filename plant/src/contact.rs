//! An optional contact surface touched by the tool tip at the end of the rigid arm.
//!
//! The surface is a plane through `point` with outward normal `n` (pointing from the wall
//! towards the vehicle). The tool tip sits at `tip = p + L·b1`, where `b1 = (cψcθ, sψcθ, −sθ)`
//! is the body x axis of the ZYX Euler rotation and `L` the effective arm length beyond the
//! body. Its velocity is `v + L·db1/dt`, with `db1/dt` from the Euler rates (the state's p, q, r
//! are φ̇, θ̇, ψ̇, MODEL.md §1); b1 does not depend on φ.
//!
//! - Penetration `δ = −(tip − point)·n`, rate `δ̇ = −v_tip·n`; no force for δ ≤ 0.
//! - Normal force: Kelvin–Voigt `F_n = max(0, k δ + c δ̇)`, or Hunt–Crossley
//!   `F_n = max(0, k δ^e (1 + λ δ̇))` (λ = `damping`, in s/m). The surface never pulls.
//! - Friction: regularised Coulomb `F_t = −μ F_n v_t / √(|v_t|² + v_s²)` with `v_t` the tip's
//!   velocity along the plane and `v_s` = `friction_velocity`. It always opposes sliding and
//!   its magnitude approaches μ F_n once |v_t| ≫ v_s.
//! - The force on the vehicle is `F = F_n n + F_t`; it adds `F/m` to the translational
//!   accelerations. Its moment about the centre of mass `M = (L b1) × F` (world frame) is
//!   rotated into the body frame, divided by Ix, Iy, Iz and added to the p, q, r channels —
//!   the same way eq. (2) applies the body torques `l U_j` to the Euler-rate channels. With
//!   `moment = false` the moment is dropped (the paper's assumption of a force through the
//!   centre of mass).
//!
//! With `enabled = false` (the default) the plant never calls into this module, so the paper
//! scenario is unchanged bit for bit; an enabled surface that the tip does not touch returns
//! before any arithmetic reaches the derivative, so it changes nothing either.

use crate::geometry::{rotation, Vec3};
use crate::maths;
use crate::params::PlantParams;
use crate::state::*;
use crate::validate;
use serde::{Deserialize, Serialize};

/// The normal-force law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactModel {
    /// Linear spring–damper `max(0, k δ + c δ̇)` (default).
    #[default]
    KelvinVoigt,
    /// Hunt–Crossley `max(0, k δ^e (1 + λ δ̇))`: no force jump at first touch.
    HuntCrossley,
}

/// The force sensor on the surface (the paper's pressure sensor and 200 Sa/s acquisition card).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorParams {
    /// Sample rate in Sa/s; the reading is held between samples (0: every loop sample).
    #[serde(deserialize_with = "validate::non_negative")]
    pub rate: f64,
    /// Standard deviation of the additive Gaussian noise, N (0: exact).
    #[serde(deserialize_with = "validate::non_negative")]
    pub noise: f64,
    /// Seed of the noise (`amsim_plant::noise`, stream [`SENSOR_STREAM`]).
    pub seed: u64,
}

/// The noise stream of the contact-force sensor.
pub const SENSOR_STREAM: u64 = 0x0046_4d65_6173; // ASCII "FMeas"

impl Default for SensorParams {
    /// 200 Sa/s (the paper's acquisition card), no noise, seed 0.
    fn default() -> Self {
        Self {
            rate: 200.0,
            noise: 0.0,
            seed: 0,
        }
    }
}

impl SensorParams {
    /// Index of the sensor sample that is current at loop sample `k` of period `h`.
    #[inline]
    pub fn sample_index(&self, k: u64, h: f64) -> u64 {
        if self.rate <= 0.0 {
            return k;
        }
        // The tiny offset keeps instants that are exact multiples of the sensor period (up to
        // rounding of k·h) on the new sample.
        ((k as f64 * h * self.rate) + 1e-9).floor() as u64
    }

    /// Whether loop sample `k` is the first one of its sensor sample (a new reading is taken).
    #[inline]
    pub fn is_tick(&self, k: u64, h: f64) -> bool {
        k == 0 || self.sample_index(k, h) != self.sample_index(k - 1, h)
    }

    /// The reading of a true normal force `force` taken as sensor sample `index`.
    #[inline]
    pub fn read(&self, force: f64, index: u64) -> f64 {
        if self.noise == 0.0 {
            force
        } else {
            force + self.noise * crate::noise::normal(self.seed, SENSOR_STREAM, index)
        }
    }
}

/// Contact-surface parameters (scenario table `[contact]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ContactParams {
    /// Whether the surface exists.
    pub enabled: bool,
    /// A point of the plane, m (world frame).
    #[serde(deserialize_with = "validate::finite3")]
    pub point: [f64; 3],
    /// The plane's normal, pointing from the wall towards the vehicle (normalised on use;
    /// a zero vector is rejected).
    #[serde(deserialize_with = "validate::nonzero3")]
    pub normal: [f64; 3],
    /// Effective arm length L beyond the body (centre of mass to tool tip along body x), m.
    #[serde(deserialize_with = "validate::non_negative")]
    pub arm_length: f64,
    /// Normal-force law.
    pub model: ContactModel,
    /// Stiffness k: N/m (Kelvin–Voigt) or N/m^e (Hunt–Crossley).
    #[serde(deserialize_with = "validate::non_negative")]
    pub stiffness: f64,
    /// Damping: c in N·s/m (Kelvin–Voigt) or λ in s/m (Hunt–Crossley).
    #[serde(deserialize_with = "validate::non_negative")]
    pub damping: f64,
    /// Hunt–Crossley exponent e.
    #[serde(deserialize_with = "validate::positive")]
    pub exponent: f64,
    /// Coulomb friction coefficient μ.
    #[serde(deserialize_with = "validate::non_negative")]
    pub friction: f64,
    /// Regularisation speed v_s of the friction law, m/s.
    #[serde(deserialize_with = "validate::positive")]
    pub friction_velocity: f64,
    /// Whether the contact force's moment about the centre of mass acts on the attitude.
    pub moment: bool,
    /// The force sensor on the surface.
    pub sensor: SensorParams,
}

impl Default for ContactParams {
    /// Disabled; when enabled: a board at x = 0 facing −x, L = 0.2 m, Kelvin–Voigt
    /// k = 2000 N/m, c = 60 N·s/m, μ = 0.3, v_s = 0.01 m/s, moment on.
    fn default() -> Self {
        Self {
            enabled: false,
            point: [0.0; 3],
            normal: [-1.0, 0.0, 0.0],
            arm_length: 0.2,
            model: ContactModel::KelvinVoigt,
            stiffness: 2000.0,
            damping: 60.0,
            exponent: 1.5,
            friction: 0.3,
            friction_velocity: 0.01,
            moment: true,
            sensor: SensorParams::default(),
        }
    }
}

/// The contact force at one state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactForce {
    /// Normal force F_n ≥ 0, N.
    pub normal: f64,
    /// Total force on the vehicle (normal + friction), world frame, N.
    pub force: Vec3,
    /// Moment about the centre of mass, body frame, N·m (zero with `moment = false`).
    pub moment_body: Vec3,
    /// Penetration δ, m (≤ 0: no contact).
    pub penetration: f64,
}

/// A contact surface ready for evaluation (normal normalised).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    params: ContactParams,
    n: Vec3,
    point: Vec3,
}

/// The position `(x, y, z)` of state `x`.
#[inline]
fn position(x: &[f64; 12]) -> Vec3 {
    Vec3::new(x[X], x[Y], x[Z])
}

impl Surface {
    /// The surface of `params`, or `None` if it is disabled (or its normal is degenerate).
    pub fn new(params: &ContactParams) -> Option<Self> {
        if !params.enabled {
            return None;
        }
        let normal = Vec3::from(params.normal);
        let len = normal.dot(&normal).sqrt();
        if !(len.is_finite() && len > 0.0) {
            return None;
        }
        Some(Self {
            params: *params,
            n: normal / len,
            point: Vec3::from(params.point),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &ContactParams {
        &self.params
    }

    /// The unit normal.
    pub fn unit_normal(&self) -> Vec3 {
        self.n
    }

    /// Tool-tip position and velocity for state `x`, world frame: `p + L b₁` and
    /// `v + L ḃ₁` (b₁ = R e₁ depends on θ and ψ only).
    pub fn tip(&self, x: &[f64; 12]) -> (Vec3, Vec3) {
        let l = self.params.arm_length;
        let (sth, cth) = maths::sin_cos(x[THETA]);
        let (spsi, cpsi) = maths::sin_cos(x[PSI]);
        let b1 = Vec3::new(cpsi * cth, spsi * cth, -sth);
        let (dth, dpsi) = (x[Q], x[R]);
        let db1 = Vec3::new(
            -spsi * dpsi * cth - cpsi * sth * dth,
            cpsi * dpsi * cth - spsi * sth * dth,
            -cth * dth,
        );
        let v = Vec3::new(x[VX], x[VY], x[VZ]);
        (position(x) + b1 * l, v + db1 * l)
    }

    /// The contact force at state `x`; `None` when the tip does not touch the surface.
    #[inline]
    pub fn force(&self, x: &[f64; 12]) -> Option<ContactForce> {
        let c = &self.params;
        let (tip, vtip) = self.tip(x);
        let delta = -(tip - self.point).dot(&self.n);
        if delta <= 0.0 {
            return None;
        }
        let vn = vtip.dot(&self.n);
        let ddelta = -vn;
        let fn_ = match c.model {
            ContactModel::KelvinVoigt => c.stiffness * delta + c.damping * ddelta,
            ContactModel::HuntCrossley => {
                c.stiffness * maths::powf(delta, c.exponent) * (1.0 + c.damping * ddelta)
            }
        }
        .max(0.0);
        let vt = vtip - self.n * vn;
        let scale = -c.friction * fn_ / (vt.dot(&vt) + maths::powi(c.friction_velocity, 2)).sqrt();
        let force = self.n * fn_ + vt * scale;
        let moment_body = if c.moment {
            let arm = tip - position(x);
            to_body(x, &arm.cross(&force))
        } else {
            Vec3::zeros()
        };
        Some(ContactForce {
            normal: fn_,
            force,
            moment_body,
            penetration: delta,
        })
    }

    /// The normal force F_n at state `x` (0 without contact), N.
    #[inline]
    pub fn normal_force(&self, x: &[f64; 12]) -> f64 {
        self.force(x).map_or(0.0, |f| f.normal)
    }

    /// Add the contact's accelerations to the derivative `dx` of state `x`.
    #[inline]
    pub fn apply(&self, par: &PlantParams, x: &[f64; 12], dx: &mut [f64; 12]) {
        let Some(f) = self.force(x) else {
            return;
        };
        dx[VX] += f.force[0] / par.m;
        dx[VY] += f.force[1] / par.m;
        dx[VZ] += f.force[2] / par.m;
        if self.params.moment {
            dx[P] += f.moment_body[0] / par.ix;
            dx[Q] += f.moment_body[1] / par.iy;
            dx[R] += f.moment_body[2] / par.iz;
        }
    }
}

/// A world-frame vector in the body frame, `Rᵀ w` with R = Rz(ψ) Ry(θ) Rx(φ) of state `x`.
pub fn to_body(x: &[f64; 12], w: &Vec3) -> Vec3 {
    rotation([x[PHI], x[THETA], x[PSI]]).inverse_transform_vector(w)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wall() -> ContactParams {
        ContactParams {
            enabled: true,
            ..ContactParams::default()
        }
    }

    fn state_with_tip_at(x_tip: f64) -> [f64; 12] {
        let mut x = [0.0; 12];
        x[X] = x_tip - 0.2;
        x
    }

    #[test]
    fn disabled_or_degenerate_surfaces_do_not_exist() {
        assert!(Surface::new(&ContactParams::default()).is_none());
        let mut p = wall();
        p.normal = [0.0; 3];
        assert!(Surface::new(&p).is_none());
        assert!(Surface::new(&wall()).is_some());
    }

    #[test]
    fn tip_is_at_the_end_of_the_body_x_axis_and_moves_with_the_euler_rates() {
        let s = Surface::new(&wall()).unwrap();
        let mut x = [0.0; 12];
        x[THETA] = 0.3;
        x[PSI] = 0.5;
        x[Q] = 0.7;
        x[R] = -0.4;
        let (tip, v) = s.tip(&x);
        let b1 = [
            maths::cos(0.5f64) * maths::cos(0.3f64),
            maths::sin(0.5f64) * maths::cos(0.3f64),
            -maths::sin(0.3f64),
        ];
        for i in 0..3 {
            assert!((tip[i] - 0.2 * b1[i]).abs() < 1e-15);
        }
        // Finite-difference check of the tip velocity.
        let eps = 1e-7;
        let mut x2 = x;
        x2[THETA] += eps * x[Q];
        x2[PSI] += eps * x[R];
        let (tip2, _) = s.tip(&x2);
        for i in 0..3 {
            assert!(((tip2[i] - tip[i]) / eps - v[i]).abs() < 1e-6, "{i}");
        }
    }

    #[test]
    fn kelvin_voigt_pushes_but_never_pulls() {
        let s = Surface::new(&wall()).unwrap();
        assert!(s.force(&state_with_tip_at(-0.001)).is_none());
        let mut x = state_with_tip_at(0.002);
        let f = s.force(&x).unwrap();
        assert!((f.normal - 2000.0 * 0.002).abs() < 1e-12);
        assert!((f.force[0] + 4.0).abs() < 1e-12);
        // Pulling away fast: spring minus damping would be negative, the force is clamped.
        x[VX] = -1.0;
        assert_eq!(s.force(&x).unwrap().normal, 0.0);
    }

    #[test]
    fn hunt_crossley_follows_its_law() {
        let mut p = wall();
        p.model = ContactModel::HuntCrossley;
        p.stiffness = 1e5;
        p.damping = 2.0;
        p.exponent = 1.5;
        let s = Surface::new(&p).unwrap();
        let mut x = state_with_tip_at(0.004);
        x[VX] = 0.1;
        let want = 1e5 * maths::powf(0.004f64, 1.5) * (1.0 + 2.0 * 0.1);
        assert!((s.force(&x).unwrap().normal - want).abs() < 1e-9);
    }

    #[test]
    fn friction_opposes_sliding_and_saturates_at_mu_fn() {
        let s = Surface::new(&wall()).unwrap();
        for (vy, vz) in [(0.5, 0.0), (-0.3, 0.2), (0.001, -0.002), (0.0, 2.0)] {
            let mut x = state_with_tip_at(0.002);
            x[VY] = vy;
            x[VZ] = vz;
            let f = s.force(&x).unwrap();
            let ft = [f.force[1], f.force[2]];
            let power = ft[0] * vy + ft[1] * vz;
            assert!(power < 0.0, "friction does work against sliding");
            let mag = maths::hypot(ft[0], ft[1]);
            let speed = maths::hypot(vy, vz);
            let want = 0.3 * f.normal * speed / (speed * speed + 1e-4).sqrt();
            assert!((mag - want).abs() < 1e-12);
            assert!(mag <= 0.3 * f.normal);
            // Parallel to the sliding direction.
            assert!((ft[0] * vz - ft[1] * vy).abs() < 1e-12);
        }
        let mut x = state_with_tip_at(0.002);
        x[VY] = 10.0;
        let f = s.force(&x).unwrap();
        assert!((f.force[1] + 0.3 * f.normal).abs() < 1e-6 * f.normal);
    }

    #[test]
    fn moment_is_arm_cross_force_in_the_body_frame() {
        let s = Surface::new(&wall()).unwrap();
        // Pitched by θ: tip at L(cθ, 0, −sθ); F = (−F_n, 0, 0). M_world = r × F =
        // (0, L sθ F_n·(−1)·(−1)... ) computed explicitly below, then rotated into the body.
        let th: f64 = 0.2;
        let mut x = [0.0; 12];
        x[THETA] = th;
        x[X] = 0.003 - 0.2 * maths::cos(th);
        let f = s.force(&x).unwrap();
        let fnn = f.normal;
        assert!((fnn - 6.0).abs() < 1e-9);
        // r × F with r = (L cθ, 0, −L sθ), F = (−F_n, 0, 0): (0, L sθ F_n, 0); body y = world y.
        let want_y = 0.2 * maths::sin(th) * fnn;
        assert!((f.moment_body[1] - want_y).abs() < 1e-12);
        assert!(f.moment_body[0].abs() < 1e-15 && f.moment_body[2].abs() < 1e-15);
        let mut p = wall();
        p.moment = false;
        let s = Surface::new(&p).unwrap();
        assert_eq!(s.force(&x).unwrap().moment_body, Vec3::zeros());
    }

    #[test]
    fn sensor_holds_between_samples_and_noise_is_seeded() {
        let s = SensorParams::default();
        // 200 Sa/s with a 1 ms loop: a new reading every 5 samples.
        let ticks: Vec<u64> = (0..20).filter(|&k| s.is_tick(k, 0.001)).collect();
        assert_eq!(ticks, [0, 5, 10, 15]);
        assert_eq!(s.sample_index(7, 0.001), 1);
        assert_eq!(s.read(3.0, 4), 3.0);
        let noisy = SensorParams {
            noise: 0.1,
            seed: 7,
            ..s
        };
        assert_eq!(noisy.read(3.0, 4).to_bits(), noisy.read(3.0, 4).to_bits());
        assert_ne!(noisy.read(3.0, 4), noisy.read(3.0, 5));
        let other = SensorParams { seed: 8, ..noisy };
        assert_ne!(noisy.read(3.0, 4), other.read(3.0, 4));
        let every = SensorParams { rate: 0.0, ..s };
        assert!((0..5).all(|k| every.is_tick(k, 0.001)));
    }
}
