//! The one discrete loop of MODEL.md §7, shared by every runtime.
//!
//! At each sample t_k = k·h: (1) the plant's state is measured; (2) the observer advances its
//! estimates to t_k; (3) the control law computes the command; (4) the plant integrates over
//! [t_k, t_k + h] with the command held. The pieces are exposed separately
//! ([`ControllerStack`] for steps 2–3, [`PlantStack`] for 1 and 4, [`assemble_sample`] for the
//! log) so that an FMU or a separate process calls exactly the same code in the same order.
//!
//! Performance (`cargo bench --bench closed_loop`): the pieces on the per-sample path are
//! `#[inline(always)]`, so every crate that runs the loop (CLI, benches, FMUs, IPC nodes) gets it
//! compiled as one function; left to the inliner, whether they were merged depended on the
//! calling crate's codegen units and cost up to 6 % per sample. Inlining never changes a result.

use crate::law::{ControlLaw, ControllerKind, LawState};
use crate::observer::{Observer, ObserverState};
use crate::reference::ReferenceConfig;
use crate::sample::Sample;
use crate::scenario::Scenario;
use crate::signals::{Command, Estimates, LawDiagnostics, Measurement, ReferenceSample};
use crate::trig::AttitudeTrig;
use amsim_plant::dynamics::thrust_x;
use amsim_plant::maths;
use amsim_plant::{Plant, SensorNoise, State};

/// The observers built from a scenario. Here, above both, so that the observer module does not
/// depend on the scenario (which validates the observer gains with it).
impl Observer {
    /// The observers of `scenario`: its `[observer]` gains and ESO input option, its `[plant]`
    /// as model, its sample period.
    pub fn from_scenario(scenario: &Scenario) -> Self {
        Self::new(
            &scenario.observer,
            scenario.options.eso_input,
            scenario.plant,
            scenario.simulation.h,
        )
    }
}

/// A run whose state became non-finite.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("diverged at t = {t} s: {channel} became non-finite (sample {k})")]
pub struct Divergence {
    /// Time of the sample at which the non-finite value was seen, s.
    pub t: f64,
    /// Sample index.
    pub k: u64,
    /// Which channel (state component or command) was non-finite first.
    pub channel: &'static str,
}

/// Observer and control law: what runs on the flight computer (steps 2–3).
///
/// Its `sample*`/`control` methods are the one place where references, estimates and the law
/// are composed into a [`ControllerOutput`]; every runtime calls them.
#[derive(Debug, Clone)]
pub struct ControllerStack {
    observer: Observer,
    law: ControlLaw,
    reference: ReferenceConfig,
}

/// Everything the controller side produced at one sample.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct ControllerOutput {
    /// References used.
    pub reference: ReferenceSample,
    /// Observer estimates at t_k.
    pub estimates: Estimates,
    /// The command to hold over [t_k, t_k + h].
    pub command: Command,
    /// Law diagnostics.
    pub diagnostics: LawDiagnostics,
}

impl ControllerStack {
    /// The controller side of `scenario` with law `kind`.
    pub fn from_scenario(scenario: &Scenario, kind: ControllerKind) -> Self {
        Self {
            observer: Observer::from_scenario(scenario),
            law: ControlLaw::new(kind, scenario),
            reference: scenario.reference.clone(),
        }
    }

    /// The observers.
    pub fn observer(&self) -> &Observer {
        &self.observer
    }

    /// The control law.
    pub fn law(&self) -> &ControlLaw {
        &self.law
    }

    /// Steps 2–3 for measurement `meas`, given the command `applied` held over the previous
    /// interval (ignored at the first sample), with the scenario's references.
    #[inline(always)]
    pub fn sample(&mut self, meas: &Measurement, applied: &Command) -> ControllerOutput {
        self.observe_and_control(meas, applied, None)
    }

    /// [`Self::sample`] with references given from outside instead of the scenario's.
    #[inline(always)]
    pub fn sample_with_reference(
        &mut self,
        meas: &Measurement,
        applied: &Command,
        reference: ReferenceSample,
    ) -> ControllerOutput {
        self.observe_and_control(meas, applied, Some(reference))
    }

    /// Step 3 alone, for a controller whose estimates come from elsewhere (an observer in
    /// another process): the law on `meas` and `estimates` with the scenario's references.
    /// This stack's own observer is not advanced.
    #[inline(always)]
    pub fn control(&mut self, meas: &Measurement, estimates: Estimates) -> ControllerOutput {
        self.compose(meas, estimates, None, None)
    }

    #[inline(always)]
    fn observe_and_control(
        &mut self,
        meas: &Measurement,
        applied: &Command,
        reference: Option<ReferenceSample>,
    ) -> ControllerOutput {
        // Both pieces need the measured attitude's sines and cosines: compute them once.
        let trig = AttitudeTrig::of(meas.state.angles());
        let estimates = self.observer.update_with_trig(meas, applied, &trig);
        self.compose(meas, estimates, reference, Some(&trig))
    }

    /// References (the scenario's unless given) → law → output: the only composition.
    #[inline(always)]
    fn compose(
        &mut self,
        meas: &Measurement,
        estimates: Estimates,
        reference: Option<ReferenceSample>,
        trig: Option<&AttitudeTrig>,
    ) -> ControllerOutput {
        let reference = reference.unwrap_or_else(|| self.reference.at(meas.t));
        let (command, diagnostics) = match trig {
            Some(trig) => self
                .law
                .compute_with_trig(meas, &estimates, &reference, trig),
            None => self.law.compute(meas, &estimates, &reference),
        };
        ControllerOutput {
            reference,
            estimates,
            command,
            diagnostics,
        }
    }

    /// Snapshot of the controller's internal state.
    pub fn snapshot(&self) -> (ObserverState, LawState) {
        (self.observer.snapshot(), self.law.snapshot())
    }

    /// Restore a snapshot.
    pub fn restore(&mut self, s: &(ObserverState, LawState)) {
        self.observer.restore(&s.0);
        self.law.restore(&s.1);
    }
}

/// The plant side (steps 1 and 4) with the truth it logs.
///
/// The plant is the *true* one: `[plant]` with `[mismatch]` applied, the disturbance scaled by
/// `mismatch.disturbance`, and the rotors of `[actuators]`; the controller side keeps the
/// nominal `[plant]` as its model. The sensors of `[sensors]` sit here too: [`Self::measure`]
/// is what the flight computer sees, [`Self::truth`] what really happened (and what is logged).
///
/// With a contact surface it also holds the board sensor's last reading (zero-order hold
/// between sensor samples, MODEL.md §11.3): a new reading is taken at every loop sample that
/// starts a sensor period, in [`PlantStack::truth`] and again (identically) in
/// [`PlantStack::advance`], so the hold is current whether or not the truth is read.
#[derive(Debug, Clone)]
pub struct PlantStack {
    /// The plant.
    plant: Plant,
    /// Sample period h, s.
    h: f64,
    /// The sensor's held reading, N.
    sensor_hold: f64,
    /// Sensor noise added by [`Self::measure`].
    sensors: SensorNoise,
}

/// The truth at one sample: the true state and disturbances (what the observers try to
/// estimate). The log's state columns are this state, not the (noisy) measurement.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Truth {
    /// The true state.
    pub state: State,
    /// D/m of x, y, z, m/s².
    pub d_m: [f64; 3],
    /// Lumped attitude disturbance of φ, θ, ψ, rad/s².
    pub l: [f64; 3],
    /// True normal contact force at the tool tip, N (0 without a surface or contact).
    pub contact: f64,
    /// The board sensor's reading (held, with noise), N (0 without a surface).
    pub measured: f64,
}

impl PlantStack {
    /// The plant of `scenario` at its initial state.
    pub fn from_scenario(scenario: &Scenario) -> Self {
        Self {
            plant: Plant::new(
                scenario.true_plant(),
                &scenario.true_disturbance(),
                scenario.initial.state(),
                scenario.simulation.substeps,
            )
            .with_contact(&scenario.contact)
            .with_actuators(scenario.actuators),
            h: scenario.simulation.h,
            sensor_hold: 0.0,
            sensors: scenario.sensors,
        }
    }

    /// The true plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The true plant, mutably (to restore a saved state).
    pub fn plant_mut(&mut self) -> &mut Plant {
        &mut self.plant
    }

    /// Sample period h, s.
    pub fn h(&self) -> f64 {
        self.h
    }

    /// The sensor's held reading (part of the plant side's state, for save/restore), N.
    pub fn sensor_hold(&self) -> f64 {
        self.sensor_hold
    }

    /// Restore the sensor's held reading.
    pub fn set_sensor_hold(&mut self, v: f64) {
        self.sensor_hold = v;
    }

    /// The true normal force and the sensor reading at sample `k` (a new reading if `k`
    /// starts a sensor period, else the held one).
    #[inline]
    fn contact_reading(&self, k: u64) -> Option<(f64, f64)> {
        let surface = self.plant.surface()?;
        let force = surface.normal_force(&self.plant.state().0);
        let sensor = &surface.params().sensor;
        let measured = if sensor.is_tick(k, self.h) {
            sensor.read(force, sensor.sample_index(k, self.h))
        } else {
            self.sensor_hold
        };
        Some((force, measured))
    }

    /// Sample time of index `k`: t_k = k·h (never accumulated, so every runtime agrees).
    #[inline]
    pub fn time(&self, k: u64) -> f64 {
        k as f64 * self.h
    }

    /// Step 1: the measurement at sample `k`: the true state plus the sensor noise of
    /// `(seed, channel, k)` (the true state bit for bit when the sensors are noise-free).
    #[inline]
    pub fn measure(&self, k: u64) -> Measurement {
        let state = if self.sensors.is_off() {
            *self.plant.state()
        } else {
            self.sensors.measure(self.plant.state(), k)
        };
        Measurement {
            t: self.time(k),
            state,
            force: self
                .contact_reading(k)
                .map_or(0.0, |(_, measured)| measured),
        }
    }

    /// The true disturbances at sample `k` (for the log).
    #[inline]
    pub fn truth(&mut self, k: u64) -> Truth {
        let t = self.time(k);
        let d = self.plant.disturbance_at(t);
        let (contact, measured) = self.contact_reading(k).unwrap_or((0.0, 0.0));
        Truth {
            state: *self.plant.state(),
            d_m: [d[0], d[1], d[2]],
            l: self.plant.lumped_attitude(t),
            contact,
            measured,
        }
    }

    /// The measurement between samples, at t = t_k + `offset` (0 ≤ offset < h; an FMU master's
    /// communication point off the grid): the state now with the sensor noise of sample `k`,
    /// and the force sensor's reading held since its last sample. `offset == 0` is
    /// [`Self::measure`].
    pub fn measure_between(&self, k: u64, offset: f64) -> Measurement {
        if offset == 0.0 {
            return self.measure(k);
        }
        let state = if self.sensors.is_off() {
            *self.plant.state()
        } else {
            self.sensors.measure(self.plant.state(), k)
        };
        Measurement {
            t: self.time(k) + offset,
            state,
            force: self.plant.surface().map_or(0.0, |_| self.sensor_hold),
        }
    }

    /// The true disturbances at t = t_k + `offset` (0 ≤ offset < h), with the force sensor's
    /// held reading. `offset == 0` is [`Self::truth`].
    pub fn truth_between(&mut self, k: u64, offset: f64) -> Truth {
        if offset == 0.0 {
            return self.truth(k);
        }
        let t = self.time(k) + offset;
        let d = self.plant.disturbance_at(t);
        let contact = self
            .plant
            .surface()
            .map_or(0.0, |s| s.normal_force(&self.plant.state().0));
        let measured = self.plant.surface().map_or(0.0, |_| self.sensor_hold);
        Truth {
            state: *self.plant.state(),
            d_m: [d[0], d[1], d[2]],
            l: self.plant.lumped_attitude(t),
            contact,
            measured,
        }
    }

    /// Integrate a part of sample period `k`: from t_k + `offset` over `dt` (with
    /// offset + dt ≤ h) with `cmd` held, as [`Plant::advance`] does a period (its
    /// `simulation.substeps` RK4 substeps, dividing `dt` equally). A part that starts the
    /// period (`offset == 0`) takes the force sensor's reading of sample `k`, as
    /// [`Self::advance`] does; `offset == 0, dt == h` is exactly [`Self::advance`]. For an FMU
    /// master whose communication points are not on the grid.
    pub fn advance_part(
        &mut self,
        k: u64,
        offset: f64,
        dt: f64,
        cmd: &Command,
    ) -> Result<(), Divergence> {
        if offset == 0.0 && dt == self.h {
            return self.advance(k, cmd);
        }
        self.check_command(k, cmd)?;
        if offset == 0.0 {
            if let Some((_, measured)) = self.contact_reading(k) {
                self.sensor_hold = measured;
            }
        }
        self.plant.advance(self.time(k) + offset, dt, &cmd.u);
        match self.plant.state().first_non_finite() {
            Some(channel) => Err(Divergence {
                t: self.time(k) + offset + dt,
                k,
                channel,
            }),
            None => Ok(()),
        }
    }

    /// Fails if the command computed at sample `k` is not finite (naming the first bad input).
    #[inline(always)]
    pub fn check_command(&self, k: u64, cmd: &Command) -> Result<(), Divergence> {
        const INPUTS: [&str; 4] = ["U1", "U2", "U3", "U4"];
        match cmd.u.iter().position(|v| !v.is_finite()) {
            Some(i) => Err(Divergence {
                t: self.time(k),
                k,
                channel: INPUTS[i],
            }),
            None => Ok(()),
        }
    }

    /// Step 4: integrate over [t_k, t_k + h] with `cmd` held. Fails if the command or the new
    /// state is not finite.
    #[inline(always)]
    pub fn advance(&mut self, k: u64, cmd: &Command) -> Result<(), Divergence> {
        self.check_command(k, cmd)?;
        if let Some((_, measured)) = self.contact_reading(k) {
            self.sensor_hold = measured;
        }
        let t = self.time(k);
        self.plant.advance(t, self.h, &cmd.u);
        match self.plant.state().first_non_finite() {
            Some(channel) => Err(Divergence {
                t: self.time(k + 1),
                k: k + 1,
                channel,
            }),
            None => Ok(()),
        }
    }
}

/// The logged row of one sample: time from `meas`, the *true* state from `truth` (with noisy
/// sensors the measurement differs), and the controller's output. `params` are the true
/// plant's (F = m g tan θ with the true mass).
#[inline]
pub fn assemble_sample(
    params: &amsim_plant::PlantParams,
    meas: &Measurement,
    truth: &Truth,
    out: &ControllerOutput,
) -> Sample {
    let s: &State = &truth.state;
    let x = &s.0;
    let c = &out.command;
    let d = &out.diagnostics;
    Sample {
        t: meas.t,
        x: x[0],
        y: x[1],
        z: x[2],
        phi: x[3],
        theta: x[4],
        psi: x[5],
        vx: x[6],
        vy: x[7],
        vz: x[8],
        p: x[9],
        q: x[10],
        r: x[11],
        U1: c.u[0],
        U2: c.u[1],
        U3: c.u[2],
        U4: c.u[3],
        ux_cmd: c.virt[0],
        uy_cmd: c.virt[1],
        uz_cmd: c.virt[2],
        phi_d: d.phi_d,
        theta_d: d.theta_d,
        F: params.m * params.g * maths::tan(x[4]),
        F_d: out.reference.force,
        Fx_thrust: thrust_x(c.u[0], s.angles()),
        Dx_m: truth.d_m[0],
        Dy_m: truth.d_m[1],
        Dz_m: truth.d_m[2],
        Dhat_x_m: out.estimates.d_m[0],
        Dhat_y_m: out.estimates.d_m[1],
        Dhat_z_m: out.estimates.d_m[2],
        L_phi: truth.l[0],
        L_theta: truth.l[1],
        L_psi: truth.l[2],
        Lhat_phi: out.estimates.l[0],
        Lhat_theta: out.estimates.l[1],
        Lhat_psi: out.estimates.l[2],
        s_x: d.s[0],
        s_y: d.s[1],
        s_z: d.s[2],
        s_phi: d.s[3],
        s_theta: d.s[4],
        s_psi: d.s[5],
        F_meas: truth.measured,
        F_contact: truth.contact,
    }
}

/// The in-process closed loop: plant and controller in one object.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    /// Plant side.
    pub plant: PlantStack,
    /// Controller side.
    pub controller: ControllerStack,
    applied: Command,
    k: u64,
    intervals: u64,
}

/// Rows [`ClosedLoop::run`] reserves up front at most (2²⁰, about 0.4 GB).
const RESERVED_ROWS: u64 = 1 << 20;

impl ClosedLoop {
    /// The loop of `scenario` with law `kind`, at sample 0.
    pub fn new(scenario: &Scenario, kind: ControllerKind) -> Self {
        Self {
            plant: PlantStack::from_scenario(scenario),
            controller: ControllerStack::from_scenario(scenario, kind),
            applied: Command::default(),
            k: 0,
            intervals: scenario.intervals(),
        }
    }

    /// Rows a complete run logs (N + 1: t_0 … t_N).
    pub fn rows(&self) -> u64 {
        self.intervals + 1
    }

    /// Index of the next sample.
    pub fn k(&self) -> u64 {
        self.k
    }

    /// One sample without logging: measure, observe, control, integrate. Returns `Ok(false)`
    /// once every sample has been computed.
    #[inline]
    pub fn step(&mut self) -> Result<bool, Divergence> {
        if self.k > self.intervals {
            return Ok(false);
        }
        let k = self.k;
        let meas = self.plant.measure(k);
        let out = self.controller.sample(&meas, &self.applied);
        self.finish(k, &out)?;
        Ok(true)
    }

    /// One sample, returning its log row with the outcome of integrating past it (`None` once
    /// the run is complete). A diverging sample still yields its row.
    #[inline]
    pub fn step_logged(&mut self) -> Option<(Sample, Result<(), Divergence>)> {
        if self.k > self.intervals {
            return None;
        }
        let k = self.k;
        let meas = self.plant.measure(k);
        let truth = self.plant.truth(k);
        let out = self.controller.sample(&meas, &self.applied);
        let row = assemble_sample(self.plant.plant().params(), &meas, &truth, &out);
        Some((row, self.finish(k, &out)))
    }

    #[inline]
    fn finish(&mut self, k: u64, out: &ControllerOutput) -> Result<(), Divergence> {
        if k < self.intervals {
            self.plant.advance(k, &out.command)?;
        } else {
            self.plant.check_command(k, &out.command)?;
        }
        self.applied = out.command;
        self.k = k + 1;
        Ok(())
    }

    /// Run to the end, collecting every row. On divergence, returns the rows so far with the
    /// error.
    pub fn run(&mut self) -> RunLog {
        // Reserve a bounded block (a hand-built scenario is not validated); more rows grow the
        // vector as they come: keeping them all is this function's caller's choice.
        let rows_left = (self.rows() - self.k).min(RESERVED_ROWS);
        let mut rows = Vec::with_capacity(rows_left as usize);
        let mut divergence = None;
        while let Some((row, outcome)) = self.step_logged() {
            rows.push(row);
            if let Err(e) = outcome {
                divergence = Some(e);
                break;
            }
        }
        RunLog {
            rows,
            divergence,
            tilt_guard_hits: self.controller.law.snapshot().tilt_guard_hits,
        }
    }
}

/// The outcome of a run.
#[derive(Debug, Clone)]
pub struct RunLog {
    /// Logged rows, one per sample.
    pub rows: Vec<Sample>,
    /// Set if the run stopped early.
    pub divergence: Option<Divergence>,
    /// How many samples hit the `cφ cθ` guard.
    pub tilt_guard_hits: u64,
}

/// Run `scenario` with `kind` to the end (or to divergence).
pub fn simulate(scenario: &Scenario, kind: ControllerKind) -> RunLog {
    ClosedLoop::new(scenario, kind).run()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn logged_and_unlogged_steps_follow_the_same_trajectory() {
        let mut sc = Scenario::paper();
        sc.simulation.duration = 1.0;
        let mut a = ClosedLoop::new(&sc, ControllerKind::PAPER);
        let mut b = a.clone();
        while a.step().unwrap() {}
        while let Some((_, r)) = b.step_logged() {
            r.unwrap();
        }
        assert_eq!(a.plant.plant().state(), b.plant.plant().state());
        assert_eq!(a.k(), 1001);
    }

    #[test]
    fn a_flipping_run_reports_divergence_with_time_and_channel() {
        let mut sc = Scenario::paper();
        sc.simulation.duration = 5.0;
        sc.plant.ix = 1e-300; // absurd inertia: the attitude blows up at once
        let log = simulate(&sc, ControllerKind::PAPER);
        let d = log.divergence.expect("diverges");
        assert!(d.t <= 5.0);
        assert!(!log.rows.is_empty());
        assert!(d.to_string().contains("non-finite"), "{d}");
    }
}
