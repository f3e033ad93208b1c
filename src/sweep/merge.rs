//! `amsim sweep merge DIR... --out DIR`: combine the shards of one sweep into the outputs of the
//! unsharded run.
//!
//! Checks, each failure naming the directory (and the field or line): every directory holds a
//! shard manifest; the fields of [`ShardManifest::identity`] (version, scenario hash, seed,
//! trials, controllers, ranges, noise, shard count) agree; each shard's trial indices are its
//! block; every shard 0..M-1 is there exactly once; each `scenario.toml` and `sweep.csv` has
//! its recorded hash; each `sweep.csv` holds exactly its trials × controllers in order, with the draws of the
//! sweep's seed, and parses back to the same text ([`super::read`]). Then it writes the
//! complete outputs through [`outputs::write_complete`] — the function the unsharded run uses —
//! from the rows in trial order, so `sweep.csv`, `summary.csv` (percentiles recomputed from all
//! rows, not combined from per-shard statistics), the table and the plots are the same bytes.
//! Different binaries or targets across shards are warned about, not refused (the same source
//! gives the same bits; MODEL.md says on which targets).

use super::manifest::ShardManifest;
use super::read::parse_sweep_csv;
use super::shard::Shard;
use super::throughput::{MergedThroughput, Throughput};
use super::{outputs, provenance, SweepConfig, TrialResult};
use amsim_controller::limits::MAX_SCENARIO_BYTES;
use amsim_controller::ControllerKind;
use anyhow::{anyhow, bail, Context, Result};
use clap::Args;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `amsim sweep merge`.
#[derive(Args, Clone, Debug)]
pub struct MergeCmd {
    /// Shard directories (written by `amsim sweep --shard K/M`), all M shards of one sweep, in
    /// any order (e.g. shards/*).
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Output directory of the merged sweep (not one of the shard directories).
    #[arg(long, short)]
    pub out: PathBuf,
}

/// One shard as read from its directory.
struct Part {
    dir: PathBuf,
    manifest: ShardManifest,
}

/// Run the merge: check, write the outputs, print the table.
pub fn run(cmd: &MergeCmd) -> Result<ExitCode> {
    let started = std::time::Instant::now();
    let merged = merge(&cmd.dirs, &cmd.out)?;
    let rate = MergedThroughput::new(&merged.throughputs, started.elapsed().as_secs_f64());
    rate.write(&cmd.out).with_context(|| {
        format!(
            "cannot write {}",
            cmd.out.join(super::throughput::FILE).display()
        )
    })?;
    print!("{}", merged.table);
    println!(
        "merged {} shards: {} runs ({} trials x {} controllers) in {:.2} s; outputs written to {}",
        merged.throughputs.len(),
        merged.runs,
        merged.trials,
        merged.controllers,
        rate.merge_s,
        cmd.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// What [`merge`] did.
pub struct Merged {
    /// The summary table (as the unsharded run prints it).
    pub table: String,
    /// Each shard's throughput, in shard order.
    pub throughputs: Vec<Throughput>,
    /// Runs merged.
    pub runs: usize,
    /// Trials of the sweep.
    pub trials: usize,
    /// Controllers of the sweep.
    pub controllers: usize,
    /// `out`, held for this process until the merge's last file (throughput.json) is written.
    pub lock: crate::atomic::OutLock,
}

/// Check the shard directories `dirs` and write the merged outputs into `out` (created and
/// locked only once every check has passed: a refused merge writes nothing).
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<Merged> {
    if dirs.is_empty() {
        bail!("no shard directories given");
    }
    refuse_shard_as_output(dirs, out)?;
    let mut parts = Vec::with_capacity(dirs.len());
    for dir in dirs {
        let manifest = ShardManifest::read(dir).map_err(anyhow::Error::msg)?;
        parts.push(Part {
            dir: dir.clone(),
            manifest,
        });
    }
    check_one_sweep(&parts)?;
    let parts = order_and_check_coverage(parts)?;
    warn_on_mixed_builds(&parts);

    let first = &parts[0].manifest;
    let cfg = first.config();
    let kinds = first.kinds().map_err(|name| {
        anyhow!(
            "{}: controller `{name}` is unknown to this amsim",
            parts[0].dir.join(super::manifest::FILE).display()
        )
    })?;
    // Read and check the shards on all cores (the rows' parsing dominates); errors are
    // reported for the first failing shard in shard order.
    let loaded = on_threads(parts.len(), |i| load(&parts[i], &cfg, &kinds));
    let mut results: Vec<TrialResult> = Vec::with_capacity(cfg.trials * kinds.len());
    let mut csv = String::new();
    let mut throughputs = Vec::with_capacity(parts.len());
    let mut scenario = None;
    for l in loaded {
        let l = l?;
        if csv.is_empty() {
            csv.push_str(l.csv.lines().next().unwrap_or_default());
            csv.push('\n');
        }
        // Each shard's text is the rendering of its rows (checked by `parse_sweep_csv`), and
        // a row renders alone: the rows in shard order are the unsharded sweep.csv.
        csv.push_str(l.csv.split_once('\n').map_or("", |(_, rows)| rows));
        results.extend(l.rows);
        throughputs.push(l.throughput);
        scenario.get_or_insert(l.scenario);
    }
    let scenario = scenario.unwrap_or_default();
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create output directory {}", out.display()))?;
    let lock = crate::atomic::OutLock::acquire(out)?;
    let table = outputs::write_complete(out, &cfg, &kinds, &scenario, &results, &csv)?;
    Ok(Merged {
        table,
        throughputs,
        runs: results.len(),
        trials: cfg.trials,
        controllers: kinds.len(),
        lock,
    })
}

/// A shard's files, read and checked.
struct Loaded {
    scenario: String,
    csv: String,
    rows: Vec<TrialResult>,
    throughput: Throughput,
}

/// Read shard `p`'s files and check them against its manifest and the sweep `cfg` × `kinds`.
fn load(p: &Part, cfg: &SweepConfig, kinds: &[ControllerKind]) -> Result<Loaded> {
    let toml_path = p.dir.join("scenario.toml");
    let scenario = crate::scenario_source::read_limited(&toml_path, MAX_SCENARIO_BYTES)
        .with_context(|| format!("cannot read {}", toml_path.display()))?;
    if provenance::sha256_hex(scenario.as_bytes()) != p.manifest.scenario_sha256 {
        bail!(
            "{}: its SHA-256 is not the scenario_sha256 of {} (the file was changed after the \
             shard ran)",
            toml_path.display(),
            p.dir.join(super::manifest::FILE).display()
        );
    }
    let csv_path = p.dir.join("sweep.csv");
    let csv = std::fs::read_to_string(&csv_path)
        .with_context(|| format!("cannot read {}", csv_path.display()))?;
    if provenance::sha256_hex(csv.as_bytes()) != p.manifest.sweep_csv_sha256 {
        bail!(
            "{}: its SHA-256 is not the sweep_csv_sha256 of {} (rows changed, lost or \
             unfinished after the shard ran)",
            csv_path.display(),
            p.dir.join(super::manifest::FILE).display()
        );
    }
    let rows =
        parse_sweep_csv(&csv, cfg, &csv_path.display().to_string()).map_err(anyhow::Error::msg)?;
    let t = p.manifest.trial_indices;
    let expected = (t.end - t.start) * kinds.len();
    if rows.len() != expected {
        bail!(
            "{}: {} rows, but trials {}..{} x {} controllers are {expected} (an unfinished or \
             truncated shard?)",
            csv_path.display(),
            rows.len(),
            t.start,
            t.end,
            kinds.len()
        );
    }
    for (j, r) in rows.iter().enumerate() {
        let (trial, kind) = (t.start + j / kinds.len(), kinds[j % kinds.len()]);
        if r.trial.index != trial || r.kind != kind {
            bail!(
                "{} line {}: trial {} {}, expected trial {trial} {} (rows out of order, or of \
                 another shard)",
                csv_path.display(),
                j + 2,
                r.trial.index,
                r.kind.name(),
                kind.name()
            );
        }
    }
    let throughput = Throughput::read(&p.dir).map_err(anyhow::Error::msg)?;
    Ok(Loaded {
        scenario,
        csv,
        rows,
        throughput,
    })
}

/// `f(0..n)` on one thread per available core; the results in index order.
fn on_threads<T: Send>(n: usize, f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let threads = super::resolve_threads(0).min(n).max(1);
    let mut slots: Vec<Option<T>> = (0..n).map(|_| None).collect();
    std::thread::scope(|s| {
        let f = &f;
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                s.spawn(move || {
                    (t..n)
                        .step_by(threads)
                        .map(|i| (i, f(i)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            match h.join() {
                Ok(done) => done.into_iter().for_each(|(i, v)| slots[i] = Some(v)),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        }
    });
    slots.into_iter().flatten().collect()
}

fn refuse_shard_as_output(dirs: &[PathBuf], out: &Path) -> Result<()> {
    let Ok(out_c) = out.canonicalize() else {
        return Ok(()); // does not exist yet: cannot be a shard directory
    };
    for d in dirs {
        if d.canonicalize().is_ok_and(|c| c == out_c) {
            bail!(
                "--out {} is the shard directory {}: merging into it would overwrite its \
                 sweep.csv; choose another --out",
                out.display(),
                d.display()
            );
        }
    }
    Ok(())
}

/// Every identity field equal to the first shard's.
fn check_one_sweep(parts: &[Part]) -> Result<()> {
    let reference = parts[0].manifest.identity();
    for p in &parts[1..] {
        for ((name, want), (_, got)) in reference.iter().zip(p.manifest.identity()) {
            if *want != got {
                bail!(
                    "{}: {name} is {got}, but {} has {want}: these shards are not of one sweep",
                    p.dir.join(super::manifest::FILE).display(),
                    parts[0].dir.join(super::manifest::FILE).display(),
                );
            }
        }
    }
    Ok(())
}

/// The parts in shard order, each shard once, none missing, each with its own block of trials.
fn order_and_check_coverage(parts: Vec<Part>) -> Result<Vec<Part>> {
    let count = parts[0].manifest.shard.count;
    let trials = parts[0].manifest.trials;
    let mut slots: Vec<Option<Part>> = (0..count).map(|_| None).collect();
    for p in parts {
        let m = &p.manifest;
        let k = m.shard.index;
        if k >= count {
            bail!(
                "{}: shard.index {k} is not below shard.count {count}",
                p.dir.join(super::manifest::FILE).display()
            );
        }
        let block = Shard { index: k, count }.trials(trials);
        if (m.trial_indices.start, m.trial_indices.end) != (block.start, block.end) {
            bail!(
                "{}: trial_indices {}..{} are not shard {k}/{count}'s block {}..{} of {trials} \
                 trials",
                p.dir.join(super::manifest::FILE).display(),
                m.trial_indices.start,
                m.trial_indices.end,
                block.start,
                block.end
            );
        }
        if let Some(other) = &slots[k] {
            bail!(
                "shard {k}/{count} is given twice: {} and {}",
                other.dir.display(),
                p.dir.display()
            );
        }
        slots[k] = Some(p);
    }
    let missing: Vec<usize> = (0..count).filter(|&k| slots[k].is_none()).collect();
    if !missing.is_empty() {
        bail!(
            "{} of {count} shards missing: {} (shard indices; each must be merged exactly once)",
            missing.len(),
            compact(&missing)
        );
    }
    Ok(slots.into_iter().flatten().collect())
}

/// `0-3, 7, 9-10`.
fn compact(v: &[usize]) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < v.len() {
        let mut j = i;
        while j + 1 < v.len() && v[j + 1] == v[j] + 1 {
            j += 1;
        }
        out.push(if j > i {
            format!("{}-{}", v[i], v[j])
        } else {
            v[i].to_string()
        });
        i = j + 1;
    }
    out.join(", ")
}

/// One warning per build field (binary hash, target) that differs from the first shard's,
/// naming the first differing shard and how many differ.
fn warn_on_mixed_builds(parts: &[Part]) {
    let first = &parts[0];
    type Pick = fn(&ShardManifest) -> &str;
    let fields: [(&str, Pick); 2] = [
        ("binary_sha256", |m| &m.build.binary_sha256),
        ("target", |m| &m.build.target),
    ];
    for (what, pick) in fields {
        let want = pick(&first.manifest);
        let other: Vec<&Part> = parts[1..]
            .iter()
            .filter(|p| pick(&p.manifest) != want)
            .collect();
        if let Some(p) = other.first() {
            tracing::warn!(
                "{} of {} shards ran on another build than {} ({what} {} vs {want}; first: {}); \
                 merging anyway",
                other.len(),
                parts.len(),
                first.dir.display(),
                pick(&p.manifest),
                p.dir.display()
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_indices_are_listed_compactly() {
        assert_eq!(compact(&[0, 1, 2, 3, 7, 9, 10]), "0-3, 7, 9-10");
        assert_eq!(compact(&[5]), "5");
    }
}
