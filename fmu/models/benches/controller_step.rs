//! Cost of one controller sample through the FMU (`fmi` crate: set the 12 measured inputs, get
//! U1–U4, `fmi2DoStep`) next to the in-process `ControllerStack::sample`, on the same recorded
//! paper trajectory, in one run. Prints both per-sample times and their ratio (target ≤ 1.2×).
//!
//! `cargo bench -p amsim-fmu-models --bench controller_step`

#[path = "../tests/support/mod.rs"]
mod support;

use amsim_controller::signals::{Command, Measurement};
use amsim_controller::{simulate, ControllerKind, ControllerStack, Scenario};
use amsim_plant::State;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::FmiImport;
use std::hint::black_box;
use std::time::Instant;

const SAMPLES: usize = 20_000;
const ROUNDS: usize = 7;

fn main() {
    let sc = Scenario::paper();
    let kind = ControllerKind::Cngftsm;
    let log = simulate(&sc, kind);
    let traj: Vec<[f64; 12]> = log.rows[..SAMPLES]
        .iter()
        .map(|r| {
            [
                r.x, r.y, r.z, r.phi, r.theta, r.psi, r.vx, r.vy, r.vz, r.p, r.q, r.r,
            ]
        })
        .collect();
    let h = sc.simulation.h;

    let ctl = support::Fmu::load("amsim_controller");
    let state_vr = ctl.vrs(&support::STATE);
    let u_vr = ctl.vrs(&["U1", "U2", "U3", "U4"]);

    // The same calls through the raw C symbols (no `fmi` crate wrapper), to separate the
    // wrapper's share from the FMU's.
    let binding = ctl.import.binding("amsim_controller").unwrap();
    let callbacks = fmi::fmi2::CallbackFunctions::default();
    let name = std::ffi::CString::new("raw").unwrap();
    let guid = std::ffi::CString::new(amsim_fmu_models::controller::GUID).unwrap();

    let mut best_in = f64::INFINITY;
    let mut best_fmu = f64::INFINITY;
    let mut best_raw = f64::INFINITY;
    let mut u = [0.0; 4];
    for _ in 0..ROUNDS {
        // In-process.
        let mut stack = ControllerStack::from_scenario(&sc, kind);
        let mut applied = Command::default();
        let t0 = Instant::now();
        for (k, x) in traj.iter().enumerate() {
            let meas = Measurement {
                t: k as f64 * h,
                state: State(*x),
                force: 0.0,
            };
            let out = stack.sample(black_box(&meas), &applied);
            applied = black_box(out.command);
        }
        best_in = best_in.min(t0.elapsed().as_secs_f64() / SAMPLES as f64);

        // Through the FMU.
        let mut inst = ctl.start("bench", &[]);
        let t0 = Instant::now();
        for (k, x) in traj.iter().enumerate() {
            Common::set_real(&mut inst, &state_vr, black_box(x)).unwrap();
            Common::get_real(&mut inst, &u_vr, &mut u).unwrap();
            black_box(&u);
            CoSimulation::do_step(&inst, k as f64 * h, h, true).unwrap();
        }
        best_fmu = best_fmu.min(t0.elapsed().as_secs_f64() / SAMPLES as f64);

        // Raw C ABI.
        unsafe {
            let c = binding.fmi2Instantiate(
                name.as_ptr(),
                fmi::fmi2::binding::fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                std::ptr::null(),
                &callbacks as *const _ as _,
                0,
                0,
            );
            assert!(!c.is_null());
            binding.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
            binding.fmi2EnterInitializationMode(c);
            binding.fmi2ExitInitializationMode(c);
            let t0 = Instant::now();
            for (k, x) in traj.iter().enumerate() {
                let s1 = binding.fmi2SetReal(c, state_vr.as_ptr(), 12, black_box(x).as_ptr());
                let s2 = binding.fmi2GetReal(c, u_vr.as_ptr(), 4, u.as_mut_ptr());
                black_box(&u);
                let s3 = binding.fmi2DoStep(c, k as f64 * h, h, 1);
                assert_eq!(s1 | s2 | s3, 0);
            }
            best_raw = best_raw.min(t0.elapsed().as_secs_f64() / SAMPLES as f64);
            binding.fmi2FreeInstance(c);
        }
    }
    println!(
        "controller sample, in-process ControllerStack::sample: {:.1} ns",
        best_in * 1e9
    );
    println!(
        "controller sample through the FMU (fmi crate: SetReal x12, GetReal U1-U4, DoStep): {:.1} ns",
        best_fmu * 1e9
    );
    println!(
        "controller sample through the raw C symbols (same calls, no fmi-crate wrapper): {:.1} ns",
        best_raw * 1e9
    );
    println!(
        "ratio FMU / in-process: {:.2}x (target <= 1.2x), best of {ROUNDS} rounds of {SAMPLES} samples",
        best_fmu / best_in
    );
}
