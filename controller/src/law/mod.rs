//! The control laws (MODEL.md §5, §6) behind one common structure.
//!
//! Every law computes per-channel brackets `v`; they share the virtual inputs, the thrust
//! `U1 = m u_z / (cφ cθ)`, the desired-angle inversion and the torque map (eq. 25), which
//! [`ControlLaw`] implements once. What differs per law is its brackets and gains (one module
//! each, a type implementing [`Law`], built from its own gains and options), what it
//! compensates ([`Compensation`]) and whether it integrates. The list of laws is the table of
//! `law/table.rs` ([`for_each_law!`](crate::for_each_law)); [`registry`] expands it into
//! [`ControllerKind`] and builds every law from a scenario.
//!
//! Integrators are advanced after the command is computed, `I_{k+1} = I_k + h e_k`; the x
//! channel's integrator is frozen in force mode.

use amsim_plant::maths;
// The table first: the macros it defines are used (by textual scope) in this module, in the
// modules declared after it and, through `#[macro_use] pub mod law;`, in the crate.
#[macro_use]
mod table;
pub mod bracket;
pub mod inversion;
pub mod param;
pub mod registry;
pub mod surface;

/// Declares the law modules `law/<name>.rs` of the table.
macro_rules! declare_law_modules {
    (() $($name:ident : $V:ident => $law:ty, $label:literal, $descr:literal,
      new($s:ident) $new:expr $(, gains $G:ty)?;)*) => {
        $(
            #[doc = concat!($label, ": ", $descr, ".")]
            pub mod $name;
        )*
    };
}

for_each_law!(declare_law_modules);

use crate::options::{DesiredRate, ForceFeedback, Options, U4Scaling};
use crate::scenario::Scenario;
use crate::signals::{Command, Estimates, LawDiagnostics, Measurement, ReferenceSample};
use crate::trig::AttitudeTrig;
use amsim_plant::PlantParams;
pub use bracket::{Compensation, Law};
use inversion::{desired_angles, force_pitch, force_pitch_rate};
use registry::LawSet;
pub use registry::{ControllerKind, UnknownLaw, GAIN_PARAM_COUNT};

/// Lower bound of `cφ cθ` in `U1 = m u_z / (cφ cθ)` (MODEL.md §5 guard).
pub const TILT_GUARD: f64 = 1e-3;

/// The law's internal state (integrators, rate filters, counters), for snapshots.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct LawState {
    /// ∫e of the x, y, z, φ, θ, ψ channels (laws that integrate).
    pub integral: [f64; 6],
    /// Previous desired angles `[φ_d, θ_d, ψ_d]` (rate filter input).
    pub prev_desired: [f64; 3],
    /// Filtered desired-angle rates.
    pub desired_rate: [f64; 3],
    /// Whether a sample has been computed (the rate filter starts without a kick).
    pub started: bool,
    /// How many samples hit the `cφ cθ` guard.
    pub tilt_guard_hits: u64,
    /// ∫(F_d − F_meas) of the measured-force correction, N·s (0 outside force mode).
    pub force_integral: f64,
}

/// A control law instance: gains, options, controller model and state.
#[derive(Debug, Clone)]
pub struct ControlLaw {
    kind: ControllerKind,
    model: PlantParams,
    options: Options,
    h: f64,
    compensation: Compensation,
    integrates: bool,
    laws: LawSet,
    state: LawState,
    /// Last force-law pitch, keyed by the exact bits of F_d (constant after the ramp).
    force_pitch: ForcePitchCache,
}

/// `(θ_d, sin θ_d)` of the force law for the last F_d seen. A memo of a pure function of F_d
/// and the fixed controller model: it only skips repeated work and can never change a result,
/// so it is not part of [`LawState`].
#[derive(Debug, Clone, Copy, Default)]
struct ForcePitchCache(Option<(u64, f64, f64)>);

impl ForcePitchCache {
    /// `(θ_d, sin θ_d)` with θ_d = atan(F_d / (m g)), eq. (5).
    #[inline]
    fn get(&mut self, force: f64, m: f64, g: f64) -> (f64, f64) {
        let bits = force.to_bits();
        match self.0 {
            Some((b, theta, sin)) if b == bits => (theta, sin),
            _ => {
                let theta = force_pitch(force, m, g);
                let sin = maths::sin(theta);
                self.0 = Some((bits, theta, sin));
                (theta, sin)
            }
        }
    }
}

impl ControlLaw {
    /// Law `kind` with the gains, options, controller model (`[plant]`) and sample period of
    /// `scenario`.
    pub fn new(kind: ControllerKind, scenario: &Scenario) -> Self {
        Self {
            kind,
            model: scenario.plant,
            options: scenario.options,
            h: scenario.simulation.h,
            compensation: kind.compensation(),
            integrates: kind.integrates(),
            laws: LawSet::from_scenario(scenario),
            state: LawState::default(),
            force_pitch: ForcePitchCache::default(),
        }
    }

    /// Which law this is.
    pub fn kind(&self) -> ControllerKind {
        self.kind
    }

    /// Snapshot of the internal state.
    pub fn snapshot(&self) -> LawState {
        self.state
    }

    /// Restore a snapshot.
    pub fn restore(&mut self, s: &LawState) {
        self.state = *s;
    }

    #[inline]
    fn position_bracket(&self, i: usize, e: f64, de: f64) -> (f64, f64) {
        self.laws.position(self.kind, e, de, self.state.integral[i])
    }

    #[inline]
    fn attitude_bracket(&self, j: usize, e: f64, de: f64) -> (f64, f64) {
        self.laws
            .attitude(self.kind, e, de, self.state.integral[3 + j])
    }

    /// The force the force law turns into a pitch: F_d (the paper), or F_d corrected by the
    /// measured force (`force_feedback = "measured"`); advances the correction's integral.
    #[inline(always)]
    fn force_command(&mut self, meas: &Measurement, r: &ReferenceSample) -> f64 {
        if self.options.force_feedback == ForceFeedback::Estimate {
            return r.force;
        }
        if !r.force_mode {
            self.state.force_integral = 0.0;
            return r.force;
        }
        let (kp, ki) = (self.options.force_kp, self.options.force_ki);
        let e = r.force - meas.force;
        let cmd = r.force + kp * e + ki * self.state.force_integral;
        // Integrate only in contact with a force to regulate, and keep the integral's share
        // within ±50 % of F_d (anti-windup: bounces and the approach gap do not wind it up).
        if r.force > 0.0 && meas.force > 0.1 * r.force && ki > 0.0 {
            let bound = 0.5 * r.force / ki;
            self.state.force_integral =
                (self.state.force_integral + self.h * e).clamp(-bound, bound);
        }
        cmd
    }

    /// The command for measurement `meas`, estimates `est` and references `r`.
    #[inline]
    pub fn compute(
        &mut self,
        meas: &Measurement,
        est: &Estimates,
        r: &ReferenceSample,
    ) -> (Command, LawDiagnostics) {
        let [phi, theta, _] = meas.state.angles();
        self.compute_tilted(meas, est, r, [maths::cos(phi), maths::cos(theta)])
    }

    /// [`ControlLaw::compute`] with the sines and cosines of the measured angles already
    /// computed (`trig` must be `AttitudeTrig::of(meas.state.angles())`); same result, bit for
    /// bit.
    #[inline(always)]
    pub fn compute_with_trig(
        &mut self,
        meas: &Measurement,
        est: &Estimates,
        r: &ReferenceSample,
        trig: &AttitudeTrig,
    ) -> (Command, LawDiagnostics) {
        self.compute_tilted(meas, est, r, [trig.cos[0], trig.cos[1]])
    }

    /// The law, given `[cos φ, cos θ]` of the measured angles.
    #[inline(always)]
    fn compute_tilted(
        &mut self,
        meas: &Measurement,
        est: &Estimates,
        r: &ReferenceSample,
        cos_phi_theta: [f64; 2],
    ) -> (Command, LawDiagnostics) {
        let m = self.model;
        let st = &meas.state;
        let pos = st.position();
        let vel = st.velocity();
        let ang = st.angles();
        let rates = st.rates();
        let (d_m, l_hat) = match self.compensation {
            Compensation::Estimates => (est.d_m, est.l),
            Compensation::Gyroscopic => ([0.0; 3], m.gyroscopic(rates)),
            Compensation::Nothing => ([0.0; 3], [0.0; 3]),
        };

        // Position loop.
        let e_pos = [pos[0] - r.pos[0], pos[1] - r.pos[1], pos[2] - r.pos[2]];
        let mut s = [0.0; 6];
        let mut virt = [0.0; 3];
        let drag = m.kt / m.m;
        for i in 0..3 {
            if i == 0 && r.force_mode {
                continue;
            }
            let (v, si) = self.position_bracket(i, e_pos[i], vel[i]);
            s[i] = si;
            let gravity = if i == 2 { m.g } else { 0.0 };
            virt[i] = drag * vel[i] + gravity - (d_m[i] + v);
        }
        let tilt = cos_phi_theta[0] * cos_phi_theta[1];
        let tilt = if tilt < TILT_GUARD {
            self.state.tilt_guard_hits += 1;
            TILT_GUARD
        } else {
            tilt
        };
        let u1 = m.m * virt[2] / tilt;
        let force_cmd = self.force_command(meas, r);
        let force_pitch = r
            .force_mode
            .then(|| self.force_pitch.get(force_cmd, m.m, m.g));
        let force_theta = force_pitch.map(|(theta, _)| theta);
        let (phi_d, theta_d) =
            desired_angles(self.options.angle_inversion, m.m, u1, virt, force_theta);
        if let Some((_, sin_theta_d)) = force_pitch {
            // In force mode θ_d is the force law's pitch, so this is sin θ_d.
            virt[0] = u1 * maths::cos(phi_d) * sin_theta_d / m.m;
        }
        let desired = [phi_d, theta_d, r.psi];

        // Desired-angle rates.
        let omega_d = match self.options.desired_rate {
            DesiredRate::Zero => [0.0; 3],
            DesiredRate::Filtered => {
                let prev = if self.state.started {
                    self.state.prev_desired
                } else {
                    desired
                };
                let tau = self.options.rate_filter_tau;
                let mut w = [0.0; 3];
                for j in 0..3 {
                    w[j] = (tau * self.state.desired_rate[j] + (desired[j] - prev[j]))
                        / (tau + self.h);
                }
                self.state.desired_rate = w;
                if r.force_mode {
                    w[1] = force_pitch_rate(r.force, r.force_rate, m.m, m.g);
                }
                w
            }
        };

        // Attitude loop, eq. (25).
        let inertia = [m.ix, m.iy, m.iz];
        let mut torques = [0.0; 3];
        let mut e_att = [0.0; 3];
        for j in 0..3 {
            e_att[j] = ang[j] - desired[j];
            let (v, sj) = self.attitude_bracket(j, e_att[j], rates[j] - omega_d[j]);
            s[3 + j] = sj;
            let lever = if j == 2 && self.options.u4_scaling == U4Scaling::Printed {
                1.0
            } else {
                m.l
            };
            torques[j] = -(l_hat[j] + v) * inertia[j] / lever;
        }

        // Integrators advance after use.
        if self.integrates {
            for i in 0..3 {
                if !(i == 0 && r.force_mode) {
                    self.state.integral[i] += self.h * e_pos[i];
                }
                self.state.integral[3 + i] += self.h * e_att[i];
            }
        }
        self.state.prev_desired = desired;
        self.state.started = true;

        (
            Command {
                u: [u1, torques[0], torques[1], torques[2]],
                virt,
            },
            LawDiagnostics { phi_d, theta_d, s },
        )
    }
}
