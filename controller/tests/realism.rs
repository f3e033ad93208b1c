//! The realism extensions through the closed loop: sensor noise (bounds, seeds), rotors
//! (limits, exactness without limits) and model mismatch (plant changes, controller model
//! does not), and the paper configuration unchanged with all of them off.

use amsim_controller::closed_loop::{ClosedLoop, ControllerStack, PlantStack};
use amsim_controller::maths;
use amsim_controller::{simulate, ControllerKind, Scenario};
use amsim_plant::AttitudeNoise;

fn short(duration: f64) -> Scenario {
    let mut sc = Scenario::paper();
    sc.simulation.duration = duration;
    sc
}

fn bits(rows: &[amsim_controller::Sample]) -> Vec<Vec<u64>> {
    rows.iter()
        .map(|r| r.values().iter().map(|v| v.to_bits()).collect())
        .collect()
}

#[test]
fn options_off_with_any_seed_is_the_paper_run_bit_for_bit() {
    let paper = simulate(&short(12.0), ControllerKind::Cngftsm);
    let mut sc = short(12.0);
    sc.sensors.seed = 987_654_321; // a seed alone adds no noise
    sc.actuators.tau = 0.1; // settings of a disabled block do nothing
    sc.actuators.thrust_max = 1.0;
    let same = simulate(&sc, ControllerKind::Cngftsm);
    assert!(paper.divergence.is_none() && same.divergence.is_none());
    assert_eq!(bits(&paper.rows), bits(&same.rows));
}

fn noisy(seed: u64) -> Scenario {
    let mut sc = short(5.0);
    sc.sensors.seed = seed;
    sc.sensors.attitude = AttitudeNoise::Uniform;
    sc.sensors.position_sigma = 0.002;
    sc
}

#[test]
fn the_same_seed_reproduces_a_noisy_run_and_another_seed_does_not() {
    for kind in [ControllerKind::Cngftsm, ControllerKind::Cpid] {
        let a = simulate(&noisy(3), kind);
        let b = simulate(&noisy(3), kind);
        let c = simulate(&noisy(4), kind);
        assert_eq!(bits(&a.rows), bits(&b.rows), "{kind:?}");
        assert_ne!(bits(&a.rows), bits(&c.rows), "{kind:?}");
        // The noise changes the run (the paper run differs too).
        let clean = simulate(&short(5.0), kind);
        assert_ne!(bits(&a.rows), bits(&clean.rows));
    }
}

#[test]
fn the_controller_sees_bounded_attitude_noise_and_the_log_keeps_the_true_state() {
    let sc = noisy(17);
    let mut lp = ClosedLoop::new(&sc, ControllerKind::Cngftsm);
    let mut max_att: f64 = 0.0;
    let mut sum2 = 0.0;
    let mut n = 0.0;
    while lp.k() < 5000 {
        let k = lp.k();
        let meas = lp.plant.measure(k);
        let truth = lp.plant.truth(k);
        let (row, r) = lp.step_logged().unwrap();
        r.unwrap();
        // The logged state columns are the truth.
        assert_eq!(row.theta, truth.state.0[4]);
        assert_eq!(row.y, truth.state.0[1]);
        let d: Vec<f64> = (0..12)
            .map(|i| meas.state.0[i] - truth.state.0[i])
            .collect();
        for e in &d[3..6] {
            assert!(e.abs() <= 0.03 * (1.0 + 1e-12), "k = {k}: {e}");
            max_att = max_att.max(e.abs());
            sum2 += e * e;
            n += 1.0;
        }
        assert!(d[6..].iter().all(|&e| e == 0.0));
    }
    assert!(max_att > 0.029, "{max_att}");
    let var = sum2 / n;
    assert!((var / (0.03f64 * 0.03 / 3.0) - 1.0).abs() < 0.05, "{var}");
}

#[test]
fn mass_mismatch_changes_the_plant_but_not_the_controllers_model() {
    let mut sc = short(3.0);
    sc.mismatch.mass = 1.25;
    sc.mismatch.inertia = 0.8;
    let nominal = short(3.0);
    let plant = PlantStack::from_scenario(&sc);
    assert_eq!(plant.plant().params().m, 1.8 * 1.25);
    assert_eq!(plant.plant().params().iz, 0.307 * 0.8);
    // Fed the same measurement, the controller of the mismatched scenario computes exactly what
    // the nominal one does: its model is still [plant].
    let mut a = ControllerStack::from_scenario(&sc, ControllerKind::Cngftsm);
    let mut b = ControllerStack::from_scenario(&nominal, ControllerKind::Cngftsm);
    let mut lp = ClosedLoop::new(&nominal, ControllerKind::Cngftsm);
    let mut applied = Default::default();
    for _ in 0..2000 {
        let k = lp.k();
        let meas = lp.plant.measure(k);
        let oa = a.sample(&meas, &applied);
        let ob = b.sample(&meas, &applied);
        assert_eq!(oa, ob);
        applied = ob.command;
        lp.step().unwrap();
    }
    // The heavier vehicle flies differently.
    let heavy = simulate(&sc, ControllerKind::Cngftsm);
    let light = simulate(&nominal, ControllerKind::Cngftsm);
    let dz = heavy
        .rows
        .iter()
        .zip(&light.rows)
        .map(|(a, b)| (a.z - b.z).abs())
        .fold(0.0, f64::max);
    assert!(dz > 1e-3, "{dz}");
    // The true mass enters the logged force F = m g tan θ.
    let r = &heavy.rows[100];
    assert_eq!(r.F, 1.8 * 1.25 * 9.8 * maths::tan(r.theta));
}

#[test]
fn rotors_without_active_limits_or_lag_reproduce_the_direct_command_closely() {
    let mut sc = short(2.0);
    sc.actuators.enabled = true;
    sc.actuators.tau = 0.0;
    sc.actuators.thrust_min = -1e4;
    sc.actuators.thrust_max = 1e4;
    let direct = simulate(&short(2.0), ControllerKind::Cngftsm);
    let mixed = simulate(&sc, ControllerKind::Cngftsm);
    assert_eq!(direct.rows.len(), mixed.rows.len());
    for (a, b) in direct.rows.iter().zip(&mixed.rows) {
        assert!(
            (a.y - b.y).abs() < 1e-9 && (a.theta - b.theta).abs() < 1e-9,
            "t = {}",
            a.t
        );
    }
}

#[test]
fn saturated_rotors_stay_within_their_limits_in_closed_loop() {
    let mut sc = short(3.0);
    sc.actuators.enabled = true;
    sc.actuators.thrust_min = 0.5;
    sc.actuators.thrust_max = 7.0;
    let mut lp = ClosedLoop::new(&sc, ControllerKind::Gftsm);
    let mut saturated = 0;
    while let Some((row, r)) = lp.step_logged() {
        if r.is_err() {
            break;
        }
        let t = lp.plant.plant().rotor_thrusts().unwrap();
        assert!(t.iter().all(|&x| (0.5..=7.0).contains(&x)), "{t:?}");
        let want = lp
            .plant
            .plant()
            .actuators()
            .unwrap()
            .mixer()
            .inverse(&[row.U1, row.U2, row.U3, row.U4]);
        if want.iter().any(|&x| !(0.5..=7.0).contains(&x)) {
            saturated += 1;
        }
    }
    assert!(
        saturated > 10,
        "the test must actually saturate: {saturated}"
    );
}
