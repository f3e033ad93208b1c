//! Extended state observers (MODEL.md §4, eqs. 9 and 12).
//!
//! Discretisation: each two-state channel `dz1 = b + z2 + η_a (z1 − y)`, `dz2 = η_b (z1 − y)` is
//! linear, so it is advanced from t_{k−1} to t_k with its exact zero-order-hold solution, holding
//! the known input `b` and the measurement `y` constant over the interval at their values at
//! t_k (the newest measurement; the command is the one applied over the interval). With a
//! constant measurement this is the exact continuous solution; it is stable for every sample
//! period (Φ = e^{Ah} with A Hurwitz) and costs two multiply-adds per state.

use crate::discretize::{zoh2, zoh2_norm};
use crate::gains::ObserverGains;
use crate::options::EsoInput;
use crate::signals::{Command, Estimates, Measurement};
use crate::trig::AttitudeTrig;
use amsim_plant::PlantParams;
use nalgebra::{Matrix2, Matrix2x4, Vector4};

/// One discretised two-state ESO channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EsoChannel {
    /// `[Φ Γ]`: `(z1, z2)⁺ = Φ (z1, z2) + Γ (b, y)`.
    zoh: Matrix2x4<f64>,
    /// Estimate of the observed rate (z1 / v1).
    pub z1: f64,
    /// Estimate of the extended state (z2 = D̂/m or v2 = L̂).
    pub z2: f64,
}

/// The channel's continuous `(A, B)`: `dz/dt = A z + B (b, y)`.
fn channel_matrices(eta_a: f64, eta_b: f64) -> (Matrix2<f64>, Matrix2<f64>) {
    (
        Matrix2::new(eta_a, 1.0, eta_b, 0.0),
        Matrix2::new(1.0, -eta_a, 0.0, -eta_b),
    )
}

/// The 1-norm of the matrix whose exponential discretises a channel with gains
/// `(eta_a, eta_b)` over `h` (checked against [`crate::limits::MAX_EXPM_NORM`]).
pub fn discretisation_norm(eta_a: f64, eta_b: f64, h: f64) -> f64 {
    let (a, b) = channel_matrices(eta_a, eta_b);
    zoh2_norm(&a, &b, h)
}

impl EsoChannel {
    /// A channel with gains `(eta_a, eta_b)` discretised for period `h`, states zero.
    ///
    /// Gains and periods beyond [`crate::limits::MAX_EXPM_NORM`] (which the scenario
    /// validation refuses, naming the key) give NaN matrices, so the estimates are NaN and the
    /// run stops as diverged at its first sample instead of hanging in the discretisation.
    pub fn new(eta_a: f64, eta_b: f64, h: f64) -> Self {
        let (a, b) = channel_matrices(eta_a, eta_b);
        let zoh = zoh2(&a, &b, h).unwrap_or(Matrix2x4::repeat(f64::NAN));
        Self {
            zoh,
            z1: 0.0,
            z2: 0.0,
        }
    }

    /// Advance one period with known input `b` and measurement `y` held.
    #[inline]
    pub fn advance(&mut self, b: f64, y: f64) {
        // Column by column in index order: ((Φ₀₀ z1 + Φ₀₁ z2) + Γ₀₀ b) + Γ₀₁ y per row.
        let z = self.zoh * Vector4::new(self.z1, self.z2, b, y);
        (self.z1, self.z2) = (z[0], z[1]);
    }
}

/// Internal state of the observer, for snapshots (FMU state, IPC hand-over).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct ObserverState {
    /// `[z1, z2]` of the x, y, z, φ, θ, ψ channels.
    pub channels: [[f64; 2]; 6],
    /// Whether the first measurement has been seen.
    pub started: bool,
}

/// Both observers: three position channels and three attitude channels.
#[derive(Debug, Clone)]
pub struct Observer {
    model: PlantParams,
    input: EsoInput,
    channels: [EsoChannel; 6],
    started: bool,
}

impl Observer {
    /// Observers with `gains` for a controller model `model`, sample period `h`, states zero.
    pub fn new(gains: &ObserverGains, input: EsoInput, model: PlantParams, h: f64) -> Self {
        let pos = EsoChannel::new(gains.eta1, gains.eta2, h);
        let att = EsoChannel::new(gains.eta3, gains.eta4, h);
        Self {
            model,
            input,
            channels: [pos, pos, pos, att, att, att],
            started: false,
        }
    }

    /// The current estimates.
    pub fn estimates(&self) -> Estimates {
        let c = &self.channels;
        Estimates {
            d_m: [c[0].z2, c[1].z2, c[2].z2],
            l: [c[3].z2, c[4].z2, c[5].z2],
        }
    }

    /// Advance the estimates to the time of `meas`, given the command `applied` that was held
    /// over the interval ending there. The first call only records that the loop started: the
    /// initial estimates are zero at t_0.
    #[inline]
    pub fn update(&mut self, meas: &Measurement, applied: &Command) -> Estimates {
        self.advance(meas, applied, || AttitudeTrig::of(meas.state.angles()))
    }

    /// [`Observer::update`] with the sines and cosines of the measured angles already computed
    /// (`trig` must be `AttitudeTrig::of(meas.state.angles())`); same result, bit for bit.
    #[inline(always)]
    pub fn update_with_trig(
        &mut self,
        meas: &Measurement,
        applied: &Command,
        trig: &AttitudeTrig,
    ) -> Estimates {
        self.advance(meas, applied, || *trig)
    }

    #[inline(always)]
    fn advance(
        &mut self,
        meas: &Measurement,
        applied: &Command,
        trig: impl FnOnce() -> AttitudeTrig,
    ) -> Estimates {
        if !self.started {
            self.started = true;
            return self.estimates();
        }
        let m = &self.model;
        let s = &meas.state;
        let v = s.velocity();
        let w = s.rates();
        let virt = match self.input {
            EsoInput::Realized => {
                let AttitudeTrig {
                    sin: [sphi, sth, spsi],
                    cos: [cphi, cth, cpsi],
                } = trig();
                let a = applied.u[0] / m.m;
                [
                    a * (cphi * sth * cpsi + sphi * spsi),
                    a * (cphi * sth * spsi - sphi * cpsi),
                    a * cphi * cth,
                ]
            }
            EsoInput::Commanded => applied.virt,
        };
        let drag = m.kt / m.m;
        for i in 0..3 {
            let gravity = if i == 2 { m.g } else { 0.0 };
            self.channels[i].advance(virt[i] - drag * v[i] - gravity, v[i]);
        }
        let inertia = [m.ix, m.iy, m.iz];
        for j in 0..3 {
            self.channels[3 + j].advance(m.l * applied.u[1 + j] / inertia[j], w[j]);
        }
        self.estimates()
    }

    /// Snapshot of the internal state.
    pub fn snapshot(&self) -> ObserverState {
        ObserverState {
            channels: self.channels.map(|c| [c.z1, c.z2]),
            started: self.started,
        }
    }

    /// Restore a snapshot.
    pub fn restore(&mut self, s: &ObserverState) {
        for (c, v) in self.channels.iter_mut().zip(s.channels) {
            c.z1 = v[0];
            c.z2 = v[1];
        }
        self.started = s.started;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discretize::expm;

    /// With a constant measured rate (the vehicle held still against a constant disturbance),
    /// the ZOH observer's error follows the continuous error dynamics e' = [[η1,1],[η2,0]] e
    /// exactly: e(t) = exp(A t) e(0).
    #[test]
    fn position_eso_error_follows_the_analytic_error_dynamics() {
        let (eta1, eta2, h) = (-20.0, -400.0, 0.001);
        let d = 6.0; // constant D/m
        let mut ch = EsoChannel::new(eta1, eta2, h);
        // Held at rest: measured v = 0, applied input b = −d (the controller cancels d).
        // Error e = (z1 − v, z2 − d), e(0) = (0, −d).
        for k in 1..=500 {
            ch.advance(-d, 0.0);
            if k % 100 == 0 {
                let t = k as f64 * h;
                let e = expm(&Matrix2::new(eta1 * t, t, eta2 * t, 0.0)).unwrap();
                let e2 = e[(1, 1)] * -d;
                let e1 = e[(0, 1)] * -d;
                assert!(
                    (ch.z2 - d - e2).abs() < 1e-10,
                    "t={t}: {} vs {e2}",
                    ch.z2 - d
                );
                assert!((ch.z1 - e1).abs() < 1e-10);
            }
        }
        // Poles −10 ± 17.3j: after 2 s the error is below 6·e^{−20}·(a few).
        for _ in 0..1500 {
            ch.advance(-d, 0.0);
        }
        assert!((ch.z2 - d).abs() < 1e-7, "{}", ch.z2);
    }

    /// A vehicle accelerating freely under a constant disturbance (v = a t): the observer still
    /// converges, to within the O(h) bias of holding the newest measurement over the interval.
    #[test]
    fn attitude_eso_converges_to_a_constant_lumped_disturbance_while_accelerating() {
        let (eta3, eta4, h) = (-60.0, -900.0, 0.001);
        let l = 0.5;
        let mut ch = EsoChannel::new(eta3, eta4, h);
        for k in 1..=3000 {
            let w = l * k as f64 * h; // ω(t) = L t with zero input
            ch.advance(0.0, w);
        }
        // Ramp bias of a ZOH with the end-of-interval measurement: the input y leads by h/2 on
        // average; the estimate error is ≈ −η4·... bounded by |L|·h·(|η3| + 1)·small. Check 1 %.
        assert!((ch.z2 - l).abs() < 0.01 * l, "{}", ch.z2);
    }

    #[test]
    fn first_update_keeps_the_zero_initial_estimates() {
        let mut obs = Observer::new(
            &ObserverGains::default(),
            EsoInput::Realized,
            PlantParams::default(),
            0.001,
        );
        let meas = Measurement::default();
        let est = obs.update(
            &meas,
            &Command {
                u: [100.0; 4],
                virt: [1.0; 3],
            },
        );
        assert_eq!(est, Estimates::default());
        assert!(obs.snapshot().started);
    }
}
