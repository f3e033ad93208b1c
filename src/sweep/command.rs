//! `amsim sweep`: arguments, the progress bar and the outputs of a Monte-Carlo sweep (whole,
//! or one shard of it; `amsim sweep merge` is in [`super::merge`]).

use super::shard::{Shard, ShardSpec};
use super::throughput::Throughput;
use super::{outputs, Range, SweepConfig};
use crate::law_arg::LawParser;
use crate::scenario_source;
use amsim_controller::ControllerKind;
use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Advice printed at the end of `amsim sweep --help`.
pub const SHARD_ADVICE: &str = "\
Sharding: `--shard K/M` runs trials floor(K*N/M) .. floor((K+1)*N/M) (contiguous blocks: a
shard's sweep.csv is a slice of the unsharded one) and writes sweep.csv (its rows), scenario.toml,
shard.json and summary.json to --out; `amsim sweep merge DIR... --out DIR` checks the shards and
writes the same sweep.csv, summary.csv, table and plots as the unsharded run, byte for byte.
`--shard auto/M` takes K from SLURM_ARRAY_TASK_ID or HQ_TASK_ID (sbatch --array=0-63 /
hq submit --array 0-63 with auto/64). Give each shard >= 1000 runs (trials x controllers, e.g.
-n 12800 over 64 shards with 5 controllers = 1000 runs each): a task costs ~0.1 s of its own
(measured 70-90 ms: process start, binary hash, outputs) plus the engine's scheduling (seconds
on a busy cluster), against 20-40 ms of one core per 50 s run, so 1000 runs keep the overhead
well under 1 %. Recipes and measurements: docs/sweeps.md.";

/// Arguments of `amsim sweep`.
#[derive(Args, Clone, Debug)]
#[command(args_conflicts_with_subcommands = true, after_long_help = SHARD_ADVICE)]
pub struct SweepCmd {
    /// Base scenario: an embedded name (paper) or a TOML file.
    #[arg(long, short)]
    pub scenario: Option<String>,
    /// Override one key of the base scenario (repeatable), e.g. --set actuators.enabled=true.
    /// The sweep itself sets sensors.seed/attitude/attitude_bound/position_sigma and the
    /// mismatch factors of every trial.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Trials (each flown by every controller).
    #[arg(long, short = 'n', default_value_t = 100)]
    pub trials: usize,
    /// Sweep seed (same seed, same draws, same results).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Controllers, comma-separated (any case).
    #[arg(
        long,
        short,
        value_delimiter = ',',
        value_parser = LawParser,
        default_value = amsim_controller::law_text!(names, ",")
    )]
    pub controllers: Vec<ControllerKind>,
    /// Range of the wind factor on every [disturbance] term, LO:HI.
    #[arg(long, default_value = "0.8:1.2")]
    pub disturbance: Range,
    /// Range of the true/nominal mass factor, LO:HI.
    #[arg(long, default_value = "0.95:1.05")]
    pub mass: Range,
    /// Range of the true/nominal inertia factor (Ix, Iy, Iz), LO:HI.
    #[arg(long, default_value = "0.8:1.2")]
    pub inertia: Range,
    /// Bound of the uniform attitude noise, rad (0: none).
    #[arg(long, default_value_t = 0.03)]
    pub attitude_noise: f64,
    /// σ of the Gaussian position noise, m (0: none).
    #[arg(long, default_value_t = 0.005)]
    pub position_noise: f64,
    /// Worker threads (0: one per available core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Output directory.
    #[arg(long, short, default_value = "out/sweep")]
    pub out: PathBuf,
    /// Run only shard K of M (K/M, 0 <= K < M; auto/M: K from SLURM_ARRAY_TASK_ID or
    /// HQ_TASK_ID) and write its partial outputs for `amsim sweep merge`; >= 1000 runs per
    /// shard (see below).
    ///
    /// Shard K runs the contiguous block of trials floor(K*N/M) .. floor((K+1)*N/M): trials are
    /// i.i.d., so striding (i = K mod M) would balance nothing, and blocks make the merge a
    /// concatenation. The shard writes sweep.csv (its rows), scenario.toml, shard.json
    /// (sweep identity, trial indices, version, target, binary hash, CPU) and summary.json;
    /// no summary.csv or plots (the merge writes them).
    #[arg(long, value_name = "K/M")]
    pub shard: Option<ShardSpec>,
    /// `merge`: combine the shards of a sweep.
    #[command(subcommand)]
    pub action: Option<SweepAction>,
}

/// Subcommands of `amsim sweep`.
#[derive(Subcommand, Clone, Debug)]
pub enum SweepAction {
    /// Merge the shard directories of one sweep (`amsim sweep --shard K/M`) into the outputs of
    /// the unsharded sweep (sweep.csv, summary.csv, scenario.toml, plots: the same bytes) plus
    /// summary.json (throughput over the shards), and print its table.
    Merge(super::merge::MergeCmd),
}

impl SweepCmd {
    /// The sweep configuration these arguments describe.
    pub fn config(&self) -> Result<SweepConfig> {
        if self.trials == 0 {
            bail!("--trials must be at least 1");
        }
        if self.trials > super::MAX_TRIALS {
            bail!(
                "--trials {} is above the limit of {} (MAX_TRIALS, docs/sweeps.md); split the \
                 sweep into several sweeps with their own seeds",
                self.trials,
                super::MAX_TRIALS
            );
        }
        if self.threads > super::MAX_THREADS {
            bail!(
                "--threads {} is above the limit of {} (MAX_THREADS, docs/sweeps.md)",
                self.threads,
                super::MAX_THREADS
            );
        }
        for (name, v) in [
            ("--attitude-noise", self.attitude_noise),
            ("--position-noise", self.position_noise),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                bail!("{name} must be a finite number >= 0, got {v}");
            }
        }
        Ok(SweepConfig {
            trials: self.trials,
            seed: self.seed,
            disturbance: self.disturbance,
            mass: self.mass,
            inertia: self.inertia,
            attitude_bound: self.attitude_noise,
            position_sigma: self.position_noise,
            threads: self.threads,
        })
    }

    /// The controllers named by `--controllers`.
    pub fn kinds(&self) -> Result<Vec<ControllerKind>> {
        let mut kinds = Vec::new();
        for &k in &self.controllers {
            if !kinds.contains(&k) {
                kinds.push(k);
            }
        }
        if kinds.is_empty() {
            bail!("--controllers names no controller");
        }
        Ok(kinds)
    }
}

/// `amsim sweep`: run the sweep (or one shard of it) and write its outputs; or `merge`.
pub fn run(cmd: &SweepCmd) -> Result<ExitCode> {
    if let Some(SweepAction::Merge(m)) = &cmd.action {
        return super::merge::run(m);
    }
    let started = std::time::Instant::now();
    let cfg = cmd.config()?;
    let kinds = cmd.kinds()?;
    let shard = match &cmd.shard {
        None => None,
        Some(spec) => Some(resolve_shard(spec, cfg.trials)?),
    };
    let base = scenario_source::load(cmd.scenario.as_deref(), &cmd.overrides)?;
    let (duration, late) = (
        base.scenario.simulation.duration,
        base.scenario.metrics.stable_late_start,
    );
    if duration <= late {
        bail!(
            "the sweep judges the late stable window from metrics.stable_late_start = {late} s, \
             but simulation.duration is {duration} s"
        );
    }
    if !base.scenario.reference.phases.is_empty() {
        bail!(
            "the sweep judges position errors against the fixed set-points x_d, y_d, z_d of \
             [reference]; a scenario with [[reference.phases]] (such as `wall`) is not supported"
        );
    }
    std::fs::create_dir_all(&cmd.out)
        .with_context(|| format!("cannot create output directory {}", cmd.out.display()))?;
    // One writer per output directory, held until every file is written.
    let _lock = crate::atomic::OutLock::acquire(&cmd.out)?;
    let trials = shard.map_or(0..cfg.trials, |s| s.trials(cfg.trials));
    let jobs = (trials.len() * kinds.len()) as u64;
    let bar = indicatif::ProgressBar::new(jobs);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} runs ({per_sec}, eta {eta})",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let done = super::run_trials(&base.scenario, &cfg, &kinds, trials.clone(), &|| bar.inc(1));
    bar.finish_and_clear();
    let toml = base.scenario.to_toml();
    let table = match shard {
        Some(s) => {
            outputs::write_shard(&cmd.out, &cfg, &kinds, &toml, s, &done.results)?;
            None
        }
        None => Some(outputs::write_complete(
            &cmd.out,
            &cfg,
            &kinds,
            &toml,
            &done.results,
            &super::report::sweep_csv(&done.results, &cfg),
        )?),
    };
    let rate = Throughput::new(
        done.results.len() as u64,
        done.steps,
        done.threads,
        done.elapsed.as_secs_f64(),
        started.elapsed().as_secs_f64(),
    );
    rate.write(&cmd.out).with_context(|| {
        format!(
            "cannot write {}",
            cmd.out.join(super::throughput::FILE).display()
        )
    })?;
    let what = match shard {
        Some(s) => format!(
            "shard {s}: trials {}..{} of {}, {} runs",
            trials.start,
            trials.end,
            cfg.trials,
            done.results.len()
        ),
        None => format!(
            "{} runs ({} trials x {} controllers)",
            done.results.len(),
            cfg.trials,
            kinds.len()
        ),
    };
    if let Some(table) = table {
        print!("{table}");
    }
    println!(
        "{what} in {:.1} s on {} threads ({:.0} runs/s, {:.3e} steps/s); outputs written to {}{}",
        done.elapsed.as_secs_f64(),
        done.threads,
        rate.runs_per_s,
        rate.steps_per_s,
        cmd.out.display(),
        if shard.is_some() {
            " (combine the shards with `amsim sweep merge`)"
        } else {
            ""
        }
    );
    Ok(ExitCode::SUCCESS)
}

/// `spec` resolved from the process environment, checked against the sweep's `trials`.
fn resolve_shard(spec: &ShardSpec, trials: usize) -> Result<Shard> {
    let shard = spec
        .resolve(|var| std::env::var(var).ok())
        .map_err(anyhow::Error::msg)?;
    if shard.count > trials {
        bail!(
            "--shard {shard}: {} shards of {trials} trials would leave shards empty; use at \
             most {trials} shards (and >= 1000 runs each, see --help)",
            shard.count
        );
    }
    Ok(shard)
}
