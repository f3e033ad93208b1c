//! The contact surface in closed loop (MODEL.md §11): the embedded wall scenario holds the
//! measured force within ±5 % of F_d with CNGFTSM, the paper scenario is unchanged by a
//! disabled or never-touched wall and equal to the run before the extension (bit for bit), the
//! board sensor holds its reading between samples and its noise is reproduced by its seed.

use amsim_controller::maths;
use amsim_controller::{simulate, ControllerKind, Sample, Scenario};

fn wall(overrides: &[&str]) -> Scenario {
    let ov: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::parse(amsim_controller::scenario::WALL_TOML, "wall", &ov).unwrap()
}

fn in_window<'a>(rows: &'a [Sample], sc: &Scenario) -> impl Iterator<Item = &'a Sample> {
    let [t0, t1] = sc.metrics.contact_window;
    rows.iter().filter(move |r| r.t >= t0 && r.t < t1)
}

#[test]
fn cngftsm_holds_the_measured_force_within_5_percent_after_the_contact_transition() {
    let sc = Scenario::wall();
    let log = simulate(&sc, ControllerKind::Cngftsm);
    assert!(log.divergence.is_none());
    // The regulation window starts 1 s after the F_d ramp (12 s + 5 N at 1 N/s) has ended.
    assert_eq!(sc.metrics.contact_window, [18.0, 32.0]);
    let mut n = 0;
    for r in in_window(&log.rows, &sc) {
        assert_eq!(r.F_d, 5.0);
        assert!(r.F_contact > 0.0, "contact lost at t = {}", r.t);
        assert!(
            (r.F_meas - r.F_d).abs() <= 0.05 * r.F_d,
            "t = {}: F_meas = {} N",
            r.t,
            r.F_meas
        );
        n += 1;
    }
    assert_eq!(n, 14_000);
    // Before the approach the tip is far from the board; after the return it is off again.
    let at = |t: f64| &log.rows[(t / sc.simulation.h).round() as usize];
    assert_eq!(at(5.0).F_contact, 0.0);
    assert_eq!(at(39.0).F_contact, 0.0);
    assert!((at(39.0).x - -0.5).abs() < 0.02);
}

#[test]
fn in_steady_contact_the_true_force_balances_the_horizontal_thrust() {
    // Static balance along x (ψ ≈ 0, at rest): F_n = U1 (cφ sθ cψ + sφ sψ) − kt vx + D_x
    // (D_x = 0 here); the true force must match what the thrust pushes with.
    let sc = Scenario::wall();
    let log = simulate(&sc, ControllerKind::Cngftsm);
    let r = &log.rows[25_000];
    assert!(r.vx.abs() < 1e-3 && r.q.abs() < 1e-3, "not at rest: {r:?}");
    let push = r.Fx_thrust - sc.plant.kt * r.vx;
    assert!(
        (r.F_contact - push).abs() < 0.02,
        "{} vs {}",
        r.F_contact,
        push
    );
    // Penetration = F_n / k (Kelvin–Voigt at rest): tip x = F_n / k beyond the plane x = 0.
    let tip_x = r.x + sc.contact.arm_length * maths::cos(r.theta) * maths::cos(r.psi);
    assert!(
        (tip_x - r.F_contact / sc.contact.stiffness).abs() < 2e-5,
        "{tip_x}"
    );
}

#[test]
fn a_disabled_or_never_touched_wall_leaves_the_paper_run_bit_identical() {
    let paper = Scenario::paper();
    let base = simulate(&paper, ControllerKind::Cngftsm).rows;
    let parse = |ov: &[&str]| {
        let ov: Vec<String> = ov.iter().map(|s| s.to_string()).collect();
        Scenario::parse(amsim_controller::scenario::PAPER_TOML, "paper", &ov).unwrap()
    };
    let explicit = parse(&["contact.enabled=false"]);
    // x drifts to ≈ 660 m in the paper's force mode: a board at 10 km is never reached.
    let far = parse(&["contact.enabled=true", "contact.point=[10000.0, 0.0, 0.0]"]);
    for sc in [explicit, far] {
        let rows = simulate(&sc, ControllerKind::Cngftsm).rows;
        assert_eq!(rows.len(), base.len());
        for (a, b) in rows.iter().zip(&base) {
            let (va, vb) = (a.values(), b.values());
            assert!(
                va.iter().zip(&vb).all(|(x, y)| x.to_bits() == y.to_bits()),
                "t = {}",
                a.t
            );
            assert_eq!((a.F_meas, a.F_contact), (0.0, 0.0));
        }
    }
}

/// FNV-1a 64 of the 43 MODEL.md §9 columns of the paper run of every controller.
fn paper_hash() -> u64 {
    let sc = Scenario::paper();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for kind in ControllerKind::ALL {
        for r in &simulate(&sc, kind).rows {
            for v in r.values().iter().take(43) {
                for b in v.to_bits().to_le_bytes() {
                    h ^= u64::from(b);
                    h = h.wrapping_mul(0x0000_0100_0000_01b3);
                }
            }
        }
    }
    h
}

#[test]
fn the_paper_run_is_pinned_bit_for_bit_on_every_machine() {
    // The deterministic-maths trajectory (amsim_plant::maths, libm; docs/determinism.md): all
    // five controllers, 50 001 rows each, hashed bit for bit. It must hold on any x86_64 or
    // aarch64 Linux, whatever the CPU's FMA support, debug or release. A change that moves
    // it moves the paper run: say why in the commit and regenerate it deliberately.
    //
    // History: with glibc's maths this was 4282c810bf090a89 on an FMA CPU, the same for the
    // code before the contact surface existed (d6348dd) and after, so the wall extension left
    // the paper run untouched; the switch to libm moved only last bits (the paper tables print
    // the same digits).
    assert_eq!(format!("{:016x}", paper_hash()), "d5b64d80ae6891db");
}

#[test]
fn the_sensor_holds_between_its_samples_and_its_seed_reproduces_the_noise() {
    let run = |ov: &[&str]| {
        let all: Vec<&str> = std::iter::once("simulation.duration=20")
            .chain(ov.iter().copied())
            .collect();
        simulate(&wall(&all), ControllerKind::Cngftsm).rows
    };
    let bits = |r: &Sample| r.values().map(f64::to_bits);
    let a = run(&[]);
    let b = run(&[]);
    assert!(a.iter().zip(&b).all(|(x, y)| bits(x) == bits(y)));
    // 200 Sa/s with h = 1 ms: a new reading every 5 samples, held in between.
    for k in 1..a.len() {
        if k % 5 != 0 {
            assert_eq!(a[k].F_meas.to_bits(), a[k - 1].F_meas.to_bits(), "k = {k}");
        }
    }
    // Another seed: other noise. With the paper's force law the reading never feeds back, so
    // the trajectory is the same bit for bit.
    let c = run(&["contact.sensor.seed=2"]);
    assert!(a.iter().zip(&c).any(|(x, y)| x.F_meas != y.F_meas));
    assert!(a.iter().zip(&c).all(|(x, y)| x.x.to_bits() == y.x.to_bits()
        && x.theta.to_bits() == y.theta.to_bits()
        && x.F_contact.to_bits() == y.F_contact.to_bits()));
    // The noise has the configured spread: at rest in contact, F_meas − F_contact has σ ≈ 0.05
    // (one value per sensor sample).
    let d: Vec<f64> = a[15_000..20_000]
        .iter()
        .step_by(5)
        .map(|r| r.F_meas - r.F_contact)
        .collect();
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    let sd = (d.iter().map(|x| maths::powi(x - mean, 2)).sum::<f64>() / d.len() as f64).sqrt();
    assert!((sd - 0.05).abs() < 0.006, "σ = {sd}");
    assert!(mean.abs() < 0.01, "mean {mean}");
}

#[test]
fn measured_force_feedback_corrects_a_wind_into_the_wall_that_the_estimate_cannot_see() {
    // D_x/m = 0.5 m/s² into the board: the true force is F_d + m·0.5 = F_d + 0.9 N while
    // m g tan θ still reads F_d. The PI on F_d − F_meas brings the true force back to F_d.
    let wind = "disturbance.x=[{kind=\"constant\", value=0.5}]";
    let est = simulate(&wall(&[wind]), ControllerKind::Cngftsm).rows;
    let meas = simulate(
        &wall(&[wind, "options.force_feedback=measured"]),
        ControllerKind::Cngftsm,
    )
    .rows;
    let sc = Scenario::wall();
    let worst = |rows: &[Sample], f: fn(&Sample) -> f64| {
        in_window(rows, &sc)
            .map(|r| (f(r) - r.F_d).abs())
            .fold(0.0, f64::max)
    };
    let r = &est[25_000];
    assert!(
        (r.F_contact - (r.F_d + sc.plant.m * 0.5)).abs() < 0.02,
        "{r:?}"
    );
    assert!(worst(&est, |r| r.F) < 0.01);
    assert!(worst(&est, |r| r.F_contact) > 0.85);
    assert!(worst(&meas, |r| r.F_meas) <= 0.05 * 5.0);
    assert!(worst(&meas, |r| r.F_contact) < 0.1);
}
