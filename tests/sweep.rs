//! `amsim sweep` end to end: a tiny sweep writes a well-formed `sweep.csv` (drawn factors in
//! their ranges, plausible metrics), a `summary.csv` consistent with it, the plots, and the
//! same seed reproduces the same files. Sharded (`--shard K/M`, `auto/M`) and merged sweeps give
//! the unsharded run's bytes; the merge refuses shards that are not one complete sweep.
//! Wall-clock time is not asserted (shared machine).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

mod common;

use common::{amsim, amsim_env, ok, printed_table};

fn temp_dir(name: &str) -> common::Scratch {
    common::temp_dir("sweep", name)
}

fn table(text: &str) -> Vec<HashMap<String, String>> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), header.len(), "{l}");
            header
                .iter()
                .zip(cells)
                .map(|(h, c)| (h.to_string(), c.to_string()))
                .collect()
        })
        .collect()
}

fn num(row: &HashMap<String, String>, key: &str) -> f64 {
    let v = &row[key];
    match v.as_str() {
        "inf" => f64::INFINITY,
        _ => v.parse().unwrap_or_else(|_| panic!("{key} = {v}")),
    }
}

const ARGS: &[&str] = &[
    "sweep",
    "--trials",
    "3",
    "--seed",
    "42",
    "--controllers",
    "cngftsm,cpid",
    "--set",
    "simulation.duration=22",
    "--threads",
    "2",
];

#[test]
fn a_tiny_sweep_writes_well_formed_plausible_outputs_and_reproduces() {
    let dir = temp_dir("tiny");
    let mut args = ARGS.to_vec();
    args.extend(["--out", "a"]);
    let out = amsim(&dir, &args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("CNGFTSM") && stdout.contains("CPID"),
        "{stdout}"
    );
    assert!(
        stdout.contains("6 runs (3 trials x 2 controllers)"),
        "{stdout}"
    );

    let a = dir.join("a");
    let sweep = std::fs::read_to_string(a.join("sweep.csv")).unwrap();
    let rows = table(&sweep);
    assert_eq!(rows.len(), 6);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(num(r, "trial") as usize, i / 2);
        assert_eq!(r["controller"], ["cngftsm", "cpid"][i % 2]);
        assert!((0.8..=1.2).contains(&num(r, "disturbance_factor")));
        assert!((0.95..=1.05).contains(&num(r, "mass_factor")));
        assert!((0.8..=1.2).contains(&num(r, "inertia_factor")));
        assert_eq!(num(r, "attitude_noise_bound"), 0.03);
        for k in [
            "rho_approach",
            "rho_tracking",
            "rho_stable",
            "position_error",
            "force_error",
        ] {
            assert!(num(r, k) >= 0.0, "{k}");
        }
        let success = r["success"] == "true";
        let diverged = r["diverged"] == "true";
        assert!(!(success && diverged));
        if success {
            assert!(num(r, "rho_stable") <= 0.1 && r["force_in_band"] == "true");
        }
        if !diverged {
            // position_error is max y–z error = ρ·L over the same window.
            assert!((num(r, "position_error") - 0.2 * num(r, "rho_stable")).abs() < 1e-12);
        }
    }
    // Both controllers fly the same conditions in a trial.
    assert_eq!(rows[0]["mass_factor"], rows[1]["mass_factor"]);
    assert_eq!(rows[0]["noise_seed"], rows[1]["noise_seed"]);
    assert_ne!(rows[0]["mass_factor"], rows[2]["mass_factor"]);
    // CNGFTSM holds y–z within centimetres in these mild conditions (the paper's claim).
    assert!(rows
        .iter()
        .filter(|r| r["controller"] == "cngftsm")
        .any(|r| num(r, "position_error") < 0.02));

    // A row is reproduced in-process from its printed values.
    let r = &rows[0];
    let over: Vec<String> = [
        ("mismatch.disturbance", "disturbance_factor"),
        ("mismatch.mass", "mass_factor"),
        ("mismatch.inertia", "inertia_factor"),
        ("sensors.seed", "noise_seed"),
        ("sensors.attitude_bound", "attitude_noise_bound"),
        ("sensors.position_sigma", "position_noise_sigma"),
    ]
    .iter()
    .map(|(k, c)| format!("{k}={}", r[*c]))
    .chain([
        "sensors.attitude=uniform".to_string(),
        "simulation.duration=22".to_string(),
    ])
    .collect();
    let sc =
        amsim_controller::Scenario::parse(amsim_controller::scenario::PAPER_TOML, "paper", &over)
            .unwrap();
    let stats = amsim::sweep::run_one(&sc, amsim_controller::ControllerKind::Cngftsm);
    assert_eq!(format!("{}", stats.force_error), r["force_error"]);
    assert_eq!(format!("{}", stats.position_error), r["position_error"]);
    assert_eq!(stats.success().to_string(), r["success"]);

    let summary = table(&std::fs::read_to_string(a.join("summary.csv")).unwrap());
    assert_eq!(summary.len(), 2);
    for s in &summary {
        let mine: Vec<_> = rows
            .iter()
            .filter(|r| r["controller"] == s["controller"])
            .collect();
        assert_eq!(num(s, "trials") as usize, mine.len());
        let ok = mine.iter().filter(|r| r["success"] == "true").count();
        assert_eq!(num(s, "successes") as usize, ok);
        assert_eq!(num(s, "success_rate"), ok as f64 / 3.0);
        let max = mine
            .iter()
            .map(|r| num(r, "force_error"))
            .fold(0.0, f64::max);
        assert_eq!(num(s, "force_error_max"), max);
        assert!(num(s, "force_error_p50") <= num(s, "force_error_p90"));
    }
    for png in ["success.png", "errors_vs_factors.png"] {
        let bytes = std::fs::read(a.join(png)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 5000, "{png}");
    }

    // Same seed: the same files; another seed: other draws.
    let mut again = ARGS.to_vec();
    again.extend(["--out", "b"]);
    assert!(amsim(&dir, &again).status.success());
    for f in ["sweep.csv", "summary.csv"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(dir.join("b").join(f)).unwrap(),
            "{f}"
        );
    }
    let mut other: Vec<&str> = ARGS
        .iter()
        .map(|a| if *a == "42" { "43" } else { a })
        .collect();
    other.extend(["--out", "c"]);
    assert!(amsim(&dir, &other).status.success());
    assert_ne!(
        sweep,
        std::fs::read_to_string(dir.join("c/sweep.csv")).unwrap()
    );
}

#[test]
fn bad_sweep_arguments_are_rejected() {
    let dir = temp_dir("bad");
    for args in [
        &["sweep", "--trials", "0"][..],
        &["sweep", "--mass", "1.2:0.8"],
        &["sweep", "--controllers", "pid"],
        &["sweep", "--set", "mismatch.mass=0"],
        &["sweep", "--set", "simulation.duration=15"],
    ] {
        let out = amsim(&dir, args);
        assert!(!out.status.success(), "{args:?} accepted");
        assert!(!String::from_utf8_lossy(&out.stderr).is_empty());
    }
}

/// The small sweep of the sharding tests (see [`common::SMALL_SWEEP`]).
const SMALL: &[&str] = common::SMALL_SWEEP;
const SAME: [&str; 5] = common::SAME_OUTPUTS;

/// Run shard `k/m` of [`SMALL`] (one thread) into `dir/name`.
fn shard(dir: &Path, k: usize, m: usize, name: &str) {
    let spec = format!("{k}/{m}");
    let mut args = SMALL.to_vec();
    args.extend(["--threads", "1", "--shard", &spec, "--out", name]);
    let stdout = ok(&amsim(dir, &args), &spec);
    assert!(
        stdout.contains(&format!("shard {spec}: trials")),
        "{stdout}"
    );
}

/// The unsharded [`SMALL`] sweep (two threads) and its three shards, made once per test binary:
/// (directory, printed table). `dir/full` is the sweep, `dir/s3/K` shard K of 3.
fn fixture() -> &'static (PathBuf, String) {
    static F: OnceLock<(PathBuf, String)> = OnceLock::new();
    F.get_or_init(|| {
        let dir = temp_dir("sharded");
        let mut args = SMALL.to_vec();
        args.extend(["--threads", "2", "--out", "full"]);
        let stdout = ok(&amsim(&dir, &args), "unsharded");
        let rows = std::fs::read_to_string(dir.join("full/sweep.csv")).unwrap();
        assert!(
            rows.contains(",true,") && rows.contains(",inf,"),
            "the fixture should hold diverged runs:\n{rows}"
        );
        for k in 0..3 {
            shard(&dir, k, 3, &format!("s3/{k}"));
        }
        (common::keep_until_exit(dir), printed_table(&stdout))
    })
}

fn sha256sum(path: &Path) -> String {
    let out = std::process::Command::new("sha256sum")
        .arg(path)
        .output()
        .expect("sha256sum (coreutils) runs");
    String::from_utf8_lossy(&out.stdout)
        .split_whitespace()
        .next()
        .unwrap()
        .to_string()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn sharded_and_merged_sweeps_are_the_unsharded_run_byte_for_byte() {
    let (dir, printed) = fixture();
    let full = std::fs::read_to_string(dir.join("full/sweep.csv")).unwrap();
    let full_rows: Vec<&str> = full.lines().collect();
    for m in [3usize, 4] {
        if m == 4 {
            for k in 0..4 {
                shard(dir, k, 4, &format!("s4/{k}"));
            }
        }
        let mut total_steps = 0;
        for k in 0..m {
            let sd = dir.join(format!("s{m}/{k}"));
            // Shard k of m holds trials floor(k·10/m) .. floor((k+1)·10/m), verbatim.
            let (a, b) = (k * 10 / m, (k + 1) * 10 / m);
            let part = std::fs::read_to_string(sd.join("sweep.csv")).unwrap();
            let want: Vec<&str> = std::iter::once(full_rows[0])
                .chain(full_rows[1 + 2 * a..1 + 2 * b].iter().copied())
                .collect();
            assert_eq!(part.lines().collect::<Vec<_>>(), want, "shard {k}/{m}");
            // No summary.csv or plots in a shard.
            assert!(!sd.join("summary.csv").exists() && !sd.join("success.png").exists());

            let man = json(&sd.join("shard.json"));
            assert_eq!(man["shard"]["index"], k);
            assert_eq!(man["shard"]["count"], m);
            assert_eq!(man["trial_indices"]["start"], a);
            assert_eq!(man["trial_indices"]["end"], b);
            assert_eq!(man["trials"], 10);
            assert_eq!(man["seed"], 5);
            assert_eq!(man["controllers"], serde_json::json!(["cngftsm", "ibc"]));
            assert_eq!(man["disturbance"], serde_json::json!([0.9, 1.6]));
            assert_eq!(man["amsim_version"], env!("CARGO_PKG_VERSION"));
            assert_eq!(
                man["build"]["binary_sha256"],
                sha256sum(Path::new(env!("CARGO_BIN_EXE_amsim")))
            );
            assert_eq!(
                man["scenario_sha256"],
                sha256sum(&dir.join("full/scenario.toml"))
            );
            assert_eq!(man["sweep_csv_sha256"], sha256sum(&sd.join("sweep.csv")));
            assert!(man["command_line"]
                .as_array()
                .unwrap()
                .iter()
                .any(|a| a == &format!("{k}/{m}")));
            assert!(!man["host"]["cpu_model"].as_str().unwrap().is_empty());
            if cfg!(all(
                target_arch = "x86_64",
                target_os = "linux",
                target_env = "gnu"
            )) {
                assert_eq!(man["build"]["target"], "x86_64-unknown-linux-gnu");
            }

            // summary.json: runs and steps of this shard. A run that completes flies
            // 3 s / 1 ms + 1 = 3001 samples; one that diverged at t flew the samples up to
            // t / h (a state that became non-finite integrating past the sample before) or
            // t / h + 1 (a non-finite command at t itself).
            let rate = json(&sd.join("summary.json"));
            let rows = table(&part);
            let (mut lo, mut hi) = (0u64, 0u64);
            for r in &rows {
                match r["diverged_at"].as_str() {
                    "" => (lo, hi) = (lo + 3001, hi + 3001),
                    t => {
                        let k = (t.parse::<f64>().unwrap() / 0.001).round() as u64;
                        (lo, hi) = (lo + k, hi + k + 1);
                    }
                }
            }
            let steps = rate["steps"].as_u64().unwrap();
            assert!(
                (lo..=hi).contains(&steps),
                "{steps} steps, expected {lo}..={hi}"
            );
            assert_eq!(rate["runs"], rows.len());
            assert_eq!(rate["threads"], 1);
            let per_s = rate["steps_per_s"].as_f64().unwrap();
            assert!(per_s > 0.0);
            assert_eq!(rate["steps_per_s_per_core"].as_f64().unwrap(), per_s);
            total_steps += steps;
        }
        // Merge in another order than the shards' indices.
        let out = format!("m{m}");
        let mut args = vec!["sweep".to_string(), "merge".to_string()];
        args.extend((0..m).rev().map(|k| format!("s{m}/{k}")));
        args.extend(["--out".to_string(), out.clone()]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let stdout = ok(&amsim(dir, &args), "merge");
        assert_eq!(
            &printed_table(&stdout),
            printed,
            "printed table, {m} shards"
        );
        assert!(
            stdout.contains(&format!(
                "merged {m} shards: 20 runs (10 trials x 2 controllers)"
            )),
            "{stdout}"
        );
        for f in SAME {
            assert!(
                std::fs::read(dir.join(&out).join(f)).unwrap()
                    == std::fs::read(dir.join("full").join(f)).unwrap(),
                "{f} of {m} merged shards differs from the unsharded run's"
            );
        }
        let merged = json(&dir.join(&out).join("summary.json"));
        assert_eq!(merged["shards"], m);
        assert_eq!(merged["runs"], 20);
        assert_eq!(merged["steps"], total_steps);
        assert_eq!(
            merged["steps"],
            json(&dir.join("full/summary.json"))["steps"]
        );
    }
    // Both runs are deterministic PNGs (the same pixels give the same bytes): a second
    // unsharded run is compared too.
    let mut again = SMALL.to_vec();
    again.extend(["--threads", "1", "--out", "full-again"]);
    ok(&amsim(dir, &again), "unsharded again");
    for f in SAME {
        assert!(
            std::fs::read(dir.join("full-again").join(f)).unwrap()
                == std::fs::read(dir.join("full").join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn auto_shards_take_their_index_from_slurm_or_hyperqueue() {
    let (dir, _) = fixture();
    let sub = dir.join("auto");
    std::fs::create_dir_all(&sub).unwrap();
    let run = |env: &[(&str, &str)], out: &str| {
        let mut args = SMALL.to_vec();
        args.extend(["--threads", "1", "--shard", "auto/3", "--out", out]);
        amsim_env(&sub, &args, env)
    };
    for (var, k) in [("SLURM_ARRAY_TASK_ID", "1"), ("HQ_TASK_ID", "2")] {
        ok(&run(&[(var, k)], var), var);
        assert_eq!(
            std::fs::read(sub.join(var).join("sweep.csv")).unwrap(),
            std::fs::read(dir.join(format!("s3/{k}/sweep.csv"))).unwrap(),
            "{var}={k}"
        );
        assert_eq!(
            json(&sub.join(var).join("shard.json"))["shard"]["index"],
            k.parse::<u64>().unwrap()
        );
    }
    for (env, needle) in [
        (&[][..], "neither SLURM_ARRAY_TASK_ID nor HQ_TASK_ID is set"),
        (
            &[("SLURM_ARRAY_TASK_ID", "3")][..],
            "SLURM_ARRAY_TASK_ID = 3 is out of range 0..3",
        ),
        (&[("HQ_TASK_ID", "one")][..], "HQ_TASK_ID = `one`"),
    ] {
        let out = run(env, "bad");
        assert!(!out.status.success(), "{env:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{env:?}: {err}");
    }
    assert!(!sub.join("bad").exists(), "a rejected shard writes nothing");
    // More shards than trials.
    let mut args = SMALL.to_vec();
    args.extend(["--shard", "3/11", "--out", "bad"]);
    let out = amsim(&sub, &args);
    assert!(String::from_utf8_lossy(&out.stderr).contains("at most 10 shards"));
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

#[test]
fn merge_refuses_shards_that_are_not_one_complete_sweep() {
    let (dir, _) = fixture();
    let work = dir.join("refuse");
    for k in 0..3 {
        copy_dir(&dir.join(format!("s3/{k}")), &work.join(k.to_string()));
    }
    copy_dir(&dir.join("s3/1"), &work.join("1-again"));
    // Shard 1 of the same sweep with another seed (SMALL's only "5" is its seed).
    let mut a: Vec<&str> = SMALL
        .iter()
        .map(|a| if *a == "5" { "6" } else { a })
        .collect();
    a.extend(["--threads", "1", "--shard", "1/3", "--out", "seed6"]);
    ok(&amsim(&work, &a), "seed 6 shard");
    // Shard 2 with another noise setting in its manifest, shard 0 with an edited row.
    copy_dir(&work.join("2"), &work.join("noise"));
    let man = std::fs::read_to_string(work.join("noise/shard.json")).unwrap();
    std::fs::write(
        work.join("noise/shard.json"),
        man.replace(
            "\"position_noise_sigma\": 0.005",
            "\"position_noise_sigma\": 0.01",
        ),
    )
    .unwrap();
    copy_dir(&work.join("0"), &work.join("edited"));
    let csv = std::fs::read_to_string(work.join("edited/sweep.csv")).unwrap();
    let line = csv.lines().nth(1).unwrap();
    let changed = line.replacen(",0.", ",1.", 1);
    assert_ne!(changed, line);
    std::fs::write(
        work.join("edited/sweep.csv"),
        csv.replacen(line, &changed, 1),
    )
    .unwrap();
    std::fs::create_dir_all(work.join("empty")).unwrap();

    let merge = |dirs: &[&str], out: &str| {
        let mut args = vec!["sweep", "merge"];
        args.extend(dirs);
        args.extend(["--out", out]);
        let o = amsim(&work, &args);
        assert!(!o.status.success(), "{dirs:?} merged");
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let e = merge(&["0", "2"], "m");
    assert!(e.contains("1 of 3 shards missing: 1"), "{e}");
    let e = merge(&["0", "1", "2", "1-again"], "m");
    assert!(e.contains("shard 1/3 is given twice: 1 and 1-again"), "{e}");
    let e = merge(&["0", "seed6", "2"], "m");
    assert!(
        e.contains("seed6/shard.json: seed is 6, but 0/shard.json has 5"),
        "{e}"
    );
    let e = merge(&["0", "1", "noise"], "m");
    assert!(
        e.contains("noise/shard.json: position_noise_sigma is 0.01"),
        "{e}"
    );
    let e = merge(&["edited", "1", "2"], "m");
    assert!(
        e.contains("edited/sweep.csv: its SHA-256 is not the sweep_csv_sha256"),
        "{e}"
    );
    let e = merge(&["0", "1", "empty"], "m");
    assert!(e.contains("empty/shard.json: cannot read"), "{e}");
    let e = merge(&["0", "1", "2"], "1");
    assert!(e.contains("--out 1 is the shard directory 1"), "{e}");
    assert!(!work.join("m").exists(), "a refused merge writes nothing");
    // An --out that a live process holds is refused with its pid, after every check passed.
    std::fs::create_dir_all(work.join("held")).unwrap();
    let mut holder = std::process::Command::new("sleep")
        .arg("60")
        .spawn()
        .unwrap();
    std::fs::write(work.join("held/.amsim.lock"), format!("{}\n", holder.id())).unwrap();
    let e = merge(&["0", "1", "2"], "held");
    assert!(e.contains(&format!("pid {}", holder.id())), "{e}");
    holder.kill().unwrap();
    holder.wait().unwrap();
    let mut held: Vec<_> = std::fs::read_dir(work.join("held"))
        .unwrap()
        .flatten()
        .collect();
    held.retain(|e| e.file_name() != ".amsim.lock");
    assert!(held.is_empty(), "a refused merge wrote into a held --out");
    // A shard run by another build is merged, with a warning naming it.
    copy_dir(&work.join("2"), &work.join("other-build"));
    let man = std::fs::read_to_string(work.join("other-build/shard.json")).unwrap();
    let hash = sha256sum(Path::new(env!("CARGO_BIN_EXE_amsim")));
    std::fs::write(
        work.join("other-build/shard.json"),
        man.replace(&hash, &"0".repeat(64)),
    )
    .unwrap();
    let o = amsim(
        &work,
        &[
            "sweep",
            "merge",
            "0",
            "1",
            "other-build",
            "--out",
            "m-other",
        ],
    );
    ok(&o, "merge of another build's shard");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("1 of 3 shards ran on another build") && err.contains("other-build"),
        "{err}"
    );
    // The untouched shards still merge.
    ok(
        &amsim(&work, &["sweep", "merge", "2", "0", "1", "--out", "m"]),
        "merge",
    );
}
