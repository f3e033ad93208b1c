//! Running one or several controllers on a scenario and writing their outputs (CSV per
//! controller, `metrics.json`, `scenario.toml`, plots).

use crate::csv;
use crate::scenario_source::LoadedScenario;
use crate::table;
use amsim_controller::metrics::{self, Metrics};
use amsim_controller::{simulate, ControllerKind, RunLog};
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// One finished run with its metrics.
pub struct Outcome {
    /// Which law.
    pub kind: ControllerKind,
    /// The log.
    pub log: RunLog,
    /// Metrics of the log.
    pub metrics: Metrics,
}

/// Run every controller of `kinds` on the scenario, in parallel threads.
pub fn run_all(sc: &LoadedScenario, kinds: &[ControllerKind]) -> Vec<Outcome> {
    let s = &sc.scenario;
    // The set-point at t = 0 (the paper's constant one; a phased reference's first phase).
    let ref_pos = s.reference.at(0.0).pos;
    std::thread::scope(|scope| {
        let handles: Vec<_> = kinds
            .iter()
            .map(|&kind| {
                scope.spawn(move || {
                    let log = simulate(s, kind);
                    let metrics = metrics::compute(&log.rows, &s.metrics, ref_pos, s.simulation.h);
                    Outcome { kind, log, metrics }
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a simulation thread panicked"))
            .collect()
    })
}

#[derive(Serialize)]
struct ControllerReport<'a> {
    label: &'static str,
    rows: usize,
    diverged: Option<String>,
    tilt_guard_hits: u64,
    metrics: &'a Metrics,
}

#[derive(Serialize)]
struct Report<'a> {
    amsim_version: &'static str,
    scenario: &'a str,
    controllers: std::collections::BTreeMap<&'static str, ControllerReport<'a>>,
}

/// Write CSVs, `metrics.json`, `scenario.toml` and plots to `out`, and return the printed
/// comparison table.
pub fn write_outputs(out: &Path, sc: &LoadedScenario, outcomes: &[Outcome]) -> Result<String> {
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create output directory {}", out.display()))?;
    // One writer thread per controller: formatting 50 001 × 43 numbers dominates the run.
    std::thread::scope(|scope| {
        let writers: Vec<_> = outcomes
            .iter()
            .map(|o| {
                scope.spawn(move || {
                    let path = out.join(format!("{}.csv", o.kind.name()));
                    csv::write_file(&path, &o.log.rows)
                        .with_context(|| format!("cannot write {}", path.display()))
                })
            })
            .collect();
        writers
            .into_iter()
            .try_for_each(|w| w.join().expect("a CSV writer thread panicked"))
    })?;
    let report = Report {
        amsim_version: env!("CARGO_PKG_VERSION"),
        scenario: &sc.source,
        controllers: outcomes
            .iter()
            .map(|o| {
                (
                    o.kind.name(),
                    ControllerReport {
                        label: o.kind.label(),
                        rows: o.log.rows.len(),
                        diverged: o.log.divergence.as_ref().map(ToString::to_string),
                        tilt_guard_hits: o.log.tilt_guard_hits,
                        metrics: &o.metrics,
                    },
                )
            })
            .collect(),
    };
    let json_path = out.join("metrics.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&report)? + "\n")
        .with_context(|| format!("cannot write {}", json_path.display()))?;
    let toml_path = out.join("scenario.toml");
    std::fs::write(&toml_path, sc.scenario.to_toml())
        .with_context(|| format!("cannot write {}", toml_path.display()))?;
    write_plots(out, sc, outcomes)?;
    let rows: Vec<table::Row<'_>> = outcomes
        .iter()
        .map(|o| table::Row {
            label: o.kind.label(),
            metrics: &o.metrics,
            diverged: o.log.divergence.as_ref().map(ToString::to_string),
        })
        .collect();
    Ok(table::render(
        &rows,
        sc.scenario.reference.phases.is_empty(),
    ))
}

fn write_plots(out: &Path, sc: &LoadedScenario, outcomes: &[Outcome]) -> Result<Vec<PathBuf>> {
    // A phased reference draws only the set-points that are the same in every phase (the
    // others would be wrong for most of the run; NaN draws nothing).
    let r = &sc.scenario.reference;
    let ref_pos: [f64; 3] = std::array::from_fn(|i| {
        let first = r.at(0.0).pos[i];
        let constant = r.phases.iter().all(|p| [p.x_d, p.y_d, p.z_d][i] == first);
        if constant {
            first
        } else {
            f64::NAN
        }
    });
    let runs: Vec<crate::plots::Run<'_>> = outcomes
        .iter()
        .map(|o| crate::plots::Run {
            label: o.kind.label(),
            rows: &o.log.rows,
        })
        .collect();
    Ok(crate::plots::write_all(out, &runs, ref_pos)?)
}
