//! The `amsim` binary refuses work-sizing numbers beyond their documented limits
//! (docs/scenarios.md, Limits) with exit 1 and a message naming the key and the limit, instead
//! of hanging, reading without end or aborting on a failed allocation.

mod common;

use common::{amsim, Scratch};

fn temp_dir(name: &str) -> Scratch {
    common::temp_dir("limits", name)
}

/// Exit code and stderr of `amsim args` in `dir`.
fn refused(dir: &std::path::Path, args: &[&str]) -> (Option<i32>, String) {
    let out = amsim(dir, args);
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

/// Before: `--scenario /dev/zero` read without limit (2.8 GB RSS in 10 s). After: refused after
/// at most 1 MiB + 1 byte, before parsing.
#[test]
fn an_endless_or_oversized_scenario_file_is_refused_before_parsing() {
    let dir = temp_dir("big");
    let (code, err) = refused(&dir, &["simulate", "--scenario", "/dev/zero"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("/dev/zero") && err.contains("larger than the limit of 1048576 bytes"),
        "{err}"
    );
    // One byte over the limit, as a regular file of valid TOML comments: refused the same way.
    let big = "#".repeat(1 << 20) + "\n";
    std::fs::write(dir.join("big.toml"), big).unwrap();
    let (code, err) = refused(&dir, &["simulate", "--scenario", "big.toml"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("big.toml") && err.contains("1048576"), "{err}");
    assert!(!dir.join("out").exists(), "nothing written");
    drop(dir);
}

/// Before: `simulation.duration=1e5` and `simulation.h=1e-9` died with "memory allocation of
/// 36 GB failed" (SIGABRT, exit 134); `h=1e305` hung in the ESO's discretisation.
#[test]
fn runs_beyond_the_sample_and_period_limits_exit_1_naming_the_key() {
    let dir = temp_dir("samples");
    for (sets, key, limit) in [
        (
            &["simulation.duration=1e6"][..],
            "simulation.duration",
            "100000000",
        ),
        (&["simulation.h=1e-9"][..], "simulation.h", "0.000001 s"),
        (
            &["simulation.h=1e305", "simulation.duration=2e305"][..],
            "simulation.h",
            "1 s",
        ),
        (
            &["simulation.substeps=1000000000"][..],
            "simulation.substeps",
            "1000",
        ),
    ] {
        let mut args = vec!["simulate", "-c", "cngftsm"];
        for s in sets {
            args.extend(["--set", s]);
        }
        let (code, err) = refused(&dir, &args);
        assert_eq!(code, Some(1), "{sets:?}: {err}");
        assert!(
            err.contains(key) && err.contains(limit) && err.contains("limit"),
            "{sets:?}: {err}"
        );
    }
    drop(dir);
}

/// Before: `--trials` had no upper bound (and `sweep merge` reserved `trials × controllers`
/// results from a manifest's number).
#[test]
fn sweeps_beyond_the_trial_and_thread_limits_are_refused() {
    let dir = temp_dir("sweep");
    let (code, err) = refused(&dir, &["sweep", "--trials", "1000001"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("--trials 1000001") && err.contains("limit of 1000000"),
        "{err}"
    );
    let (code, err) = refused(&dir, &["sweep", "--trials", "1", "--threads", "100000"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("--threads") && err.contains("1024"), "{err}");
    assert!(!dir.join("out").exists(), "nothing written");
    drop(dir);
}
