//! `amsim sweep`: arguments, the progress bar and the outputs of a Monte-Carlo sweep.

use super::{plots, report, Range, SweepConfig};
use crate::law_arg::LawParser;
use crate::scenario_source;
use amsim_controller::ControllerKind;
use anyhow::{bail, Context, Result};
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `amsim sweep`.
#[derive(Args, Clone, Debug)]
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
}

impl SweepCmd {
    /// The sweep configuration these arguments describe.
    pub fn config(&self) -> Result<SweepConfig> {
        if self.trials == 0 {
            bail!("--trials must be at least 1");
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

/// Run the sweep, print the summary, write `sweep.csv`, `summary.csv` and the plots.
pub fn run(cmd: &SweepCmd) -> Result<ExitCode> {
    let cfg = cmd.config()?;
    let kinds = cmd.kinds()?;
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
    let jobs = (cfg.trials * kinds.len()) as u64;
    let bar = indicatif::ProgressBar::new(jobs);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} runs ({per_sec}, eta {eta})",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let started = std::time::Instant::now();
    let results = super::run(&base.scenario, &cfg, &kinds, &|| bar.inc(1));
    bar.finish_and_clear();
    let elapsed = started.elapsed();
    let summaries = report::summarize(&results, &kinds);
    let table = report::table(&summaries, &cfg);
    let write = |name: &str, text: &str| {
        report::write(&cmd.out, name, text)
            .with_context(|| format!("cannot write {}", cmd.out.join(name).display()))
    };
    write("sweep.csv", &report::sweep_csv(&results, &cfg))?;
    write("summary.csv", &report::summary_csv(&summaries))?;
    write("scenario.toml", &base.scenario.to_toml())?;
    if let Err(e) = plots::write_all(&cmd.out, &results, &summaries) {
        tracing::warn!("{e}");
    }
    print!("{table}");
    println!(
        "{} runs ({} trials x {} controllers) in {:.1} s on {} threads; outputs written to {}",
        results.len(),
        cfg.trials,
        kinds.len(),
        elapsed.as_secs_f64(),
        match cfg.threads {
            0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
            n => n,
        },
        cmd.out.display()
    );
    Ok(ExitCode::SUCCESS)
}
