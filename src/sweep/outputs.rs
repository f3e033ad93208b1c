//! Writing a sweep's files: the complete set (`sweep.csv`, `summary.csv`, `scenario.toml`, the
//! plots) from all results — one function for the unsharded run and for the merge of shards,
//! so the two write the same bytes — and a shard's partial set (`sweep.csv`, `scenario.toml`,
//! `shard.json`).

use super::manifest::ShardManifest;
use super::shard::Shard;
use super::{plots, report, SweepConfig, TrialResult};
use amsim_controller::ControllerKind;
use anyhow::{Context, Result};
use std::path::Path;

fn write(dir: &Path, name: &str, text: &str) -> Result<()> {
    report::write(dir, name, text)
        .with_context(|| format!("cannot write {}", dir.join(name).display()))
}

/// Write the outputs of the complete sweep `cfg` × `kinds` (results in trial order, then in
/// the order of `kinds`) on the base scenario `scenario_toml` into `out`; returns the summary
/// table to print. `sweep_csv` is the text of `sweep.csv`, [`report::sweep_csv`] of `results`
/// (the merge passes the shards' verified rows instead of rendering them again). A plot that
/// cannot be drawn is a warning, not an error.
pub fn write_complete(
    out: &Path,
    cfg: &SweepConfig,
    kinds: &[ControllerKind],
    scenario_toml: &str,
    results: &[TrialResult],
    sweep_csv: &str,
) -> Result<String> {
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create output directory {}", out.display()))?;
    let summaries = report::summarize(results, kinds);
    write(out, "sweep.csv", sweep_csv)?;
    write(out, "summary.csv", &report::summary_csv(&summaries))?;
    write(out, "scenario.toml", scenario_toml)?;
    if let Err(e) = plots::write_all(out, results, &summaries) {
        tracing::warn!("{e}");
    }
    Ok(report::table(&summaries, cfg))
}

/// Write shard `shard`'s partial outputs (its rows of `sweep.csv`, the base scenario and
/// `shard.json`) into `out`; returns the manifest.
pub fn write_shard(
    out: &Path,
    cfg: &SweepConfig,
    kinds: &[ControllerKind],
    scenario_toml: &str,
    shard: Shard,
    results: &[TrialResult],
) -> Result<ShardManifest> {
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create output directory {}", out.display()))?;
    let rows = report::sweep_csv(results, cfg);
    write(out, "sweep.csv", &rows)?;
    write(out, "scenario.toml", scenario_toml)?;
    let manifest = ShardManifest::new(cfg, kinds, scenario_toml, &rows, shard);
    manifest
        .write(out)
        .with_context(|| format!("cannot write {}", out.join(super::manifest::FILE).display()))?;
    Ok(manifest)
}
