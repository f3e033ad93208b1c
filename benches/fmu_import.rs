//! Cost of the FMU importer: the whole master step of the paper scenario with amsim's
//! controller FMU driven through `amsim-fmu-import` (one `fmi2SetReal` of its 19 Real inputs,
//! `fmi2SetBoolean` of `force_mode` when it changes, one `fmi2GetReal` of its 22 Real outputs,
//! `fmi2DoStep`, besides amsim's plant) next to the native step ([`ClosedLoop::step_logged`]),
//! side by side. `scripts/fmu-import-instructions.sh` counts both with callgrind.
//!
//! Run with `cargo bench --bench fmu_import` (the FMU from `$AMSIM_FMU_DIR` or
//! `target/fmu-test/fmus`, where `cargo test --test fmu_import` or `cargo xtask fmu --out
//! target/fmu-test/fmus` puts it). Every iteration is one complete 5 s run (5 001 samples),
//! prepared outside the timed part (the FMU instantiated and initialised there); divan's
//! `item/s` is samples per second. The ratio fmu / native is the importer's cost (goal ≤ 1.5).

use amsim::fmu_loop::{FmuLoop, StepResult};
use amsim::fmu_side::{FmuSpec, PreparedFmu, Role};
use amsim_controller::{ClosedLoop, ControllerKind, Scenario};
use divan::counter::ItemsCount;
use divan::{black_box, Bencher};
use std::path::PathBuf;

/// Samples of one run (5 s at 1 ms).
const SAMPLES: u64 = 5_001;

fn main() {
    divan::main();
}

fn scenario() -> Scenario {
    let mut sc = Scenario::paper();
    sc.simulation.duration = 5.0;
    assert_eq!(sc.intervals() + 1, SAMPLES);
    sc
}

/// The controller FMU, opened (unpacked into a temporary directory that is removed when the
/// returned value is dropped, at the end of the benchmark).
fn prepared() -> PreparedFmu {
    let dir = std::env::var_os("AMSIM_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/fmu-test/fmus"));
    let spec = FmuSpec {
        path: dir.join("amsim_controller.fmu"),
        maps: Vec::new(),
        params: Vec::new(),
    };
    PreparedFmu::prepare(&spec, Role::Controller, &scenario()).unwrap_or_else(|e| {
        panic!("{e:#} (build it with `cargo xtask fmu --out target/fmu-test/fmus`)")
    })
}

/// The native CNGFTSM loop, logged (the rows are what the study consumes).
#[divan::bench]
fn native(bencher: Bencher) {
    let start = ClosedLoop::new(&scenario(), ControllerKind::PAPER);
    bencher
        .counter(ItemsCount::new(SAMPLES))
        .with_inputs(|| start.clone())
        .bench_local_refs(|cl| {
            while let Some((row, r)) = cl.step_logged() {
                black_box(row);
                r.expect("the paper run does not diverge");
            }
        });
}

/// The controller FMU through the importer, amsim's plant (the FMU master's loop).
#[divan::bench]
fn controller_fmu(bencher: Bencher) {
    let p = prepared();
    let sc = scenario();
    bencher
        .counter(ItemsCount::new(SAMPLES))
        .with_inputs(|| {
            FmuLoop::new(&sc, ControllerKind::PAPER, Some(&p), None).expect("instantiates")
        })
        .bench_local_refs(|l| loop {
            match l.step_logged() {
                StepResult::Row(row) => {
                    black_box(row);
                }
                StepResult::Done => break,
                StepResult::LastRow(_, e) | StepResult::Failed(e) => panic!("{e}"),
            }
        });
}
