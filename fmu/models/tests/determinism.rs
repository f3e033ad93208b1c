//! The FMUs give the same bits whichever variants of the C library's maths the CPU selects
//! (docs/determinism.md): the Gauss-Seidel closed loop of both FMUs, all five controllers over
//! the full 50 s paper run, is computed in two child processes, one with glibc's FMA/AVX2
//! variants masked (`GLIBC_TUNABLES`, what a CPU without FMA gets) and one without, and both
//! must write the same bytes, equal to the in-process run.
//!
//! Before the model's maths went through `amsim_plant::maths` (libm), the masked child's
//! FMUs differed from the first controller on (the plant FMU's `sin`/`cos` and the
//! controller's `powf`/`atan` come from glibc).

mod support;

use amsim_controller::sample::{Sample, NUM_COLUMNS};
use amsim_controller::{simulate, ControllerKind, Scenario};
use std::path::Path;
use std::process::Command;
use support::{first_difference, fmu_dir, scratch, Fmu, Loop};

/// Masks glibc's FMA and AVX2 code paths (glibc ≥ 2.26 reads the `*_Usable` names, ≥ 2.33
/// the short ones; unknown names are ignored).
const MASK: &str = "glibc.cpu.hwcaps=-AVX2_Usable,-FMA_Usable,-AVX2,-FMA";

/// Where the child writes its rows (set by the parent only).
const OUT_VAR: &str = "AMSIM_DETERMINISM_OUT";

/// The child: runs the FMU loop for every controller and writes every value's bits, one row a
/// line. Ignored in normal runs; the parent starts it with `--ignored` and [`OUT_VAR`] set.
#[test]
#[ignore = "helper process of fmu_closed_loop_is_byte_identical_with_and_without_glibc_fma"]
fn child_writes_the_fmu_closed_loop_bits() {
    let out = std::env::var_os(OUT_VAR).expect("started by the parent test with the output path");
    let plant = Fmu::load("amsim_plant");
    let ctl = Fmu::load("amsim_controller");
    let n = Scenario::paper().intervals();
    let mut text = String::new();
    for kind in ControllerKind::ALL {
        let mut lp = Loop::new(&plant, &ctl, kind.name());
        for row in lp.run_to(n) {
            let bits: Vec<String> = row
                .values()
                .iter()
                .map(|v| format!("{:016x}", v.to_bits()))
                .collect();
            text.push_str(kind.name());
            text.push(' ');
            text.push_str(&bits.join(" "));
            text.push('\n');
        }
    }
    std::fs::write(out, text).unwrap();
}

/// Runs the child with or without the mask and returns what it wrote.
fn child(dir: &Path, masked: bool) -> String {
    let path = dir.join(if masked { "masked.txt" } else { "plain.txt" });
    let mut cmd = Command::new(std::env::current_exe().unwrap());
    cmd.args([
        "--exact",
        "child_writes_the_fmu_closed_loop_bits",
        "--ignored",
        "--test-threads=1",
    ])
    .env(OUT_VAR, &path)
    .env("AMSIM_FMU_DIR", fmu_dir())
    .env_remove("GLIBC_TUNABLES");
    if masked {
        cmd.env("GLIBC_TUNABLES", MASK);
    }
    let out = cmd.output().expect("starting the child test process");
    assert!(
        out.status.success(),
        "child (masked = {masked}) failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::read_to_string(&path).unwrap()
}

#[test]
fn fmu_closed_loop_is_byte_identical_with_and_without_glibc_fma() {
    let dir = scratch("determinism");
    fmu_dir(); // build the FMUs once, here, not in both children
    let plain = child(&dir, false);
    let masked = child(&dir, true);
    let rows = Scenario::paper().intervals() as usize + 1;
    assert_eq!(plain.lines().count(), 5 * rows);
    if let Some((k, (a, b))) = plain
        .lines()
        .zip(masked.lines())
        .enumerate()
        .find(|(_, (a, b))| a != b)
    {
        panic!(
            "the masked FMUs differ first at line {k} ({} differing of {}):\n  plain  {a}\n  masked {b}",
            plain
                .lines()
                .zip(masked.lines())
                .filter(|(a, b)| a != b)
                .count(),
            5 * rows
        );
    }
    assert_eq!(plain.len(), masked.len());
    // And both are the in-process run (computed here, unmasked or not: it is the same maths).
    let sc = Scenario::paper();
    let mut lines = plain.lines();
    for kind in ControllerKind::ALL {
        let want = simulate(&sc, kind);
        let got: Vec<Sample> = lines
            .by_ref()
            .take(rows)
            .map(|l| {
                let mut it = l.split(' ');
                assert_eq!(it.next(), Some(kind.name()));
                let mut v = [0.0; NUM_COLUMNS];
                for (x, h) in v.iter_mut().zip(it) {
                    *x = f64::from_bits(u64::from_str_radix(h, 16).unwrap());
                }
                Sample::from_values(&v)
            })
            .collect();
        if let Some(d) = first_difference(&got, &want.rows) {
            panic!("{kind}: FMU child vs in-process: {d}");
        }
    }
}
