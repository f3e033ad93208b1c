//! The plant as a stateful object: state, disturbances, the optional contact surface
//! ([`crate::contact`]), the optional rotors ([`crate::actuator`]) and the integrator together.

use crate::actuator::{ActuatorConfig, Actuators, Thrusts};
use crate::contact::{ContactForce, ContactParams, Surface};
use crate::disturbance::{Disturbance, DisturbanceProfile, DisturbanceSample};
use crate::dynamics::{derivative, Input};
use crate::integrator::rk4_substeps;
use crate::params::PlantParams;
use crate::state::State;

/// The simulated aerial manipulator.
#[derive(Debug, Clone)]
pub struct Plant {
    params: PlantParams,
    disturbance: DisturbanceProfile,
    state: State,
    substeps: u32,
    /// The four rotors between command and body (None: the command acts directly, as in the
    /// paper). Their lag states are the plant's states beyond the 12 of [`State`].
    actuators: Option<Actuators>,
    /// Last disturbance evaluation, keyed by the exact time bits. RK4 evaluates the midpoint
    /// twice and the end point again at the next step's start; the cache only skips repeated
    /// work and can never change a result.
    cache: (u64, DisturbanceSample),
    /// The contact surface, if enabled.
    surface: Option<Surface>,
}

impl Plant {
    /// A plant at `initial` with RK4 over `substeps` substeps per advance (at least 1).
    pub fn new(
        params: PlantParams,
        disturbance: &Disturbance,
        initial: State,
        substeps: u32,
    ) -> Self {
        let profile = disturbance.profile();
        let cache = (f64::NAN.to_bits(), [f64::NAN; 6]);
        Self {
            params,
            disturbance: profile,
            state: initial,
            substeps: substeps.max(1),
            actuators: None,
            cache,
            surface: None,
        }
    }

    /// The same plant with the contact surface `contact` (none if it is disabled).
    pub fn with_contact(mut self, contact: &ContactParams) -> Self {
        self.surface = Surface::new(contact);
        self
    }

    /// The contact surface, if there is one.
    pub fn surface(&self) -> Option<&Surface> {
        self.surface.as_ref()
    }

    /// The contact force at the current state (`None` without a surface or without contact).
    pub fn contact(&self) -> Option<ContactForce> {
        self.surface.as_ref().and_then(|s| s.force(&self.state.0))
    }

    /// The same plant with the rotors of `config` (nothing changes if it is not enabled). The
    /// rotors start at the hover thrust `m g / 4` each (clamped to the limits).
    pub fn with_actuators(mut self, config: ActuatorConfig) -> Self {
        self.actuators = config.enabled.then(|| {
            let hover = self.params.m * self.params.g / 4.0;
            Actuators::new(config, self.params.l, hover)
        });
        self
    }

    /// The rotors, if modelled.
    pub fn actuators(&self) -> Option<&Actuators> {
        self.actuators.as_ref()
    }

    /// The rotor lag states (thrusts, N), if rotors are modelled.
    pub fn rotor_thrusts(&self) -> Option<Thrusts> {
        self.actuators.as_ref().map(Actuators::thrusts)
    }

    /// Replace the rotor lag states (used to restore a saved state; ignored without rotors).
    pub fn set_rotor_thrusts(&mut self, t: Thrusts) {
        if let Some(a) = self.actuators.as_mut() {
            a.set_thrusts(t);
        }
    }

    /// The physical parameters.
    pub fn params(&self) -> &PlantParams {
        &self.params
    }

    /// The current state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Replace the state (used to restore a saved state).
    pub fn set_state(&mut self, s: State) {
        self.state = s;
    }

    /// The disturbance values `[Dx/m, Dy/m, Dz/m, Dφ, Dθ, Dψ]` at `t`.
    pub fn disturbance_at(&mut self, t: f64) -> DisturbanceSample {
        disturbance_cached(&self.disturbance, &mut self.cache, t)
    }

    /// The true lumped attitude disturbance (gyroscopic coupling + external) at `t` for the
    /// current state: what the attitude ESO estimates.
    pub fn lumped_attitude(&mut self, t: f64) -> [f64; 3] {
        let d = self.disturbance_at(t);
        let g = self.params.gyroscopic(self.state.rates());
        [g[0] + d[3], g[1] + d[4], g[2] + d[5]]
    }

    /// Integrate from `t` over `h` with the command `u` held (through the rotors, if modelled:
    /// the body then sees the mixed, limited and lagged thrusts).
    #[inline(always)]
    pub fn advance(&mut self, t: f64, h: f64, u: &Input) {
        let applied;
        let u = match self.actuators.as_mut() {
            Some(a) => {
                applied = a.apply(u, h);
                &applied
            }
            None => u,
        };
        let par = self.params;
        let profile = &self.disturbance;
        let cache = &mut self.cache;
        match &self.surface {
            None => {
                let mut f = |tt: f64, x: &[f64; 12]| {
                    let d = disturbance_cached(profile, cache, tt);
                    derivative(&par, x, u, &d)
                };
                self.state = State(rk4_substeps(&mut f, t, &self.state.0, h, self.substeps));
            }
            Some(surface) => {
                // The contact is evaluated at every RK4 stage, inside the derivative.
                let mut f = |tt: f64, x: &[f64; 12]| {
                    let d = disturbance_cached(profile, cache, tt);
                    let mut dx = derivative(&par, x, u, &d);
                    surface.apply(&par, x, &mut dx);
                    dx
                };
                self.state = State(rk4_substeps(&mut f, t, &self.state.0, h, self.substeps));
            }
        }
    }
}

#[inline]
fn disturbance_cached(
    profile: &DisturbanceProfile,
    cache: &mut (u64, DisturbanceSample),
    t: f64,
) -> DisturbanceSample {
    let bits = t.to_bits();
    if cache.0 != bits {
        *cache = (bits, profile.eval(t));
    }
    cache.1
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::maths;

    #[test]
    fn free_fall_with_drag_matches_the_analytic_solution() {
        // U1 = 0, no disturbance: vz' = -g - (kt/m) vz, vz(0) = 0
        // => vz(t) = -(g m / kt) (1 - exp(-kt t / m)).
        let par = PlantParams::default();
        let mut plant = Plant::new(par, &Disturbance::none(), State::default(), 1);
        let h = 0.001;
        for k in 0..1000 {
            plant.advance(k as f64 * h, h, &[0.0; 4]);
        }
        let c = par.kt / par.m;
        let exact = -(par.g / c) * (1.0 - maths::exp(-c));
        assert!((plant.state().0[crate::state::VZ] - exact).abs() < 1e-12);
    }

    #[test]
    fn cached_and_fresh_disturbance_are_identical() {
        let mut plant = Plant::new(
            PlantParams::default(),
            &Disturbance::default(),
            State::default(),
            1,
        );
        let a = plant.disturbance_at(12.5);
        let b = Disturbance::default().profile().eval(12.5);
        assert_eq!(a, b);
        assert_eq!(plant.disturbance_at(12.5), b);
    }

    /// Open-loop static push: the vehicle pitched by θ with U1 = m g / cos θ (no moment, no
    /// wind) leans on the wall until the normal force balances the horizontal thrust
    /// m g tan θ; the penetration is then what the contact law predicts for that force.
    fn static_push(model: crate::contact::ContactModel, k: f64, c: f64) -> (f64, f64, f64) {
        let par = PlantParams::default();
        let force = 3.0;
        let theta = maths::atan(force / (par.m * par.g));
        let contact = ContactParams {
            enabled: true,
            model,
            stiffness: k,
            damping: c,
            moment: false,
            ..ContactParams::default()
        };
        let mut x0 = State::default();
        x0.0[crate::state::THETA] = theta;
        x0.0[crate::state::X] = -contact.arm_length * maths::cos(theta);
        let mut plant = Plant::new(par, &Disturbance::none(), x0, 1).with_contact(&contact);
        let u = [par.m * par.g / maths::cos(theta), 0.0, 0.0, 0.0];
        for k in 0..5000 {
            plant.advance(k as f64 * 0.001, 0.001, &u);
        }
        let f = plant.contact().expect("in contact");
        (f.normal, f.penetration, par.m * par.g * maths::tan(theta))
    }

    #[test]
    fn static_push_settles_to_the_force_and_penetration_the_contact_law_predicts() {
        use crate::contact::ContactModel;
        let (fn_, delta, want) = static_push(ContactModel::KelvinVoigt, 2000.0, 60.0);
        assert!((want - 3.0).abs() < 1e-12);
        assert!((fn_ - want).abs() < 1e-9, "{fn_}");
        assert!((delta - want / 2000.0).abs() < 1e-12, "{delta}");
        let (fn_, delta, want) = static_push(ContactModel::HuntCrossley, 1e5, 50.0);
        assert!((fn_ - want).abs() < 1e-9, "{fn_}");
        assert!(
            (delta - maths::powf(want / 1e5, 1.0 / 1.5)).abs() < 1e-12,
            "{delta}"
        );
    }

    #[test]
    fn a_disabled_or_untouched_surface_changes_no_bit() {
        let mut far = ContactParams {
            enabled: true,
            ..ContactParams::default()
        };
        far.point = [100.0, 0.0, 0.0];
        let run = |contact: Option<&ContactParams>| {
            let mut p = Plant::new(
                PlantParams::default(),
                &Disturbance::default(),
                State::default(),
                1,
            );
            if let Some(c) = contact {
                p = p.with_contact(c);
            }
            for k in 0..2000 {
                p.advance(k as f64 * 0.001, 0.001, &[20.0, 0.01, -0.02, 0.003]);
            }
            *p.state()
        };
        let base = run(None);
        assert_eq!(run(Some(&ContactParams::default())), base);
        assert_eq!(run(Some(&far)), base);
    }
}
