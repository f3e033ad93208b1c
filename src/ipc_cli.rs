//! CLI glue of the multi-process runtime (crate `amsim-ipc`): `amsim run` (the orchestrator)
//! and `amsim node {plant,observer,controller}` (one role per process).
//!
//! The plant node writes a binary log; this glue turns it into `<out>/<controller>.csv` with
//! [`crate::csv`], the same writer `amsim simulate` uses, and writes `<out>/run.json`.

use crate::law_arg::LawParser;
use crate::scenario_source;
use amsim_controller::ControllerKind;
use amsim_ipc::spec::{CommandPolicy, Envelope, Mode, Placement, Timing};
use amsim_ipc::Role;
use amsim_ipc::RunOptions;
use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// Pacing mode (CLI form).
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ModeArg {
    /// As fast as possible, each sample waits for its predecessor; bit-identical to
    /// `amsim simulate`.
    Lockstep,
    /// The plant is the clock (absolute deadlines); late commands are not waited for.
    Realtime,
}

/// What the plant does with a command outside the envelope (CLI form).
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum BadCommandArg {
    /// End the run (exit 1), naming the node that sent the command and the sample.
    Stop,
    /// Clamp each input to its limit, apply it, count it in run.json (non-finite: stop).
    Clamp,
}

/// A node role (CLI form).
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum RoleArg {
    /// Plant: integrates the dynamics, paces realtime runs, writes the log.
    Plant,
    /// Observer: the extended state observers.
    Observer,
    /// Controller: the control law.
    Controller,
    /// The orchestrator's iceoryx2 side (started by `amsim run`; not a node of the loop).
    #[value(hide = true)]
    Hub,
}

/// `amsim run`.
#[derive(Debug, Clone, Args)]
pub struct RunCmd {
    /// lockstep: as fast as possible, bit-identical to `amsim simulate`; realtime: the plant
    /// paces the loop on the monotonic clock.
    #[arg(long, value_enum, default_value_t = ModeArg::Lockstep)]
    pub mode: ModeArg,
    /// The control law (any case).
    #[arg(long, short, value_parser = LawParser, default_value_t = ControllerKind::PAPER)]
    pub controller: ControllerKind,
    /// Scenario: an embedded name (paper) or a TOML file.
    #[arg(long, short)]
    pub scenario: Option<String>,
    /// Override one scenario key, e.g. --set simulation.duration=2 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Output directory (`<controller>.csv`, `run.json`).
    #[arg(long, short, default_value = "out")]
    pub out: PathBuf,
    /// Realtime sample period in µs (1000 = 1 kHz).
    #[arg(long, default_value_t = 1000)]
    pub period_us: u64,
    /// Realtime command deadline after each release, µs (default: half the period).
    #[arg(long)]
    pub deadline_us: Option<u64>,
    /// Watchdog: silence after which a node is declared dead, ms (default 1000 in lockstep,
    /// 100 in realtime; up to 3 600 000). A stall of the whole machine does not count.
    #[arg(long)]
    pub watchdog_ms: Option<u64>,
    /// CPU placement: `none`, `same` (all nodes on the last CPU), `same:N`, `split`
    /// (plant alone, observer + controller on the other CPU), or a list like
    /// `plant=0,observer=1,controller=1`. Default: `same` (the fastest here, see docs/ipc.md).
    #[arg(long, default_value = "same")]
    pub pin: String,
    /// Command envelope: largest |U1| the plant accepts, N (default: 1000 × the scenario's m g).
    #[arg(long, value_name = "N")]
    pub max_thrust: Option<f64>,
    /// Command envelope: largest |U2|, |U3|, |U4| the plant accepts, N (default: 100 000 × m g).
    #[arg(long, value_name = "N")]
    pub max_torque: Option<f64>,
    /// What the plant does with a command outside the envelope (or non-finite).
    #[arg(long, value_enum, default_value_t = BadCommandArg::Stop)]
    pub bad_command: BadCommandArg,
    /// Run the nodes under SCHED_FIFO at this priority (1–99) where permitted.
    #[arg(long, value_parser = clap::value_parser!(i32).range(1..=99))]
    pub fifo: Option<i32>,
    /// Run in the named iceoryx2 domain NAME (prefix `amsim-NAME_`, root
    /// `$TMPDIR/amsim-iceoryx2/amsim-NAME/`) so that outside processes can join; default: a
    /// unique domain. The domain is printed on stderr and written to OUT/domain.json before go.
    #[arg(long, value_name = "NAME")]
    pub domain: Option<String>,
    /// Let an outside process play this role (docs/ipc-protocol.md): amsim starts only the
    /// other nodes and waits for it to join.
    #[arg(long, value_enum, value_name = "ROLE")]
    pub external: Option<ExternalArg>,
    /// How long the external process (and the taps of --wait-for-taps) get to join, s.
    #[arg(long, default_value_t = 30.0)]
    pub join_timeout_s: f64,
    /// Do not start before N subscribers are attached to `amsim/telemetry` (in lockstep a tap
    /// that keeps up then sees every row).
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub wait_for_taps: usize,
    /// Do not run: turn the plant log that a killed `amsim run` left in DIR/.amsim-run-*/
    /// into the CSV and run.json it would have written (marked recovered), then remove it.
    #[arg(long, value_name = "DIR")]
    pub recover: Option<PathBuf>,
    /// No progress line (it is shown only when stderr is a terminal).
    #[arg(long, short)]
    pub quiet: bool,
    /// An imported FMU as the controller node's law or as the plant node (docs/fmu-import.md).
    #[command(flatten)]
    pub fmu: crate::fmu_cli::FmuArgs,
}

/// A role an outside process may play (CLI form).
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ExternalArg {
    /// The plant: publishes measurements, takes commands, logs nothing (amsim's CSV is empty).
    Plant,
    /// The observer: publishes the estimates.
    Observer,
    /// The controller: publishes the commands.
    Controller,
}
/// The longest `--watchdog-ms` (one hour).
pub const WATCHDOG_MAX_MS: u64 = 3_600_000;

/// `amsim node <role>`.
#[derive(Debug, Clone, Args)]
pub struct NodeCmd {
    /// Which node.
    #[arg(value_enum)]
    pub role: RoleArg,
    /// The run specification written by `amsim run`.
    #[arg(long)]
    pub spec: PathBuf,
}

/// Parse a `--pin` value for a machine with `cpus` CPUs.
pub fn parse_pin(spec: &str, cpus: usize) -> Result<[Option<usize>; 3]> {
    let last = cpus.saturating_sub(1);
    let check = |c: usize| -> Result<usize> {
        if c >= cpus {
            bail!("--pin: CPU {c} does not exist (this machine has {cpus})");
        }
        Ok(c)
    };
    Ok(match spec {
        "none" => [None; 3],
        "same" => [Some(last); 3],
        "split" if cpus >= 2 => [Some(0), Some(1), Some(1)],
        "split" => bail!("--pin split needs two CPUs"),
        s if s.starts_with("same:") => {
            let c: usize = s[5..]
                .parse()
                .with_context(|| format!("--pin {s}: not a CPU number"))?;
            [Some(check(c)?); 3]
        }
        list => {
            let mut out = [None; 3];
            for item in list.split(',') {
                let (role, cpu) = item.split_once('=').with_context(|| {
                    format!("--pin `{spec}`: expected none, same, same:N, split or role=CPU,…")
                })?;
                let r = Role::ALL
                    .into_iter()
                    .find(|r| r.name() == role.trim())
                    .with_context(|| format!("--pin: unknown node `{role}`"))?;
                let c: usize = cpu
                    .trim()
                    .parse()
                    .with_context(|| format!("--pin {item}: not a CPU number"))?;
                out[r.index()] = Some(check(c)?);
            }
            out
        }
    })
}

/// `amsim node <role> --spec FILE`: run one node. Exit 0 when done, 4 when its watchdog fired
/// (upstream silent), 1 on any other failure.
pub fn node(cmd: &NodeCmd) -> Result<ExitCode> {
    let role = match cmd.role {
        RoleArg::Plant => Role::Plant,
        RoleArg::Observer => Role::Observer,
        RoleArg::Controller => Role::Controller,
        RoleArg::Hub => {
            return Ok(ExitCode::from(
                amsim_ipc::orchestrator::hub_process::main_exit_code(&cmd.spec),
            ))
        }
    };
    Ok(ExitCode::from(amsim_ipc::node::main_exit_code(
        role, &cmd.spec,
    )))
}

/// `amsim run`: the orchestrator. Exit 0 on success, 3 if the run diverged (like
/// `amsim simulate`), 1 if a node failed (the partial log is still written), 130 if
/// interrupted.
pub fn run(cmd: &RunCmd) -> Result<ExitCode> {
    // One process per output directory (a live run's scratch log is not a leftover).
    let dir = cmd.recover.as_ref().unwrap_or(&cmd.out);
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let _lock = crate::atomic::OutLock::acquire(dir)?;
    if let Some(dir) = &cmd.recover {
        return recover(dir, true);
    }
    if !amsim_ipc::orchestrator::recover::leftovers(&cmd.out).is_empty() {
        // Never start over the only copy of a killed run's rows: recover them, and let the
        // user start the new run knowingly.
        recover(&cmd.out, false)?;
        eprintln!(
            "error: not started: {} held the log of a killed run (recovered above); run again \
             to start a new run",
            cmd.out.display()
        );
        return Ok(ExitCode::FAILURE);
    }
    let loaded = scenario_source::load(cmd.scenario.as_deref(), &cmd.overrides)?;
    let mode = match cmd.mode {
        ModeArg::Lockstep => Mode::Lockstep,
        ModeArg::Realtime => Mode::Realtime,
    };
    let defaults = Timing::default_for(mode);
    if cmd.period_us == 0 {
        bail!("--period-us must be positive");
    }
    let period_ns = cmd.period_us * 1000;
    let deadline_ns = cmd.deadline_us.map_or(period_ns / 2, |d| d * 1000);
    if deadline_ns == 0 || deadline_ns > period_ns {
        bail!("--deadline-us must be within (0, period]");
    }
    let watchdog_ns = match cmd.watchdog_ms {
        Some(0) => bail!("--watchdog-ms must be positive"),
        Some(ms) if ms > WATCHDOG_MAX_MS => {
            bail!("--watchdog-ms {ms}: at most {WATCHDOG_MAX_MS} ms (one hour)")
        }
        Some(ms) => ms * 1_000_000,
        None => defaults.watchdog_ns,
    };
    if mode == Mode::Realtime && watchdog_ns < 2 * period_ns {
        bail!("--watchdog-ms must cover at least two periods");
    }
    let placement = Placement {
        cpu: parse_pin(&cmd.pin, amsim_ipc::sched::available_cpus())?,
        fifo: cmd.fifo,
    };
    let envelope = envelope(cmd, &loaded.scenario)?;
    // Open and wire the FMUs here, so that every problem is one error before a node starts;
    // the nodes open them again from the spec.
    let (name, label) = {
        let fmus = crate::fmu_cli::prepare(&cmd.fmu, &loaded.scenario)?;
        match &fmus.controller {
            Some(p) => {
                let mut name = crate::study::file_safe(p.label());
                if ControllerKind::ALL.iter().any(|k| k.name() == name) {
                    name = format!("fmu_{name}");
                }
                (name, p.label().to_string())
            }
            None => (
                cmd.controller.name().to_string(),
                cmd.controller.label().to_string(),
            ),
        }
    };
    let fmus = amsim_ipc::spec::NodeFmus {
        controller: crate::fmu_cli::spec_of(&cmd.fmu, crate::fmu_side::Role::Controller)?,
        plant: crate::fmu_cli::spec_of(&cmd.fmu, crate::fmu_side::Role::Plant)?,
        csv_name: cmd.fmu.controller_fmu.as_ref().map(|_| name.clone()),
    };
    match (cmd.external, &fmus.controller, &fmus.plant) {
        (Some(ExternalArg::Controller), Some(_), _) => {
            bail!("--controller-fmu and --external controller: the controller is one or the other")
        }
        (Some(ExternalArg::Plant), _, Some(_)) => {
            bail!("--plant-fmu and --external plant: the plant is one or the other")
        }
        _ => {}
    }
    std::fs::create_dir_all(&cmd.out).with_context(|| format!("creating {}", cmd.out.display()))?;
    if !(cmd.join_timeout_s > 0.0 && cmd.join_timeout_s <= 3600.0) {
        bail!("--join-timeout-s must be within (0, 3600]");
    }
    if let Some(name) = &cmd.domain {
        amsim_ipc::domain::check_name(name)?;
    }
    let join_timeout = Duration::from_secs_f64(cmd.join_timeout_s);
    let opts = RunOptions {
        mode,
        controller: cmd.controller,
        scenario: loaded.scenario,
        out_dir: cmd.out.clone(),
        timing: Timing {
            period_ns,
            deadline_ns,
            watchdog_ns,
        },
        placement,
        exe: std::env::current_exe().context("locating the amsim executable")?,
        handshake_timeout: Duration::from_secs(20),
        service: amsim_ipc::ServiceOptions {
            domain: cmd.domain.clone(),
            external: cmd.external.map(|e| match e {
                ExternalArg::Plant => Role::Plant,
                ExternalArg::Observer => Role::Observer,
                ExternalArg::Controller => Role::Controller,
            }),
            join_timeout,
            wait_for_taps: cmd.wait_for_taps,
        },
        envelope: Some(envelope),
        fmus,
    };
    let csv_path = cmd.out.join(format!("{name}.csv"));
    let json_path = cmd.out.join("run.json");
    // The outputs are written while the plant's log still exists: if writing fails, the log
    // stays for `--recover`.
    let mut bar: Option<indicatif::ProgressBar> = None;
    let show = crate::progress::wanted(cmd.quiet);
    let mut on_progress = |p: &amsim_ipc::orchestrator::RunProgress| {
        let b = bar.get_or_insert_with(|| {
            crate::progress::bar(
                p.planned,
                &format!(
                    "{} run [{{bar}}] {{pos}}/{{len}} samples{{msg}}, eta {{eta}}",
                    mode.name()
                ),
                true,
            )
        });
        b.set_position(p.done);
        b.set_message(progress_message(mode, p));
    };
    let observer: Option<&mut dyn FnMut(&amsim_ipc::orchestrator::RunProgress)> =
        if show { Some(&mut on_progress) } else { None };
    let result = amsim_ipc::orchestrator::run_observed(&opts, observer, |outcome| {
        crate::csv::write_file(&csv_path, &outcome.rows)
            .with_context(|| format!("writing {}", csv_path.display()))?;
        write_json(&json_path, &outcome.report)
    });
    if let Some(b) = bar.take() {
        b.finish_and_clear();
    }
    let (outcome, saved) = result?;
    saved?;

    let r = &outcome.report;
    if let Some(p) = &r.plant {
        println!(
            "{} run of {}: {} of {} samples in {:.3} s ({:.0} samples/s)",
            mode.name(),
            label,
            p.rows_logged,
            p.samples_planned,
            p.loop_seconds,
            p.samples_per_second
        );
        let s = &p.latency.sensor_to_actuator;
        println!(
            "sensor-to-actuator latency: p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs",
            s.p50_us, s.p99_us, s.p999_us, s.max_us
        );
        if p.commands_clamped > 0 {
            println!(
                "commands clamped to the envelope: {} (first at sample {})",
                p.commands_clamped,
                p.first_clamped_sample.unwrap_or(0)
            );
        }
        if mode == Mode::Realtime {
            println!(
                "deadline misses: {} ({} late commands); other processes used {:.0}% of the CPUs",
                p.deadline_misses,
                p.late_commands,
                r.load.others_fraction * 100.0
            );
        }
    }
    println!(
        "outputs written to {} and {}",
        csv_path.display(),
        json_path.display()
    );
    if r.files_left > 0 {
        tracing::warn!(
            files = r.files_left,
            "shared-memory files of this run remain"
        );
    }
    if let Some(s) = &r.machine_stall {
        eprintln!(
            "warning: machine stall: every node stopped running for {:.3} s at once (the \
             machine or VM was paused or starved, not a node failure; each node's longest \
             stall in run.json)",
            s.seconds
        );
    }
    if let Some(why) = &r.shared_memory_fault {
        eprintln!(
            "warning: the run's shared memory was damaged by another process or a crash \
             ({why}); the nodes were stopped by signal"
        );
    }
    if let Some(f) = &r.failure {
        eprintln!(
            "error: {f}; the {} rows logged until then are in {}",
            outcome.rows.len(),
            csv_path.display()
        );
        return Ok(ExitCode::FAILURE);
    }
    if r.interrupted {
        eprintln!(
            "interrupted; the {} rows logged until then are written",
            outcome.rows.len()
        );
        return Ok(ExitCode::from(130));
    }
    if let Some(d) = r.plant.as_ref().and_then(|p| p.divergence.as_ref()) {
        eprintln!("error: {label} {d}; the rows up to then are written");
        return Ok(ExitCode::from(3));
    }
    Ok(ExitCode::SUCCESS)
}

/// The part of `amsim run`'s progress line after the sample count: misses so far (realtime)
/// and the sensor-to-actuator p99 so far, from the plant's progress board.
pub fn progress_message(mode: Mode, p: &amsim_ipc::orchestrator::RunProgress) -> String {
    let Some(b) = &p.board else {
        return String::new();
    };
    let mut s = String::new();
    if mode == Mode::Realtime {
        s.push_str(&format!(", {} deadline misses", b.deadline_misses));
    }
    if b.latency_count > 0 {
        s.push_str(&format!(
            ", sensor-to-actuator p99 {:.1} µs",
            b.latency_p99_ns as f64 / 1000.0
        ));
    }
    s
}

/// The command envelope of `cmd` for `scenario` (its default where a limit is not given).
fn envelope(cmd: &RunCmd, scenario: &amsim_controller::Scenario) -> Result<Envelope> {
    let mut e = Envelope::default_for(scenario);
    for (flag, given, slot) in [
        ("--max-thrust", cmd.max_thrust, &mut e.max_thrust),
        ("--max-torque", cmd.max_torque, &mut e.max_torque),
    ] {
        if let Some(v) = given {
            if !(v.is_finite() && v > 0.0) {
                bail!("{flag} {v}: must be a finite number > 0");
            }
            *slot = v;
        }
    }
    e.policy = match cmd.bad_command {
        BadCommandArg::Stop => CommandPolicy::Stop,
        BadCommandArg::Clamp => CommandPolicy::Clamp,
    };
    Ok(e)
}

fn write_json(path: &std::path::Path, value: &impl serde::Serialize) -> Result<()> {
    let json = serde_json::to_string_pretty(value).context("serializing run.json")?;
    std::fs::write(path, json + "\n").with_context(|| format!("writing {}", path.display()))
}

/// `amsim run --recover DIR` (`explicit`) or the start of `amsim run` in a directory with a
/// leftover: write the CSV and `run.json` that each killed run in `dir` would have written
/// (marked recovered), say so on stderr, and remove its scratch directory.
fn recover(dir: &std::path::Path, explicit: bool) -> Result<ExitCode> {
    use amsim_ipc::orchestrator::recover::{leftovers, recover};
    let found = leftovers(dir);
    if found.is_empty() && explicit {
        eprintln!("nothing to recover in {}", dir.display());
    }
    let mut written = std::collections::BTreeSet::new();
    for left in &found {
        let rec = match recover(left) {
            Ok(r) => r,
            Err(e) => {
                // No spec or no log: the run died before it logged anything.
                eprintln!("removing {} (nothing to recover: {e})", left.dir.display());
                left.remove()?;
                continue;
            }
        };
        let name = match &rec.report.fmus.csv_name {
            Some(n) => n.clone(),
            None => rec.report.controller.name().to_string(),
        };
        if !written.insert(name.clone()) {
            eprintln!(
                "{} is another killed run of {name}; recover it after moving the first one's \
                 outputs (amsim run --recover {})",
                left.dir.display(),
                dir.display()
            );
            continue;
        }
        let csv_path = dir.join(format!("{name}.csv"));
        let json_path = dir.join("run.json");
        crate::csv::write_file(&csv_path, &rec.rows)
            .with_context(|| format!("writing {}", csv_path.display()))?;
        write_json(&json_path, &rec.report)?;
        left.remove()?;
        eprintln!(
            "recovered {} rows of the killed run {} (orchestrator pid {}) into {} and {} \
             (marked recovered)",
            rec.rows.len(),
            left.prefix,
            left.owner_pid,
            csv_path.display(),
            json_path.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_progress_message_says_misses_in_realtime_and_the_p99_so_far() {
        use amsim_ipc::orchestrator::RunProgress;
        use amsim_ipc::payload::ProgressMsg;
        let mut p = RunProgress {
            done: 10,
            planned: 100,
            board: None,
        };
        assert_eq!(progress_message(Mode::Realtime, &p), "");
        p.board = Some(ProgressMsg {
            layout: 1,
            deadline_misses: 4,
            latency_count: 9,
            latency_p99_ns: 81_240,
            ..ProgressMsg::default()
        });
        assert_eq!(
            progress_message(Mode::Realtime, &p),
            ", 4 deadline misses, sensor-to-actuator p99 81.2 µs"
        );
        assert_eq!(
            progress_message(Mode::Lockstep, &p),
            ", sensor-to-actuator p99 81.2 µs"
        );
    }

    #[test]
    fn pin_specs_parse_and_bad_ones_are_rejected() {
        assert_eq!(parse_pin("none", 2).unwrap(), [None; 3]);
        assert_eq!(parse_pin("same", 2).unwrap(), [Some(1); 3]);
        assert_eq!(parse_pin("same:0", 2).unwrap(), [Some(0); 3]);
        assert_eq!(parse_pin("split", 2).unwrap(), [Some(0), Some(1), Some(1)]);
        assert_eq!(parse_pin("observer=1", 2).unwrap(), [None, Some(1), None]);
        assert!(parse_pin("same:7", 2).is_err());
        assert!(parse_pin("pilot=0", 2).is_err());
        assert!(parse_pin("bogus", 2).is_err());
    }
}
