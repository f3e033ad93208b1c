//! A whole benchmark run: the plan's cases one after the other, then the table, `runs.csv`
//! and `machine.json` in the output directory (the `amsim` binary adds the plots).

use crate::csv;
use crate::error::{BenchError, Result};
use crate::machine::Machine;
use crate::plan;
use crate::report;
use crate::result::{CaseResult, Status};
use crate::runner::{run_case, EchoCommand};
use crate::spec::Transport;
use std::path::{Path, PathBuf};

/// Options of a run.
#[derive(Debug, Clone)]
pub struct Options {
    /// The quick plan (under a minute) instead of the full one.
    pub quick: bool,
    /// Only these transports (all if empty).
    pub transports: Vec<Transport>,
    /// Output directory (created if missing).
    pub out: PathBuf,
    /// How to start echo processes.
    pub echo: EchoCommand,
}

/// What a run produced.
#[derive(Debug)]
pub struct Report {
    /// The machine at the start.
    pub machine: Machine,
    /// Every case, in plan order.
    pub results: Vec<CaseResult>,
    /// The stdout table.
    pub table: String,
    /// Files written.
    pub files: Vec<PathBuf>,
}

impl Report {
    /// Cases that failed (not the not-applicable ones).
    pub fn failures(&self) -> Vec<&CaseResult> {
        self.results
            .iter()
            .filter(|r| matches!(r.status, Status::Failed { .. }))
            .collect()
    }
}

fn write(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|source| BenchError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Run the plan of `opts`, reporting progress through `progress` (case index, count, label),
/// and write the outputs.
pub fn run(opts: &Options, mut progress: impl FnMut(usize, usize, &CaseResult)) -> Result<Report> {
    std::fs::create_dir_all(&opts.out).map_err(|source| BenchError::Write {
        path: opts.out.clone(),
        source,
    })?;
    let stale = amsim_ipc::domain::remove_stale_domains();
    if stale > 0 {
        tracing::info!(
            removed = stale,
            "removed shared memory of dead amsim processes"
        );
    }
    amsim_ipc::clock::tighten_timer_slack();
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    let machine = Machine::describe();
    let cases = plan::cases(opts.quick, &opts.transports);
    let mut results = Vec::with_capacity(cases.len());
    for (i, c) in cases.iter().enumerate() {
        let r = run_case(c, &opts.echo);
        progress(i, cases.len(), &r);
        results.push(r);
    }
    let table = report::table(&machine.line(), &results);
    let mut files = Vec::new();
    let csv_path = opts.out.join("runs.csv");
    csv::write(&csv_path, &results)?;
    files.push(csv_path);
    let mj = opts.out.join("machine.json");
    write(&mj, &serde_json::to_string_pretty(&machine)?)?;
    files.push(mj);
    let t = opts.out.join("table.txt");
    write(&t, &table)?;
    files.push(t);
    Ok(Report {
        machine,
        results,
        table,
        files,
    })
}
