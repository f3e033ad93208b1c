//! `amsim` writes the same bytes whichever variants of the C library's maths the CPU selects
//! (docs/determinism.md). glibc picks FMA/AVX2 or plain versions of `sin`, `cos`, `pow`, … at
//! load time from the CPU; `GLIBC_TUNABLES` masks the FMA/AVX2 ones, which is what a CPU
//! without FMA gets. Each scenario runs all five controllers twice, with and without the
//! mask, and every output file (CSVs, metrics.json, plots, scenario) and the printed table must
//! be byte-identical.
//!
//! On a CPU with FMA this fails for the code before `amsim_plant::maths` (libm): the masked
//! paper run differed in thousands of rows of every controller's CSV even over these shortened
//! durations. On a CPU without FMA the mask changes nothing and the test passes trivially.

mod common;

use common::temp_dir;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

/// Masks glibc's FMA and AVX2 code paths (glibc ≥ 2.26 reads the `*_Usable` names, ≥ 2.33
/// the short ones; unknown names are ignored).
const MASK: &str = "glibc.cpu.hwcaps=-AVX2_Usable,-FMA_Usable,-AVX2,-FMA";

/// Every file `amsim` wrote into `dir`, by name, and what it printed.
struct Run {
    stdout: String,
    files: BTreeMap<String, Vec<u8>>,
}

fn run(dir: &Path, args: &[&str], masked: bool) -> Run {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_amsim"));
    cmd.args(args)
        .arg("--out")
        .arg(dir)
        .env_remove("GLIBC_TUNABLES")
        .env_remove("RUST_LOG");
    if masked {
        cmd.env("GLIBC_TUNABLES", MASK);
    }
    let out = cmd.output().expect("amsim runs");
    assert!(
        out.status.success(),
        "amsim {args:?} (masked = {masked}) failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let files = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    // The last line names the output directory, which differs between the two runs.
    let stdout = String::from_utf8(out.stdout).unwrap();
    let stdout = stdout
        .lines()
        .filter(|l| !l.starts_with("outputs written to"))
        .collect::<Vec<_>>()
        .join("\n");
    Run { stdout, files }
}

/// Runs `args` with and without the mask and requires identical bytes everywhere.
fn check(name: &str, args: &[&str]) {
    let dir = temp_dir("determinism", name);
    let plain = run(&dir.join("plain"), args, false);
    let masked = run(&dir.join("masked"), args, true);
    for kind in ["cngftsm", "gftsm", "cnsm", "cpid", "ibc"] {
        let csv = &plain.files[&format!("{kind}.csv")];
        assert!(
            csv.iter().filter(|&&b| b == b'\n').count() > 10_000,
            "{kind}.csv is a real run"
        );
    }
    assert_eq!(
        plain.files.keys().collect::<Vec<_>>(),
        masked.files.keys().collect::<Vec<_>>()
    );
    for (file, bytes) in &plain.files {
        let other = &masked.files[file];
        if bytes != other {
            let (a, b) = (
                String::from_utf8_lossy(bytes),
                String::from_utf8_lossy(other),
            );
            let lines = a.lines().zip(b.lines()).filter(|(x, y)| x != y).count();
            let first = a.lines().zip(b.lines()).find(|(x, y)| x != y);
            panic!("{name}: {file} differs under {MASK} ({lines} lines differ), first: {first:?}");
        }
    }
    assert_eq!(plain.stdout, masked.stdout, "{name}: the printed tables");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn paper_compare_is_byte_identical_with_and_without_glibc_fma() {
    // The approach stage with constant wind, the switch to force mode at 20 s, the ramp's end.
    check("paper", &["compare", "--set", "simulation.duration=22"]);
}

#[test]
fn wall_compare_is_byte_identical_with_and_without_glibc_fma() {
    // The contact surface (Hunt–Crossley powf, friction) and the seeded sensor noise
    // (Box–Muller ln/cos).
    check(
        "wall",
        &[
            "compare",
            "--scenario",
            "wall",
            "--set",
            "simulation.duration=20",
        ],
    );
}
