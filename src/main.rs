//! `amsim`: reproduce the CNGFTSM + ESO aerial-manipulator study, run single controllers,
//! inspect scenarios.
//!
//! Exit codes: 0 success; 1 bad input or I/O failure (an output not written: no partial file
//! is left); 2 bad command-line arguments (clap: unknown option, missing or malformed value);
//! 3 a run diverged (its partial outputs are still written); 130 interrupted (`amsim run`).

use amsim::law_arg::LawParser;
use amsim::scenario_source;
use amsim::study;
use amsim_controller::ControllerKind;
use anyhow::Result;
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "amsim",
    version,
    about = concat!(
        "Aerial manipulator contact-force simulation: ",
        amsim_controller::law_text!(paper_label),
        " + ESO and the baselines ",
        amsim_controller::law_text!(other_labels, ", ")
    )
)]
#[command(args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Without a subcommand, `amsim` is `amsim compare`, and takes its options.
    #[command(flatten)]
    compare: RunArgs,
}

#[derive(Subcommand)]
enum Command {
    /// Run all five controllers (in parallel), print the comparison table, write CSVs,
    /// metrics.json and plots. The default command.
    Compare(RunArgs),
    /// Run one controller.
    Simulate {
        /// The control law (any case).
        #[arg(long, short, value_parser = LawParser, default_value_t = ControllerKind::PAPER)]
        controller: ControllerKind,
        #[command(flatten)]
        run: RunArgs,
    },
    /// Monte-Carlo robustness study: random wind, mass and inertia mismatch and sensor noise
    /// over the five controllers; prints success rates and error percentiles, writes
    /// sweep.csv, summary.csv and plots.
    Sweep(amsim::sweep::command::SweepCmd),
    /// Scenario files.
    #[command(subcommand)]
    Scenario(ScenarioCommand),
    /// Run the closed loop as three processes (plant, observer, controller) over iceoryx2
    /// shared memory.
    Run(amsim::ipc_cli::RunCmd),
    /// One node of `amsim run` (started by it; needs the run's --spec file).
    Node(amsim::ipc_cli::NodeCmd),
    /// Benchmarks (`amsim bench ipc`: IPC latency of iceoryx2 against sockets).
    #[command(subcommand)]
    Bench(amsim::bench_cli::BenchCmd),
    /// Look at a live run (`amsim run --domain NAME`) from another terminal: time, stage,
    /// errors now and worst so far, misses, latency, nodes and charts; without --domain, list
    /// the live domains.
    Watch(amsim::watch::WatchCmd),
}

#[derive(Subcommand)]
enum ScenarioCommand {
    /// Print an embedded scenario (paper or wall; default: paper) as TOML.
    Show {
        /// Embedded scenario name.
        #[arg(default_value = "paper")]
        name: String,
    },
}

#[derive(Args, Clone, Default)]
struct RunArgs {
    /// Scenario: an embedded name (paper, wall) or a TOML file. Keys it omits keep the paper values.
    #[arg(long, short)]
    scenario: Option<String>,
    /// Override one scenario key, e.g. --set cngftsm.position.lambda=12 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Output directory (locked while the run writes it).
    #[arg(long, short, default_value = "out")]
    out: PathBuf,
    /// Write no CSV (metrics, plots and metrics.json are still computed from every row).
    #[arg(long, conflicts_with = "csv_every")]
    no_csv: bool,
    /// Write every N-th row to the CSVs (rows k with k % N = 0); metrics and plots still see
    /// every row.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    csv_every: Option<u64>,
    /// No progress bar (it is shown only on a terminal, for runs longer than 2 s).
    #[arg(long, short)]
    quiet: bool,
    #[command(flatten)]
    fmu: amsim::fmu_cli::FmuArgs,
}

/// `compare` runs every law (and the controller FMU, if given); `simulate` runs one: the
/// controller FMU if given, else the law.
fn run_study(args: &RunArgs, kinds: &[ControllerKind], simulate: bool) -> Result<ExitCode> {
    let sc = scenario_source::load(args.scenario.as_deref(), &args.overrides)?;
    let fmus = amsim::fmu_cli::prepare(&args.fmu, &sc.scenario)?;
    let mut runs: Vec<study::RunKind> = Vec::new();
    if !(simulate && fmus.controller.is_some()) {
        runs.extend(kinds.iter().map(|&k| study::RunKind::Law(k)));
    }
    if fmus.controller.is_some() {
        runs.push(study::RunKind::ControllerFmu);
    }
    let opts = study::Options {
        csv: if args.no_csv {
            study::CsvRows::None
        } else {
            study::CsvRows::Every(args.csv_every.unwrap_or(1))
        },
        plots: true,
    };
    let progress = amsim::progress::StudyProgress::new();
    let total = runs.len() as u64 * (sc.scenario.intervals() + 1);
    let study_fmus = fmus.as_study();
    let written = std::thread::scope(|scope| {
        if amsim::progress::wanted(args.quiet) {
            scope.spawn(|| progress.follow(total, "simulating"));
        }
        let written = study::run_with(&args.out, &sc, &runs, &study_fmus, &opts, &progress.rows);
        progress.finish();
        written
    })?;
    let t = &written.timings;
    tracing::info!(
        loops_s = t.loops,
        csv_tail_s = t.csv_tail,
        reports_s = t.reports,
        plots_s = t.plots,
        "outputs"
    );
    print!("{}", written.table);
    for o in &written.outcomes {
        if o.tilt_guard_hits > 0 {
            tracing::warn!(
                controller = o.name.as_str(),
                hits = o.tilt_guard_hits,
                "cos(phi)cos(theta) fell below the 1e-3 guard"
            );
        }
    }
    if !written.failed.is_empty() {
        for (path, why) in &written.failed {
            eprintln!("error: {} was not written: {why}", path.display());
        }
        eprintln!(
            "error: {} of the outputs in {} were not written (no partial file is left)",
            written.failed.len(),
            args.out.display()
        );
        return Ok(ExitCode::FAILURE);
    }
    println!("outputs written to {}", args.out.display());
    let diverged: Vec<_> = written
        .outcomes
        .iter()
        .filter_map(|o| o.divergence.as_ref().map(|d| (&o.label, d)))
        .collect();
    for (label, d) in &diverged {
        eprintln!("error: {label} {d}; the rows up to then are written");
    }
    let failed: Vec<_> = written
        .outcomes
        .iter()
        .filter_map(|o| o.fmu_error.as_ref().map(|e| (&o.label, o.rows, e)))
        .collect();
    for (label, rows, e) in &failed {
        eprintln!(
            "error: run {label} stopped after {rows} rows: {e}; the rows up to then are written"
        );
    }
    Ok(if !failed.is_empty() {
        ExitCode::FAILURE
    } else if diverged.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(3)
    })
}

fn main() -> ExitCode {
    // A file-size limit (`ulimit -f`) is an I/O error to report (like a full disk), not a
    // reason to be killed with a half-written file.
    // SAFETY: setting a signal's disposition to SIG_IGN before any thread exists.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .init();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Exit 2 for argument errors (clap's convention), 0 for --help/--version; a huge
            // bad value is cut in the message, not echoed back whole.
            let text = amsim_controller::echo::cut_lines(&e.render().to_string());
            if e.use_stderr() {
                eprint!("{text}");
            } else {
                print!("{text}");
            }
            return ExitCode::from(e.exit_code().clamp(0, 255) as u8);
        }
    };
    let result = match cli.command.unwrap_or(Command::Compare(cli.compare)) {
        Command::Compare(args) => run_study(&args, &ControllerKind::ALL, false),
        Command::Simulate { controller, run } => run_study(&run, &[controller], true),
        Command::Sweep(cmd) => amsim::sweep::command::run(&cmd),
        Command::Run(cmd) => amsim::ipc_cli::run(&cmd),
        Command::Node(cmd) => amsim::ipc_cli::node(&cmd),
        Command::Bench(cmd) => amsim::bench_cli::run(&cmd),
        Command::Watch(cmd) => amsim::watch::run(&cmd),
        Command::Scenario(ScenarioCommand::Show { name }) => {
            match amsim_controller::scenario::embedded(&name) {
                Some(text) => {
                    print!("{text}");
                    Ok(ExitCode::SUCCESS)
                }
                None => Err(anyhow::anyhow!(
                    "no embedded scenario `{name}` (available: {})",
                    amsim_controller::scenario::EMBEDDED.join(", ")
                )),
            }
        }
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!(
                "error: {}",
                amsim_controller::echo::cut_lines(&format!("{e:#}"))
            );
            ExitCode::FAILURE
        }
    }
}
