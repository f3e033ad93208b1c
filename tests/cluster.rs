//! The cluster recipes of `examples/cluster/` (docs/sweeps.md), run here on a small sweep and
//! compared byte for byte with the unsharded run:
//!
//! - GNU `parallel` (the local stand-in for an engine; scripts/test.sh installs it);
//! - the Slurm job scripts: checked with `bash -n` and for their `#SBATCH` header, then run as
//!   the array tasks Slurm would start (its `SLURM_ARRAY_*` variables set) and the merge job;
//!   `slurm_submit.sh` against a recording `sbatch` (the array, then the merge after it);
//! - HyperQueue: `hq_submit.sh` against a stand-in `hq` that runs a task array as HyperQueue
//!   documents it (HQ_TASK_ID per task), and `hq_local.py` on the real HyperQueue server and
//!   worker that the `hyperqueue` PyPI package embeds (pinned in scripts/python-env.sh).

mod common;

use common::{amsim, assert_same_outputs, ok, printed_table, SMALL_SWEEP};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn script(name: &str) -> PathBuf {
    repo().join("examples/cluster").join(name)
}

/// The arguments of the small sweep after `sweep` (what the recipes pass on to it).
fn sweep_args() -> &'static [&'static str] {
    &SMALL_SWEEP[1..]
}

/// The unsharded small sweep: (directory with `full/`, printed table).
fn reference() -> &'static (PathBuf, String) {
    static R: OnceLock<(PathBuf, String)> = OnceLock::new();
    R.get_or_init(|| {
        let dir = common::temp_dir("cluster", "reference");
        let mut args = SMALL_SWEEP.to_vec();
        args.extend(["--out", "full"]);
        let stdout = ok(&amsim(&dir, &args), "unsharded");
        (common::keep_until_exit(dir), printed_table(&stdout))
    })
}

/// Run `cmd` (a recipe) in `dir` with the amsim binary as `AMSIM`, the array-task variables of
/// the test's own environment removed and `env` set.
fn run_env(mut cmd: Command, dir: &Path, env: &[(&str, String)]) -> Output {
    cmd.current_dir(dir)
        .env("AMSIM", env!("CARGO_BIN_EXE_amsim"))
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("SLURM_ARRAY_TASK_COUNT")
        .env_remove("HQ_TASK_ID")
        .envs(env.iter().map(|(k, v)| (k, v)))
        .output()
        .unwrap_or_else(|e| panic!("{cmd:?}: {e}"))
}

fn run(cmd: Command, dir: &Path) -> Output {
    run_env(cmd, dir, &[])
}

fn bash(script_name: &str, args: &[&str]) -> Command {
    let mut c = Command::new("bash");
    c.arg(script(script_name)).args(args);
    c
}

/// The merged outputs in `merged` (and the merge's printed table in `stdout`) are the
/// unsharded run's.
fn assert_matches_reference(merged: &Path, stdout: &str, what: &str) {
    let (dir, table) = reference();
    assert_same_outputs(merged, &dir.join("full"), what);
    assert!(stdout.contains(table.as_str()), "{what}: table\n{stdout}");
}

#[test]
fn gnu_parallel_recipe_merges_to_the_unsharded_bytes() {
    let have = Command::new("parallel").arg("--version").output();
    assert!(
        have.is_ok_and(|o| o.status.success()),
        "GNU parallel is not installed (scripts/test.sh installs the Debian package `parallel`)"
    );
    let dir = common::temp_dir("cluster", "parallel");
    let mut cmd = bash("parallel_sweep.sh", sweep_args());
    cmd.env("M", "3").env("JOBS", "2");
    let stdout = ok(&run(cmd, &dir), "parallel_sweep.sh");
    assert!(stdout.contains("merged 3 shards"), "{stdout}");
    for k in 0..3 {
        assert!(dir.join(format!("sweep-shards/{k}/shard.json")).is_file());
    }
    assert_matches_reference(&dir.join("sweep-merged"), &stdout, "GNU parallel, 3 shards");
}

/// The `#SBATCH` options of a job script: (name, value) of every `#SBATCH --name[=value]` line
/// before the first command (sbatch reads no directive after it), checked to be well-formed.
fn sbatch_directives(path: &Path) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert!(
        lines.next().unwrap().starts_with("#!"),
        "{path:?}: no shebang"
    );
    let mut dirs = Vec::new();
    let mut after_command = false;
    for l in lines {
        let t = l.trim();
        if let Some(opt) = t.strip_prefix("#SBATCH") {
            assert!(
                !after_command,
                "{path:?}: `{l}` comes after a command; sbatch would ignore it"
            );
            let opt = opt.trim();
            let body = opt
                .strip_prefix("--")
                .unwrap_or_else(|| panic!("{path:?}: `{l}` is not `#SBATCH --option[=value]`"));
            let (name, value) = body.split_once('=').unwrap_or((body, ""));
            assert!(
                !name.is_empty()
                    && name.chars().all(|c| c.is_ascii_lowercase() || c == '-')
                    && !value.contains(char::is_whitespace),
                "{path:?}: malformed directive `{l}`"
            );
            dirs.push((name.to_string(), value.to_string()));
        } else if !t.is_empty() && !t.starts_with('#') {
            after_command = true;
        }
    }
    dirs
}

fn directive<'a>(dirs: &'a [(String, String)], name: &str) -> Option<&'a str> {
    dirs.iter()
        .find(|(n, _)| n == name)
        .map(|(_, v)| v.as_str())
}

#[test]
fn slurm_scripts_parse_and_run_as_the_array_tasks_and_merge_job() {
    // Syntax of every recipe script.
    for e in std::fs::read_dir(repo().join("examples/cluster")).unwrap() {
        let p = e.unwrap().path();
        if matches!(
            p.extension().and_then(|e| e.to_str()),
            Some("sh" | "sbatch")
        ) {
            let out = Command::new("bash").arg("-n").arg(&p).output().unwrap();
            assert!(
                out.status.success(),
                "bash -n {p:?}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
    }
    // The #SBATCH headers (sbatch options known to Slurm, values in their formats).
    let known = [
        "job-name",
        "array",
        "ntasks",
        "cpus-per-task",
        "time",
        "output",
    ];
    let shard = sbatch_directives(&script("slurm_shard.sbatch"));
    let merge = sbatch_directives(&script("slurm_merge.sbatch"));
    for (name, value) in shard.iter().chain(&merge) {
        assert!(
            known.contains(&name.as_str()),
            "unexpected #SBATCH --{name}"
        );
        assert!(!value.is_empty(), "#SBATCH --{name} without a value");
    }
    assert_eq!(directive(&shard, "array"), Some("0-63"));
    assert_eq!(directive(&merge, "array"), None);
    for d in [&shard, &merge] {
        let time = directive(d, "time").unwrap();
        let parts: Vec<&str> = time.split(':').collect();
        assert!(
            parts.len() == 3 && parts.iter().all(|p| p.parse::<u32>().is_ok()),
            "--time={time}"
        );
        assert!(directive(d, "cpus-per-task")
            .unwrap()
            .parse::<u32>()
            .is_ok());
    }
    // Per-task logs: %A (array job) and %a (task index) keep the tasks' logs apart.
    let log = directive(&shard, "output").unwrap();
    assert!(log.contains("%A") && log.contains("%a"), "{log}");

    // The job scripts as Slurm runs them: 4 array tasks, then the merge.
    let dir = common::temp_dir("cluster", "slurm");
    for k in 0..4 {
        let env = [
            ("SLURM_ARRAY_TASK_ID", k.to_string()),
            ("SLURM_ARRAY_TASK_COUNT", "4".to_string()),
            ("SLURM_CPUS_PER_TASK", "1".to_string()),
        ];
        let out = run_env(bash("slurm_shard.sbatch", sweep_args()), &dir, &env);
        let stdout = ok(&out, &format!("array task {k}"));
        assert!(stdout.contains(&format!("shard {k}/4: trials")), "{stdout}");
    }
    let stdout = ok(&run(bash("slurm_merge.sbatch", &[]), &dir), "slurm_merge");
    assert_matches_reference(&dir.join("sweep-merged"), &stdout, "Slurm, 4 array tasks");
    // Outside an array job the shard script refuses to run.
    let out = run(bash("slurm_shard.sbatch", sweep_args()), &dir);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a Slurm array task"));
}

/// A directory holding an executable `name` with the shell `body`, to put first on PATH.
fn stand_in(dir: &Path, name: &str, body: &str) -> PathBuf {
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let p = bin.join(name);
    std::fs::write(
        &p,
        format!("#!/usr/bin/env bash\nset -euo pipefail\n{body}"),
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    bin
}

fn with_path(cmd: &mut Command, bin: &Path) {
    let path = std::env::var("PATH").unwrap_or_default();
    cmd.env("PATH", format!("{}:{path}", bin.display()));
}

#[test]
fn slurm_submit_queues_the_array_then_the_merge_after_it() {
    let dir = common::temp_dir("cluster", "sbatch");
    // A recording sbatch: one line of arguments per call; job ids 4242 (with a cluster name,
    // as --parsable prints on federated clusters) and 4243.
    let bin = stand_in(
        &dir,
        "sbatch",
        r#"printf '%s\n' "$*" >>"$SBATCH_LOG"
n=$(wc -l <"$SBATCH_LOG")
if [ "$n" = 1 ]; then echo "4242;cluster0"; else echo 4243; fi
"#,
    );
    let mut cmd = bash("slurm_submit.sh", &["--trials", "12800", "--seed", "3"]);
    with_path(&mut cmd, &bin);
    cmd.env("SBATCH_LOG", dir.join("sbatch.log"));
    let stdout = ok(&run(cmd, &dir), "slurm_submit.sh");
    let log = std::fs::read_to_string(dir.join("sbatch.log")).unwrap();
    let calls: Vec<&str> = log.lines().collect();
    assert_eq!(calls.len(), 2, "{log}");
    assert_eq!(
        calls[0],
        format!(
            "--parsable --array=0-63 {} --trials 12800 --seed 3",
            script("slurm_shard.sbatch").display()
        )
    );
    assert_eq!(
        calls[1],
        format!(
            "--parsable --dependency=afterok:4242 {}",
            script("slurm_merge.sbatch").display()
        )
    );
    assert!(
        stdout.contains("job array 4242") && stdout.contains("job 4243"),
        "{stdout}"
    );
}

#[test]
fn hyperqueue_cli_recipe_runs_under_a_stand_in_hq() {
    let dir = common::temp_dir("cluster", "hq-cli");
    // What `hq submit --wait --array A-B --cpus N -- PROGRAM ARGS...` does, on one machine:
    // run PROGRAM once per task id with HQ_TASK_ID set, fail if a task failed.
    let bin = stand_in(
        &dir,
        "hq",
        r#"[ "$1" = submit ] || { echo "stand-in hq: only submit" >&2; exit 2; }
shift
ids=
while [ "$1" != -- ]; do
  case "$1" in
    --wait) ;;
    --array) ids="$2"; shift ;;
    --cpus) shift ;;
    *) echo "stand-in hq: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
shift
for id in $(seq "${ids%-*}" "${ids#*-}"); do HQ_JOB_ID=1 HQ_TASK_ID=$id "$@"; done
"#,
    );
    let mut cmd = bash("hq_submit.sh", sweep_args());
    with_path(&mut cmd, &bin);
    cmd.env("M", "3").env("CPUS", "1");
    let stdout = ok(&run(cmd, &dir), "hq_submit.sh");
    assert_matches_reference(&dir.join("sweep-merged"), &stdout, "hq_submit.sh, 3 tasks");
}

/// The Python of the project's pinned venv (scripts/python-env.sh makes it when missing).
fn venv_python() -> PathBuf {
    let py = repo().join(".venv/bin/python");
    let have_hq = py.is_file()
        && Command::new(&py)
            .args(["-c", "import hyperqueue"])
            .output()
            .is_ok_and(|o| o.status.success());
    if !have_hq {
        let status = Command::new("bash")
            .arg(repo().join("scripts/python-env.sh"))
            .status()
            .expect("running scripts/python-env.sh");
        assert!(status.success(), "scripts/python-env.sh failed");
    }
    py
}

#[test]
fn hyperqueue_python_api_runs_the_sweep_on_its_embedded_local_cluster() {
    let dir = common::temp_dir("cluster", "hq-python");
    let mut cmd = Command::new(venv_python());
    cmd.arg(script("hq_local.py"))
        .args(["--amsim", env!("CARGO_BIN_EXE_amsim")])
        .args(["--shards", "3", "--cores", "2", "--work", "work", "--"])
        .args(sweep_args());
    let stdout = ok(&run(cmd, &dir), "hq_local.py");
    for k in 0..3 {
        let m: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join(format!("work/shards/{k}/shard.json"))).unwrap(),
        )
        .unwrap();
        // The shard index came from HyperQueue's HQ_TASK_ID through --shard auto/3.
        assert_eq!(m["shard"]["index"], k);
        assert!(m["command_line"]
            .as_array()
            .unwrap()
            .iter()
            .any(|a| a == "auto/3"));
    }
    assert_matches_reference(
        &dir.join("work/merged"),
        &stdout,
        "HyperQueue local cluster",
    );
}
