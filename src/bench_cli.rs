//! CLI glue of the IPC latency benchmark (crate `amsim-ipcbench`): `amsim bench ipc` and the
//! hidden `amsim bench ipc-echo` that the benchmark starts as its second (and third) process.
//!
//! The echo side is this same binary re-executed (`std::env::current_exe()`), not a separate
//! `[[bin]]`: one executable to build, install and ship; no search for a sibling binary that
//! `cargo install amsim` or `cargo run -p amsim` would not have built; and both sides always
//! come from the same build, so the iceoryx2 payload layouts cannot disagree.

use amsim_ipcbench::suite::{self, Options};
use amsim_ipcbench::{EchoCommand, Status, Transport};
use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// `amsim bench …`.
#[derive(Debug, Clone, Subcommand)]
pub enum BenchCmd {
    /// IPC latency: iceoryx2 (busy-poll, event, WaitSet, request-response) against Unix
    /// stream/datagram sockets and UDP, two-process ping-pong and the three-hop chain.
    Ipc(IpcArgs),
    /// The echo side of `amsim bench ipc` (started by it).
    #[command(hide = true)]
    IpcEcho {
        /// The case, as JSON.
        #[arg(long)]
        spec: String,
    },
}

/// `amsim bench ipc`.
#[derive(Debug, Clone, Args)]
pub struct IpcArgs {
    /// The quick plan (under a minute; fewer sizes and iterations) instead of the full one
    /// (under ten minutes).
    #[arg(long)]
    pub quick: bool,
    /// Output directory (runs.csv, machine.json, table.txt, PNG plots drawn by
    /// [`crate::plots_bench`]).
    #[arg(long, short, default_value = "out/bench-ipc")]
    pub out: PathBuf,
    /// Only these transports (comma-separated: iox-poll, iox-event, iox-waitset, iox-reqres,
    /// uds-stream, uds-dgram, udp); the chain runs when iox-event is included.
    #[arg(long, value_delimiter = ',')]
    pub transports: Vec<String>,
    /// No progress line and no line per case.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Run `amsim bench …`.
pub fn run(cmd: &BenchCmd) -> Result<ExitCode> {
    match cmd {
        BenchCmd::Ipc(args) => ipc(args),
        BenchCmd::IpcEcho { spec } => {
            let report = amsim_ipcbench::echo::run(spec).context("echo side")?;
            println!("{}", serde_json::to_string(&report)?);
            Ok(ExitCode::SUCCESS)
        }
    }
}

fn ipc(args: &IpcArgs) -> Result<ExitCode> {
    let mut transports = Vec::new();
    for name in &args.transports {
        match Transport::from_name(name) {
            Some(t) => transports.push(t),
            None => bail!(
                "unknown transport `{name}` (known: {})",
                Transport::ALL.map(Transport::name).join(", ")
            ),
        }
    }
    let program = std::env::current_exe().context("locating the amsim executable")?;
    let opts = Options {
        quick: args.quick,
        transports,
        out: args.out.clone(),
        echo: EchoCommand {
            program,
            args: vec!["bench".into(), "ipc-echo".into()],
            spec_env: None,
        },
    };
    // The suite runs the plan's cases in order: the bar names the case under way.
    let cases = amsim_ipcbench::plan::cases(opts.quick, &opts.transports);
    let bar = crate::progress::bar(
        cases.len() as u64,
        "bench ipc [{bar}] case {pos}/{len}: {msg} ({elapsed})",
        crate::progress::wanted(args.quiet),
    );
    let name = |i: usize| cases.get(i).map_or(String::new(), |c| c.label());
    bar.set_message(name(0));
    let report = suite::run(&opts, |i, n, r| {
        let what = match &r.status {
            Status::Ok => "ok".to_string(),
            Status::NotApplicable { .. } => "n/a".to_string(),
            Status::Failed { reason } => format!("FAILED: {reason}"),
        };
        let line = format!(
            "[{}/{n}] {} ({:.1} s) {what}",
            i + 1,
            r.case.label(),
            r.elapsed_s
        );
        if !args.quiet {
            // Above the bar on a terminal, a plain line in a pipe.
            bar.suspend(|| eprintln!("{line}"));
        }
        bar.set_position(i as u64 + 1);
        bar.set_message(name(i + 1));
    });
    bar.finish_and_clear();
    let report = report?;
    crate::plots_bench::write_all(&args.out, &report.results)?;
    print!("{}", report.table);
    println!("outputs written to {}", args.out.display());
    let failed = report.failures();
    if failed.is_empty() {
        Ok(ExitCode::SUCCESS)
    } else {
        for f in &failed {
            eprintln!("error: {} failed", f.case.label());
        }
        Ok(ExitCode::FAILURE)
    }
}
