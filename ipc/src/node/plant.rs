//! The plant node (MODEL.md §7 steps 1 and 4): measures, publishes, waits for the command,
//! logs the row, integrates. In lockstep it waits for every command (watchdog 1 s); in realtime
//! it is the clock — sample k is released at `t0 + k·period` on the monotonic clock, and a
//! command that has not arrived `deadline` after the release is not waited for: the plant holds
//! the last command, counts a miss and moves on.

use super::Context;
use crate::clock::{self, now_ns};
use crate::error::{IpcError, Result};
use crate::log::AsyncLog;
use crate::payload::{CommandMsg, MeasurementMsg, WireCommand};
use crate::services::{Intake, Outlet, COMMAND, MEASUREMENT};
use crate::spec::{Mode, Role};
use crate::stats::{Latency, Summary};
use amsim_controller::closed_loop::{assemble_sample, ControllerOutput, PlantStack};
use amsim_controller::signals::Command;
use amsim_controller::Divergence;
use serde::{Deserialize, Serialize};
use std::time::Duration;

/// How long after go the realtime clock starts (the other nodes are already waiting).
const REALTIME_LEAD_NS: u64 = 5_000_000;
/// Missed sample indices listed in the report.
const LISTED_MISSES: usize = 50;

/// Latency distributions of one run, µs.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Latencies {
    /// Measurement published → command received by the plant (the full loop).
    pub sensor_to_actuator: Summary,
    /// Hop plant → observer (publish to wake-up).
    pub plant_to_observer: Summary,
    /// Observer wake-up → estimate published.
    pub observer_compute: Summary,
    /// Hop observer → controller.
    pub observer_to_controller: Summary,
    /// Controller wake-up → command published.
    pub controller_compute: Summary,
    /// Hop controller → plant.
    pub controller_to_plant: Summary,
    /// Realtime: how late the plant woke for each release.
    pub release_jitter: Summary,
}

/// What the plant reports at the end of a run (`plant-report.json`, merged into `run.json`).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct PlantReport {
    /// Rows a complete run logs (N + 1).
    pub samples_planned: u64,
    /// Rows logged.
    pub rows_logged: u64,
    /// Whether every planned sample was logged.
    pub completed: bool,
    /// The divergence that ended the run, if any.
    pub divergence: Option<String>,
    /// The failure that ended the run, if any.
    pub failure: Option<String>,
    /// Realtime: samples whose command missed its deadline (the last command was held).
    pub deadline_misses: u64,
    /// Realtime: the first missed sample indices.
    pub missed_samples: Vec<u64>,
    /// Realtime: commands that arrived after their deadline (discarded).
    pub late_commands: u64,
    /// Wall time from the first to the last sample, s.
    pub loop_seconds: f64,
    /// Samples per second of wall time.
    pub samples_per_second: f64,
    /// Latency distributions.
    pub latency: Latencies,
}

#[derive(Default)]
struct Hists {
    s2a: Latency,
    p2o: Latency,
    obs: Latency,
    o2c: Latency,
    ctl: Latency,
    c2p: Latency,
    jitter: Latency,
}

impl Hists {
    #[inline]
    fn record(&mut self, c: &CommandMsg, recv: u64) {
        let [meas_sent, obs_recv, est_sent] = c.chain_ns;
        self.s2a.record_span(meas_sent, recv);
        self.p2o.record_span(meas_sent, obs_recv);
        self.obs.record_span(obs_recv, est_sent);
        self.o2c.record_span(est_sent, c.ctl_recv_ns);
        self.ctl.record_span(c.ctl_recv_ns, c.sent_ns);
        self.c2p.record_span(c.sent_ns, recv);
    }

    fn summary(&self) -> Latencies {
        Latencies {
            sensor_to_actuator: self.s2a.summary(),
            plant_to_observer: self.p2o.summary(),
            observer_compute: self.obs.summary(),
            observer_to_controller: self.o2c.summary(),
            controller_compute: self.ctl.summary(),
            controller_to_plant: self.c2p.summary(),
            release_jitter: self.jitter.summary(),
        }
    }
}

/// Run the plant to the end of the scenario (or divergence, stop, watchdog). The log and the
/// report are written in every case.
pub fn run(ctx: &mut Context) -> Result<()> {
    let outlet = Outlet::<MeasurementMsg>::open(&ctx.node, MEASUREMENT)?;
    let intake = Intake::<CommandMsg>::open(&ctx.node, COMMAND)?;
    let mut log = AsyncLog::create(&ctx.spec.log_path)?;
    let mut plant = PlantStack::from_scenario(&ctx.scenario);
    let intervals = ctx.scenario.intervals();
    let mut report = PlantReport {
        samples_planned: intervals + 1,
        ..PlantReport::default()
    };
    let Some(_go) = ctx.handshake()? else {
        report.failure = Some("stopped before the first sample".into());
        write_report(ctx, &report)?;
        return Err(IpcError::Stopped {
            role: Role::Plant,
            after: 0,
        });
    };
    clock::tighten_timer_slack();
    let mut hists = Hists::default();
    let started = now_ns();
    let result = match ctx.spec.mode {
        Mode::Lockstep => lockstep(
            ctx, &outlet, &intake, &mut plant, &mut log, &mut hists, intervals,
        ),
        Mode::Realtime => realtime(
            ctx,
            &outlet,
            &intake,
            &mut plant,
            &mut log,
            &mut hists,
            intervals,
            &mut report,
        ),
    };
    let elapsed = (now_ns() - started) as f64 * 1e-9;
    let flushed = log.finish();
    report.rows_logged = log.rows();
    report.completed = report.rows_logged == report.samples_planned;
    report.loop_seconds = elapsed;
    report.samples_per_second = report.rows_logged as f64 / elapsed.max(1e-9);
    report.latency = hists.summary();
    let result = match result {
        Ok(Some(d)) => {
            report.divergence = Some(d.to_string());
            Ok(())
        }
        Ok(None) => Ok(()),
        Err(e) => {
            report.failure = Some(e.to_string());
            Err(e)
        }
    };
    if let Err(e) = &flushed {
        report.failure.get_or_insert_with(|| e.to_string());
    }
    write_report(ctx, &report)?;
    result.and(flushed)
}

fn write_report(ctx: &Context, report: &PlantReport) -> Result<()> {
    let path = &ctx.spec.report_path;
    let text = serde_json::to_string_pretty(report)
        .map_err(|e| IpcError::Spec(format!("cannot serialize the plant report: {e}")))?;
    std::fs::write(path, text).map_err(|e| IpcError::io(format!("writing {}", path.display()), e))
}

/// Publish the measurement of sample `k` (with the command held over the previous interval).
#[inline]
fn publish(
    outlet: &Outlet<MeasurementMsg>,
    plant: &PlantStack,
    k: u64,
    applied: &Command,
) -> Result<()> {
    let meas = plant.measure(k);
    outlet.send(MeasurementMsg {
        k,
        t: meas.t,
        state: meas.state.0,
        force: meas.force,
        applied: WireCommand::from(*applied),
        sent_ns: now_ns(),
    })
}

/// Log sample `k` and integrate past it (the in-process loop's `finish`).
#[inline]
fn log_and_advance(
    plant: &mut PlantStack,
    log: &mut AsyncLog,
    k: u64,
    intervals: u64,
    out: &ControllerOutput,
) -> Result<Option<Divergence>> {
    let meas = plant.measure(k);
    let truth = plant.truth(k);
    log.push(&assemble_sample(plant.plant().params(), &meas, &truth, out));
    if k < intervals {
        if let Err(d) = plant.advance(k, &out.command) {
            return Ok(Some(d));
        }
    } else if let Err(d) = plant.check_command(k, &out.command) {
        return Ok(Some(d));
    }
    Ok(None)
}

fn lockstep(
    ctx: &mut Context,
    outlet: &Outlet<MeasurementMsg>,
    intake: &Intake<CommandMsg>,
    plant: &mut PlantStack,
    log: &mut AsyncLog,
    hists: &mut Hists,
    intervals: u64,
) -> Result<Option<Divergence>> {
    let watchdog = ctx.watchdog();
    let mut applied = Command::default();
    for k in 0..=intervals {
        publish(outlet, plant, k, &applied)?;
        ctx.set_done(k + 1);
        let waited_since = std::time::Instant::now();
        let cmd = loop {
            if let Some(c) = intake.take()? {
                if c.k == k {
                    break c;
                }
                continue;
            }
            if ctx.should_stop() {
                return Err(IpcError::Stopped {
                    role: Role::Plant,
                    after: k,
                });
            }
            let waited = waited_since.elapsed();
            if waited >= watchdog {
                return Err(IpcError::Watchdog {
                    role: Role::Plant,
                    waiting_for: "command from the controller",
                    timeout_ms: watchdog.as_millis() as u64,
                    after: k,
                });
            }
            ctx.inbox.wait(watchdog - waited)?;
        };
        hists.record(&cmd, now_ns());
        let out = cmd.output();
        if let Some(d) = log_and_advance(plant, log, k, intervals, &out)? {
            return Ok(Some(d));
        }
        applied = out.command;
    }
    Ok(None)
}

#[allow(clippy::too_many_arguments)]
fn realtime(
    ctx: &mut Context,
    outlet: &Outlet<MeasurementMsg>,
    intake: &Intake<CommandMsg>,
    plant: &mut PlantStack,
    log: &mut AsyncLog,
    hists: &mut Hists,
    intervals: u64,
    report: &mut PlantReport,
) -> Result<Option<Divergence>> {
    let period = ctx.spec.timing.period_ns;
    let deadline = ctx.spec.timing.deadline_ns;
    let watchdog = ctx.spec.timing.watchdog_ns;
    let t0 = now_ns() + REALTIME_LEAD_NS;
    let mut held = ControllerOutput::default();
    let mut last_command_at = t0;
    for k in 0..=intervals {
        let release = t0 + k * period;
        clock::sleep_until(release);
        hists.jitter.record_span(release, now_ns());
        publish(outlet, plant, k, &held.command)?;
        ctx.set_done(k + 1);
        let due = release + deadline;
        let mut got = None;
        loop {
            while let Some(c) = intake.take()? {
                if c.k == k {
                    let recv = now_ns();
                    hists.record(&c, recv);
                    got = Some(c);
                } else {
                    report.late_commands += 1;
                }
            }
            if got.is_some() {
                break;
            }
            if ctx.should_stop() {
                return Err(IpcError::Stopped {
                    role: Role::Plant,
                    after: k,
                });
            }
            let now = now_ns();
            if now >= due {
                break;
            }
            ctx.inbox.wait(Duration::from_nanos(due - now))?;
        }
        match got {
            Some(c) => {
                held = c.output();
                last_command_at = now_ns();
            }
            None => {
                report.deadline_misses += 1;
                if report.missed_samples.len() < LISTED_MISSES {
                    report.missed_samples.push(k);
                }
                if now_ns().saturating_sub(last_command_at) >= watchdog {
                    return Err(IpcError::Watchdog {
                        role: Role::Plant,
                        waiting_for: "command from the controller",
                        timeout_ms: watchdog / 1_000_000,
                        after: k,
                    });
                }
            }
        }
        if let Some(d) = log_and_advance(plant, log, k, intervals, &held)? {
            return Ok(Some(d));
        }
    }
    Ok(None)
}
