//! Running one or several controllers on a scenario and writing their outputs (CSV per
//! controller, `metrics.json`, `scenario.toml`, plots), streamed.
//!
//! Each controller's loop runs on its own thread and hands every row, as it is produced, to
//! the CSV writer ([`crate::csv::CsvStream`], formatting on a further thread through a bounded
//! channel), to the metrics ([`MetricsStream`]) and to the plot decimation
//! ([`crate::plot_decimate::Decimator`]). Nothing holds the whole run: memory is a few chunks of
//! rows, the metrics' lag rings and the decimated plot rows, whatever the duration.
//!
//! Every file is written atomically ([`crate::atomic`]) into an `--out` locked for this
//! process ([`crate::atomic::OutLock`]); a file that could not be written is named in
//! [`Written::failed`], and no temporary is left.

use crate::atomic::{self, OutLock};
use crate::csv::CsvStream;
use crate::plot_decimate::Decimator;
use crate::scenario_source::LoadedScenario;
use crate::table;
use amsim_controller::metrics::Metrics;
use amsim_controller::metrics_stream::MetricsStream;
use amsim_controller::sample::NUM_COLUMNS;
use amsim_controller::{ClosedLoop, ControllerKind, Divergence, Sample};
use anyhow::{bail, Context, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// The loops add their rows to the progress counter in chunks of this many.
pub const PROGRESS_ROWS: u64 = 1024;

/// Which rows go into the CSVs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CsvRows {
    /// No CSV (`--no-csv`).
    None,
    /// Rows k with k % n == 0 (`--csv-every n`; 1: every row).
    Every(u64),
}

/// What a run writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Options {
    /// CSV rows.
    pub csv: CsvRows,
    /// Draw the plots.
    pub plots: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            csv: CsvRows::Every(1),
            plots: true,
        }
    }
}

/// Where the time of a study went (for `amsim bench` and `RUST_LOG=info`).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Timings {
    /// From start until the last loop finished (closed loops, metrics and decimation, with the
    /// CSVs formatted alongside), s.
    pub loops: f64,
    /// Waiting after the loops for the CSV writers to finish, s.
    pub csv_tail: f64,
    /// metrics.json, scenario.toml and the table, s.
    pub reports: f64,
    /// Drawing and encoding the plots, s.
    pub plots: f64,
}

/// One finished run.
pub struct Outcome {
    /// Which law.
    pub kind: ControllerKind,
    /// Rows produced.
    pub rows: u64,
    /// Set if the run stopped early.
    pub divergence: Option<Divergence>,
    /// Samples that hit the `cφ cθ` guard.
    pub tilt_guard_hits: u64,
    /// Metrics of the run.
    pub metrics: Metrics,
    /// The decimated rows the plots draw.
    pub plot_rows: Vec<Sample>,
    /// The CSV: bytes written, or why it was not.
    pub csv: Option<(PathBuf, std::io::Result<u64>)>,
    /// Time of the loop thread (loop, metrics, decimation, handing rows to the CSV writer), s.
    pub loop_seconds: f64,
}

/// The outcome of [`run`].
pub struct Written {
    /// Per controller, in the order asked.
    pub outcomes: Vec<Outcome>,
    /// The printed comparison table.
    pub table: String,
    /// Files that could not be written, with the cause.
    pub failed: Vec<(PathBuf, String)>,
    /// Where the time went.
    pub timings: Timings,
}

/// Bytes per CSV cell of the estimate: the mean of the paper run's CSVs (≈ 17.5 with the
/// separator) with a margin; a cell is at most [`crate::csv::MAX_CELL_BYTES`].
pub const ESTIMATED_CELL_BYTES: u64 = 20;

/// Estimated size of the CSVs of `kinds` on `sc` with `rows`, bytes.
pub fn estimated_csv_bytes(sc: &LoadedScenario, kinds: &[ControllerKind], rows: CsvRows) -> u64 {
    let n = match rows {
        CsvRows::None => return 0,
        CsvRows::Every(n) => (sc.scenario.intervals() + 1).div_ceil(n.max(1)),
    };
    let per_row = NUM_COLUMNS as u64 * ESTIMATED_CELL_BYTES;
    n.saturating_mul(per_row).saturating_mul(kinds.len() as u64)
}

/// Refuse a run whose CSVs would not fit in the free space of `out`.
fn check_space(
    out: &Path,
    sc: &LoadedScenario,
    kinds: &[ControllerKind],
    o: &Options,
) -> Result<()> {
    let need = estimated_csv_bytes(sc, kinds, o.csv);
    if need == 0 {
        return Ok(());
    }
    let free = atomic::free_bytes(out)
        .with_context(|| format!("cannot read the free space of {}", out.display()))?;
    if need > free {
        let every = need.div_ceil(free.max(1)).max(2);
        bail!(
            "the CSV{} of this run would take about {} MB but {} has {} MB free; write none \
             with --no-csv, or every N-th row with --csv-every N (e.g. --csv-every {every})",
            if kinds.len() > 1 { "s" } else { "" },
            need / 1_000_000,
            out.display(),
            free / 1_000_000
        );
    }
    Ok(())
}

/// One controller: the loop with its row consumers.
fn run_one(
    sc: &LoadedScenario,
    kind: ControllerKind,
    out: &Path,
    opts: &Options,
    progress: &AtomicU64,
) -> Outcome {
    let started = Instant::now();
    let s = &sc.scenario;
    // The set-point at t = 0 (the paper's constant one; a phased reference's first phase).
    let ref_pos = s.reference.at(0.0).pos;
    let mut cl = ClosedLoop::new(s, kind);
    let mut metrics = MetricsStream::new(&s.metrics, ref_pos, s.simulation.h);
    let mut decimator = Decimator::new(cl.rows());
    let path = out.join(format!("{}.csv", kind.name()));
    let (mut stream, mut csv_result, every) = match opts.csv {
        CsvRows::None => (None, None, 0),
        CsvRows::Every(n) => match CsvStream::create(&path) {
            Ok(st) => (Some(st), None, n.max(1)),
            Err(e) => (None, Some((path.clone(), Err(e))), 0),
        },
    };
    let mut rows = 0u64;
    let mut divergence = None;
    while let Some((row, outcome)) = cl.step_logged() {
        metrics.push(&row);
        decimator.push(&row);
        if let Some(st) = &mut stream {
            if rows % every == 0 && !st.push(&row) {
                // The writer failed (e.g. a full disk): finish the run without it; the error
                // is collected below.
                let st = stream.take().expect("present");
                csv_result = Some((path.clone(), st.finish()));
            }
        }
        rows += 1;
        if rows % PROGRESS_ROWS == 0 {
            progress.fetch_add(PROGRESS_ROWS, Ordering::Relaxed);
        }
        if let Err(e) = outcome {
            divergence = Some(e);
            break;
        }
    }
    let loop_seconds = started.elapsed().as_secs_f64();
    progress.fetch_add(rows % PROGRESS_ROWS, Ordering::Relaxed);
    if let Some(st) = stream {
        csv_result = Some((path, st.finish()));
    }
    Outcome {
        kind,
        rows,
        divergence,
        tilt_guard_hits: cl.controller.law().snapshot().tilt_guard_hits,
        metrics: metrics.finish(),
        plot_rows: decimator.finish(),
        csv: csv_result,
        loop_seconds,
    }
}

#[derive(Serialize)]
struct ControllerReport<'a> {
    label: &'static str,
    rows: u64,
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

/// Lock `out`, check its free space, run every controller of `kinds` in parallel threads with
/// the CSVs streamed, then write `metrics.json`, `scenario.toml` and the plots.
///
/// Errors before anything runs (the directory, the lock, the space) are returned; a file that
/// fails later is reported in [`Written::failed`] while the others are still written.
pub fn run(
    out: &Path,
    sc: &LoadedScenario,
    kinds: &[ControllerKind],
    opts: &Options,
) -> Result<Written> {
    run_counted(out, sc, kinds, opts, &AtomicU64::new(0))
}

/// [`run`], adding the rows the loops produce to `progress` as they go (every
/// [`PROGRESS_ROWS`], and the rest at the end), for a progress bar.
pub fn run_counted(
    out: &Path,
    sc: &LoadedScenario,
    kinds: &[ControllerKind],
    opts: &Options,
    progress: &AtomicU64,
) -> Result<Written> {
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create output directory {}", out.display()))?;
    let _lock = OutLock::acquire(out)?;
    check_space(out, sc, kinds, opts)?;
    let started = Instant::now();
    let outcomes: Vec<Outcome> = std::thread::scope(|scope| {
        let handles: Vec<_> = kinds
            .iter()
            .map(|&kind| scope.spawn(move || run_one(sc, kind, out, opts, progress)))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a simulation thread panicked"))
            .collect()
    });
    let loops_done = outcomes.iter().map(|o| o.loop_seconds).fold(0.0, f64::max);
    let all_done = started.elapsed().as_secs_f64();
    let mut timings = Timings {
        loops: loops_done,
        csv_tail: (all_done - loops_done).max(0.0),
        ..Timings::default()
    };
    tracing::info!(elapsed_ms = (all_done * 1e3) as u64, "simulated");
    let mut failed: Vec<(PathBuf, String)> = outcomes
        .iter()
        .filter_map(|o| match &o.csv {
            Some((p, Err(e))) => Some((p.clone(), e.to_string())),
            _ => None,
        })
        .collect();

    let t = Instant::now();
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
                        rows: o.rows,
                        diverged: o.divergence.as_ref().map(ToString::to_string),
                        tilt_guard_hits: o.tilt_guard_hits,
                        metrics: &o.metrics,
                    },
                )
            })
            .collect(),
    };
    let mut save = |name: &str, bytes: &[u8]| {
        let p = out.join(name);
        if let Err(e) = atomic::write(&p, bytes) {
            failed.push((p, e.to_string()));
        }
    };
    save(
        "metrics.json",
        (serde_json::to_string_pretty(&report)? + "\n").as_bytes(),
    );
    save("scenario.toml", sc.scenario.to_toml().as_bytes());
    let rows: Vec<table::Row<'_>> = outcomes
        .iter()
        .map(|o| table::Row {
            label: o.kind.label(),
            metrics: &o.metrics,
            diverged: o.divergence.as_ref().map(ToString::to_string),
        })
        .collect();
    let table = table::render(&rows, sc.scenario.reference.phases.is_empty());
    timings.reports = t.elapsed().as_secs_f64();
    let t = Instant::now();
    if opts.plots {
        failed.extend(write_plots(out, sc, &outcomes));
    }
    timings.plots = t.elapsed().as_secs_f64();
    Ok(Written {
        outcomes,
        table,
        failed,
        timings,
    })
}

/// Draw the plots; the files that failed.
fn write_plots(out: &Path, sc: &LoadedScenario, outcomes: &[Outcome]) -> Vec<(PathBuf, String)> {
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
            rows: &o.plot_rows,
        })
        .collect();
    crate::plots::write_each(out, &runs, ref_pos)
        .into_iter()
        .filter_map(|(p, r)| r.err().map(|e| (p, e.to_string())))
        .collect()
}
