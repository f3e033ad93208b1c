//! Running one or several controllers on a scenario and writing their outputs (CSV per
//! controller, `metrics.json`, `scenario.toml`, plots), streamed.
//!
//! Each controller's loop runs on its own thread and hands every row, as it is produced, to
//! the CSV writer ([`crate::csv_stream::CsvStream`], formatting on further threads through a bounded
//! channel), to the metrics ([`MetricsStream`]) and to the plot decimation
//! ([`crate::plot_decimate::Decimator`]). Nothing holds the whole run: memory is a few chunks of
//! rows, the metrics' lag histories and the decimated plot rows, whatever the duration. When a
//! loop ends, its last rows go to the CSV writer at once and the writers are joined only after
//! the reports and plots, so that formatting the CSVs' tails overlaps drawing the plots.
//!
//! Every file is written atomically ([`crate::atomic`]) into an `--out` locked for this
//! process ([`crate::atomic::OutLock`]); a file that could not be written is named in
//! [`Written::failed`], and no temporary is left.

use crate::atomic::{self, OutLock};
use crate::csv_stream::CsvStream;
use crate::fmu_loop::{FmuLoop, StepResult};
use crate::fmu_side::PreparedFmu;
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
    /// Waiting after the plots for the CSV writers to finish (they format the last rows while
    /// the reports and plots are made), s.
    pub csv_tail: f64,
    /// metrics.json, scenario.toml and the table, s.
    pub reports: f64,
    /// Drawing and encoding the plots, s.
    pub plots: f64,
}

/// One run of a study: a law of amsim's, or the controller FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunKind {
    /// amsim's observer and this law.
    Law(ControllerKind),
    /// The controller FMU of [`Fmus::controller`].
    ControllerFmu,
}

/// The imported FMUs of a study (docs/fmu-import.md).
#[derive(Debug, Clone, Copy, Default)]
pub struct Fmus<'a> {
    /// The controller FMU ([`RunKind::ControllerFmu`] runs it).
    pub controller: Option<&'a PreparedFmu>,
    /// The plant FMU: every run flies it instead of amsim's plant.
    pub plant: Option<&'a PreparedFmu>,
}

/// One finished run.
pub struct Outcome {
    /// The run's name: the CSV's stem and its key in `metrics.json` (the law's name, or the
    /// controller FMU's `modelName` made file-safe).
    pub name: String,
    /// Its label in the table and the plots (the law's, or the FMU's `modelName`).
    pub label: String,
    /// Rows produced.
    pub rows: u64,
    /// Set if the run stopped early.
    pub divergence: Option<Divergence>,
    /// Set if an FMU call failed (the run stopped there; its rows so far are written).
    pub fmu_error: Option<String>,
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

/// Estimated size of the CSVs of `runs` runs on `sc` with `rows`, bytes.
pub fn estimated_csv_bytes(sc: &LoadedScenario, runs: usize, rows: CsvRows) -> u64 {
    let n = match rows {
        CsvRows::None => return 0,
        CsvRows::Every(n) => (sc.scenario.intervals() + 1).div_ceil(n.max(1)),
    };
    let per_row = NUM_COLUMNS as u64 * ESTIMATED_CELL_BYTES;
    n.saturating_mul(per_row).saturating_mul(runs as u64)
}

/// Refuse a run whose CSVs would not fit in the free space of `out`.
fn check_space(out: &Path, sc: &LoadedScenario, runs: usize, o: &Options) -> Result<()> {
    let need = estimated_csv_bytes(sc, runs, o.csv);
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
            if runs > 1 { "s" } else { "" },
            need / 1_000_000,
            out.display(),
            free / 1_000_000
        );
    }
    Ok(())
}

/// What a row source gives the consumers of [`run_one`].
enum Next {
    Row(Sample),
    Last(Sample, Stopped),
    Failed(Stopped),
    Done,
}

/// Why a run stopped early.
enum Stopped {
    Diverged(Divergence),
    Fmu(String),
}

/// What every run of one study shares.
#[derive(Clone, Copy)]
struct Shared<'a> {
    sc: &'a LoadedScenario,
    out: &'a Path,
    opts: &'a Options,
    /// Rows produced so far by all runs (for a progress bar).
    progress: &'a AtomicU64,
    /// Formatter threads per CSV ([`csv_formatters`]).
    formatters: usize,
}

/// Formatter threads per CSV when `runs` loops run at once: the cores left to each run, so
/// one run on two cores formats on two threads beside its loop (the formatting is the longest
/// piece; docs/performance.md) and five runs on two cores keep one each.
pub fn csv_formatters(runs: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    (cores / runs.max(1)).clamp(1, crate::csv_stream::MAX_FORMATTERS)
}

/// A CSV still being written when its run's loop has finished.
struct PendingCsv {
    path: PathBuf,
    stream: CsvStream,
}

/// One run: its loop with the row consumers. Its CSV, if still being formatted, is returned
/// unfinished (the caller finishes it after the plots, so that both overlap).
fn run_one(
    cx: Shared<'_>,
    run: RunKind,
    name: &str,
    label: &str,
    fmus: &Fmus<'_>,
) -> (Outcome, Option<PendingCsv>) {
    let sc = cx.sc;
    let started = Instant::now();
    let s = &sc.scenario;
    let kind = match run {
        RunKind::Law(k) => k,
        RunKind::ControllerFmu => ControllerKind::PAPER,
    };
    let controller_fmu = match run {
        RunKind::ControllerFmu => fmus.controller,
        RunKind::Law(_) => None,
    };
    if controller_fmu.is_none() && fmus.plant.is_none() {
        // amsim's loop alone.
        let mut cl = ClosedLoop::new(s, kind);
        let rows = cl.rows();
        let (mut outcome, csv) = consume(cx, name, label, rows, || match cl.step_logged() {
            None => Next::Done,
            Some((row, Ok(()))) => Next::Row(row),
            Some((row, Err(d))) => Next::Last(row, Stopped::Diverged(d)),
        });
        outcome.tilt_guard_hits = cl.controller.law().snapshot().tilt_guard_hits;
        outcome.loop_seconds = started.elapsed().as_secs_f64();
        return (outcome, csv);
    }
    let stop = |e: crate::fmu_loop::Stop| match e {
        crate::fmu_loop::Stop::Diverged(d) => Stopped::Diverged(d),
        crate::fmu_loop::Stop::Fmu(e) => Stopped::Fmu(e.to_string()),
    };
    let (mut outcome, csv) = match FmuLoop::new(s, kind, controller_fmu, fmus.plant) {
        Ok(mut l) => {
            let rows = l.rows();
            let (mut o, csv) = consume(cx, name, label, rows, || match l.step_logged() {
                StepResult::Done => Next::Done,
                StepResult::Row(row) => Next::Row(row),
                StepResult::LastRow(row, e) => Next::Last(row, stop(e)),
                StepResult::Failed(e) => Next::Failed(stop(e)),
            });
            o.tilt_guard_hits = l.tilt_guard_hits();
            (o, csv)
        }
        Err(e) => consume(cx, name, label, 1, || {
            Next::Failed(Stopped::Fmu(e.to_string()))
        }),
    };
    outcome.loop_seconds = started.elapsed().as_secs_f64();
    (outcome, csv)
}

/// Feed the rows of `next` to the metrics, the plot decimation and the CSV writer; the CSV is
/// returned with its last rows handed over but not yet finished (unless it failed).
fn consume(
    cx: Shared<'_>,
    name: &str,
    label: &str,
    expected_rows: u64,
    mut next: impl FnMut() -> Next,
) -> (Outcome, Option<PendingCsv>) {
    let Shared {
        sc,
        out,
        opts,
        progress,
        formatters,
    } = cx;
    let s = &sc.scenario;
    // The set-point at t = 0 (the paper's constant one; a phased reference's first phase).
    let ref_pos = s.reference.at(0.0).pos;
    let mut metrics = MetricsStream::new(&s.metrics, ref_pos, s.simulation.h);
    let mut decimator = Decimator::new(expected_rows);
    let path = out.join(format!("{name}.csv"));
    let (mut stream, mut csv_result, every) = match opts.csv {
        CsvRows::None => (None, None, 0),
        CsvRows::Every(n) => match CsvStream::create_parallel(&path, formatters) {
            Ok(st) => (Some(st), None, n.max(1)),
            Err(e) => (None, Some((path.clone(), Err(e))), 0),
        },
    };
    let mut rows = 0u64;
    let mut divergence = None;
    let mut fmu_error = None;
    loop {
        let (row, stopped) = match next() {
            Next::Done => break,
            Next::Row(row) => (row, None),
            Next::Last(row, why) => (row, Some(why)),
            Next::Failed(why) => {
                match why {
                    Stopped::Diverged(d) => divergence = Some(d),
                    Stopped::Fmu(e) => fmu_error = Some(e),
                }
                break;
            }
        };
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
        match stopped {
            None => {}
            Some(Stopped::Diverged(d)) => {
                divergence = Some(d);
                break;
            }
            Some(Stopped::Fmu(e)) => {
                fmu_error = Some(e);
                break;
            }
        }
    }
    progress.fetch_add(rows % PROGRESS_ROWS, Ordering::Relaxed);
    let pending = stream.map(|mut stream| {
        stream.close();
        PendingCsv { path, stream }
    });
    let outcome = Outcome {
        name: name.to_string(),
        label: label.to_string(),
        rows,
        divergence,
        fmu_error,
        tilt_guard_hits: 0,
        metrics: metrics.finish(),
        plot_rows: decimator.finish(),
        csv: csv_result,
        loop_seconds: 0.0,
    };
    (outcome, pending)
}

/// A file-safe name for `model` (letters, digits, `_`, `-`, `.`; others become `_`).
pub fn file_safe(model: &str) -> String {
    let s: String = model
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() || s.starts_with('.') {
        format!("fmu_{s}")
    } else {
        s
    }
}

/// The `(name, label)` of every run, names unique.
fn names(runs: &[RunKind], fmus: &Fmus<'_>) -> Vec<(String, String)> {
    let laws: Vec<&str> = runs
        .iter()
        .filter_map(|r| match r {
            RunKind::Law(k) => Some(k.name()),
            RunKind::ControllerFmu => None,
        })
        .collect();
    runs.iter()
        .map(|r| match r {
            RunKind::Law(k) => (k.name().to_string(), k.label().to_string()),
            RunKind::ControllerFmu => {
                let model = fmus.controller.map_or("controller_fmu", |p| p.label());
                let mut name = file_safe(model);
                if laws.contains(&name.as_str()) {
                    name = format!("fmu_{name}");
                }
                (name, model.to_string())
            }
        })
        .collect()
}

#[derive(Serialize)]
struct ControllerReport<'a> {
    label: &'a str,
    rows: u64,
    diverged: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    fmu_error: Option<&'a str>,
    tilt_guard_hits: u64,
    metrics: &'a Metrics,
}

#[derive(Serialize)]
struct Report<'a> {
    amsim_version: &'static str,
    scenario: &'a str,
    controllers: std::collections::BTreeMap<&'a str, ControllerReport<'a>>,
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
    let runs: Vec<RunKind> = kinds.iter().map(|&k| RunKind::Law(k)).collect();
    run_with(out, sc, &runs, &Fmus::default(), opts, &AtomicU64::new(0))
}

/// [`run`] with imported FMUs: `runs` may include the controller FMU, and a plant FMU replaces
/// amsim's plant in every run. An FMU that fails stops only its run (reported in
/// [`Outcome::fmu_error`]). The loops add the rows they produce to `progress` as they go
/// (every [`PROGRESS_ROWS`], and the rest at the end), for a progress bar.
pub fn run_with(
    out: &Path,
    sc: &LoadedScenario,
    runs: &[RunKind],
    fmus: &Fmus<'_>,
    opts: &Options,
    progress: &AtomicU64,
) -> Result<Written> {
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create output directory {}", out.display()))?;
    let _lock = OutLock::acquire(out)?;
    check_space(out, sc, runs.len(), opts)?;
    let started = Instant::now();
    let names = names(runs, fmus);
    let formatters = csv_formatters(runs.len());
    let done: Vec<(Outcome, Option<PendingCsv>)> = std::thread::scope(|scope| {
        let handles: Vec<_> = runs
            .iter()
            .zip(&names)
            .map(|(&run, (name, label))| {
                let cx = Shared {
                    sc,
                    out,
                    opts,
                    progress,
                    formatters,
                };
                scope.spawn(move || run_one(cx, run, name, label, fmus))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a simulation thread panicked"))
            .collect()
    });
    let (mut outcomes, pending): (Vec<Outcome>, Vec<Option<PendingCsv>>) = done.into_iter().unzip();
    let mut timings = Timings {
        loops: started.elapsed().as_secs_f64(),
        ..Timings::default()
    };
    tracing::info!(elapsed_ms = (timings.loops * 1e3) as u64, "simulated");
    let mut failed: Vec<(PathBuf, String)> = Vec::new();

    let t = Instant::now();
    let report = Report {
        amsim_version: env!("CARGO_PKG_VERSION"),
        scenario: &sc.source,
        controllers: outcomes
            .iter()
            .map(|o| {
                (
                    o.name.as_str(),
                    ControllerReport {
                        label: &o.label,
                        rows: o.rows,
                        diverged: o.divergence.as_ref().map(ToString::to_string),
                        fmu_error: o.fmu_error.as_deref(),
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
            label: &o.label,
            metrics: &o.metrics,
            diverged: o
                .divergence
                .as_ref()
                .map(ToString::to_string)
                .or_else(|| o.fmu_error.clone()),
        })
        .collect();
    let table = table::render(&rows, sc.scenario.reference.phases.is_empty());
    timings.reports = t.elapsed().as_secs_f64();
    let t = Instant::now();
    if opts.plots {
        failed.extend(write_plots(out, sc, &outcomes));
    }
    timings.plots = t.elapsed().as_secs_f64();
    // The CSV writers have been formatting the last rows meanwhile.
    let t = Instant::now();
    for (o, p) in outcomes.iter_mut().zip(pending) {
        if let Some(PendingCsv { path, stream }) = p {
            o.csv = Some((path, stream.finish()));
        }
    }
    timings.csv_tail = t.elapsed().as_secs_f64();
    let csv_failed = outcomes.iter().filter_map(|o| match &o.csv {
        Some((p, Err(e))) => Some((p.clone(), e.to_string())),
        _ => None,
    });
    failed.splice(0..0, csv_failed.collect::<Vec<_>>());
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
            label: &o.label,
            rows: &o.plot_rows,
        })
        .collect();
    crate::plots::write_each(out, &runs, ref_pos)
        .into_iter()
        .filter_map(|(p, r)| r.err().map(|e| (p, e.to_string())))
        .collect()
}
