//! Cost of one closed-loop sample of the paper scenario (MODEL.md §7).
//!
//! Run with `cargo bench --bench closed_loop`. Every iteration is one complete 50 s run of the
//! paper scenario at h = 1 ms (50 001 samples: the approach stage with constant wind, the
//! cosine and sine branches of eq. (29), force mode), started from a fresh clone prepared outside
//! the timed part, so the loop never runs past the last sample and every sample of the run is
//! weighted equally. divan reports the time of one run; the `item/s` line is samples per second,
//! and ns per sample is the run time divided by [`SAMPLES`] (≈ run time in ms × 20).
//!
//! - `step`: [`ClosedLoop::step`] — measure, observer, law, plant RK4; no logging — for each
//!   of the five controllers.
//! - `step_logged`: [`ClosedLoop::step_logged`] for CNGFTSM (adds the true disturbances and the
//!   45-column log row).
//! - `pieces`: the CNGFTSM loop taken apart, each piece replaying the inputs recorded from a real
//!   run (so it sees exactly the values it sees inside the loop): `plant_advance`
//!   ([`PlantStack::advance`]: RK4 with the disturbance), `observer_update`
//!   ([`Observer::update`]), `law_compute` ([`ControlLaw::compute`]) and `controller_sample`
//!   ([`ControllerStack::sample`]: observer + reference + law, the flight-computer side, which
//!   shares the attitude's sines and cosines between observer and law).

use amsim_controller::closed_loop::ControllerOutput;
use amsim_controller::law::ControlLaw;
use amsim_controller::observer::Observer;
use amsim_controller::signals::{Command, Measurement};
use amsim_controller::{ClosedLoop, ControllerKind, ControllerStack, PlantStack, Scenario};
use divan::counter::ItemsCount;
use divan::{black_box, Bencher};

/// Samples of one paper run (t_0 … t_N, N = 50 s / 1 ms).
const SAMPLES: u64 = 50_001;

fn main() {
    divan::main();
}

/// The paper scenario, checked to have [`SAMPLES`] samples.
fn scenario() -> Scenario {
    let sc = Scenario::paper();
    assert_eq!(sc.intervals() + 1, SAMPLES);
    sc
}

mod step {
    use super::*;

    /// One unlogged sample ([`ClosedLoop::step`]).
    #[divan::bench(args = ControllerKind::ALL)]
    fn step(bencher: Bencher, kind: ControllerKind) {
        let start = ClosedLoop::new(&scenario(), kind);
        bencher
            .counter(ItemsCount::new(SAMPLES))
            .with_inputs(|| start.clone())
            .bench_local_refs(|cl| {
                while black_box(cl.step()).expect("the paper run does not diverge") {}
            });
    }

    /// One unlogged CNGFTSM sample of the wall scenario (40 s, the tool tip in contact with
    /// friction and moment from 10 s on: the contact geometry in every RK4 stage).
    #[divan::bench]
    fn step_wall(bencher: Bencher) {
        let sc = Scenario::wall();
        let samples = sc.intervals() + 1;
        let start = ClosedLoop::new(&sc, ControllerKind::Cngftsm);
        bencher
            .counter(ItemsCount::new(samples))
            .with_inputs(|| start.clone())
            .bench_local_refs(|cl| {
                while black_box(cl.step()).expect("the wall run does not diverge") {}
            });
    }

    /// One logged CNGFTSM sample ([`ClosedLoop::step_logged`]).
    #[divan::bench]
    fn step_logged(bencher: Bencher) {
        let start = ClosedLoop::new(&scenario(), ControllerKind::Cngftsm);
        bencher
            .counter(ItemsCount::new(SAMPLES))
            .with_inputs(|| start.clone())
            .bench_local_refs(|cl| {
                while let Some(row) = black_box(cl.step_logged()) {
                    row.1.expect("the paper run does not diverge");
                }
            });
    }
}

/// What a CNGFTSM run passes between its pieces, per sample, and each piece at t_0.
struct Trace {
    meas: Vec<Measurement>,
    /// The command held over the interval ending at sample k (what the observer is given).
    applied: Vec<Command>,
    out: Vec<ControllerOutput>,
    plant: PlantStack,
    controller: ControllerStack,
}

/// Drive the pieces exactly as [`ClosedLoop::step`] does and record what flows between them.
fn trace() -> Trace {
    let sc = scenario();
    let mut plant = PlantStack::from_scenario(&sc);
    let mut ctrl = ControllerStack::from_scenario(&sc, ControllerKind::Cngftsm);
    let mut t = Trace {
        meas: Vec::with_capacity(SAMPLES as usize),
        applied: Vec::with_capacity(SAMPLES as usize),
        out: Vec::with_capacity(SAMPLES as usize),
        plant: plant.clone(),
        controller: ctrl.clone(),
    };
    let mut applied = Command::default();
    for k in 0..SAMPLES {
        let meas = plant.measure(k);
        let out = ctrl.sample(&meas, &applied);
        if k + 1 < SAMPLES {
            plant.advance(k, &out.command).expect("no divergence");
        }
        t.meas.push(meas);
        t.applied.push(applied);
        t.out.push(out);
        applied = out.command;
    }
    // The pieces reproduce the loop bit for bit.
    let mut cl = ClosedLoop::new(&sc, ControllerKind::Cngftsm);
    while cl.step().unwrap() {}
    assert_eq!(cl.plant.plant().state(), plant.plant().state());
    t
}

mod pieces {
    use super::*;

    /// RK4 over one sample period with the recorded command held ([`PlantStack::advance`]).
    #[divan::bench]
    fn plant_advance(bencher: Bencher) {
        let t = trace();
        let n = SAMPLES - 1;
        bencher
            .counter(ItemsCount::new(n))
            .with_inputs(|| t.plant.clone())
            .bench_local_refs(|plant| {
                for (k, out) in (0..n).zip(&t.out) {
                    black_box(plant.advance(k, &out.command)).expect("no divergence");
                }
            });
    }

    /// The observer update alone ([`Observer::update`]).
    #[divan::bench]
    fn observer_update(bencher: Bencher) {
        let t = trace();
        let start: Observer = t.controller.observer().clone();
        bencher
            .counter(ItemsCount::new(SAMPLES))
            .with_inputs(|| start.clone())
            .bench_local_refs(|obs| {
                for (meas, applied) in t.meas.iter().zip(&t.applied) {
                    black_box(obs.update(meas, applied));
                }
            });
    }

    /// The control law alone ([`ControlLaw::compute`]) on the recorded estimates and references.
    #[divan::bench]
    fn law_compute(bencher: Bencher) {
        let t = trace();
        let start: ControlLaw = t.controller.law().clone();
        bencher
            .counter(ItemsCount::new(SAMPLES))
            .with_inputs(|| start.clone())
            .bench_local_refs(|law| {
                for (meas, o) in t.meas.iter().zip(&t.out) {
                    black_box(law.compute(meas, &o.estimates, &o.reference));
                }
            });
    }

    /// Observer + reference + law ([`ControllerStack::sample`]): the flight-computer side.
    #[divan::bench]
    fn controller_sample(bencher: Bencher) {
        let t = trace();
        bencher
            .counter(ItemsCount::new(SAMPLES))
            .with_inputs(|| t.controller.clone())
            .bench_local_refs(|ctrl| {
                for (meas, applied) in t.meas.iter().zip(&t.applied) {
                    black_box(ctrl.sample(meas, applied));
                }
            });
    }
}
