//! The plant node (MODEL.md §7 steps 1 and 4): measures, publishes, waits for the command,
//! logs the row, integrates. In lockstep it waits for every command (watchdog 1 s); in realtime
//! it is the clock — sample k is released at `t0 + k·period` on the monotonic clock, and a
//! command that has not arrived `deadline` after the release is not waited for: the plant holds
//! the last command, counts a miss and moves on.

use super::context::Context;
use super::event_loop::{Flow, Node};
use super::plant_report::{Hists, PlantReport};
use crate::clock::{self, now_ns};
use crate::error::{IpcError, Result};
use crate::log::AsyncLog;
use crate::payload::{
    check_layout, CommandMsg, MeasurementMsg, TelemetryMsg, WireCommand, LAYOUT_VERSION,
};
use crate::role::Role;
use crate::services::{Intake, Outlet, TelemetryOutlet, COMMAND, MEASUREMENT};
use crate::spec::{Mode, Timing};
use amsim_controller::closed_loop::{assemble_sample, ControllerOutput, PlantStack};
use amsim_controller::Divergence;
use std::path::PathBuf;

/// How long after go the realtime clock starts (the other nodes are already waiting).
const REALTIME_LEAD_NS: u64 = 5_000_000;
/// Missed sample indices listed in the report.
const LISTED_MISSES: usize = 50;

/// The plant role. The log and the report are written in every case (end, divergence, stop,
/// watchdog).
pub struct PlantNode {
    outlet: Outlet<MeasurementMsg>,
    intake: Intake<CommandMsg>,
    telemetry: TelemetryOutlet,
    log: AsyncLog,
    plant: PlantStack,
    intervals: u64,
    mode: Mode,
    timing: Timing,
    report_path: PathBuf,
    report: PlantReport,
    hists: Hists,
    /// The sample under way.
    k: u64,
    /// The controller output applied over the current interval (lockstep: the last command;
    /// realtime: the last command that arrived in time).
    held: ControllerOutput,
    /// Realtime: the release time of sample 0, ns.
    t0: u64,
    /// When the loop started (after go), ns; `None` before.
    started: Option<u64>,
    divergence: Option<Divergence>,
}

impl Node for PlantNode {
    const ROLE: Role = Role::Plant;
    const WAITING_FOR: &'static str = "command from the controller";
    type Input = CommandMsg;

    fn open(ctx: &Context) -> Result<Self> {
        let outlet = Outlet::<MeasurementMsg>::open(&ctx.node, MEASUREMENT)?;
        let intake = Intake::<CommandMsg>::open(&ctx.node, COMMAND)?;
        let telemetry = TelemetryOutlet::open(&ctx.node)?;
        let log = AsyncLog::create(&ctx.spec.log_path)?;
        let plant = PlantStack::from_scenario(&ctx.scenario);
        let intervals = ctx.scenario.intervals();
        Ok(Self {
            outlet,
            intake,
            telemetry,
            log,
            plant,
            intervals,
            mode: ctx.spec.mode,
            timing: ctx.spec.timing,
            report_path: ctx.spec.report_path.clone(),
            report: PlantReport {
                samples_planned: intervals + 1,
                ..PlantReport::default()
            },
            hists: Hists::default(),
            k: 0,
            held: ControllerOutput::default(),
            t0: 0,
            started: None,
            divergence: None,
        })
    }

    fn start(&mut self) -> Result<Flow> {
        clock::tighten_timer_slack();
        let now = now_ns();
        self.started = Some(now);
        self.t0 = now + REALTIME_LEAD_NS;
        self.begin(0)
    }

    /// The command of the current sample (lockstep: older ones are skipped; realtime: they
    /// are late and counted).
    fn poll(&mut self) -> Result<Option<CommandMsg>> {
        while let Some(c) = self.intake.take()? {
            check_layout("the command", c.layout).map_err(reject)?;
            if c.k == self.k {
                self.hists.record(&c, now_ns());
                return Ok(Some(c));
            }
            if self.mode == Mode::Lockstep {
                // Each sample waits for its command: any other index is a broken controller.
                return Err(reject(format!(
                    "a command for sample {} while sample {} is under way (lockstep: the \
                     command must carry the index of the measurement it answers)",
                    c.k, self.k
                )));
            }
            self.report.late_commands += 1;
        }
        Ok(None)
    }

    fn on_input(&mut self, c: CommandMsg) -> Result<Flow> {
        self.held = c.output();
        self.end_sample()
    }

    /// Realtime: the command missed its deadline; hold the last one.
    fn on_deadline(&mut self, _done: u64) -> Result<Flow> {
        self.count_miss();
        self.end_sample()
    }

    fn on_stop(&mut self, _done: u64) -> Result<()> {
        Err(IpcError::Stopped {
            role: Role::Plant,
            after: self.k,
        })
    }

    fn finish(mut self, result: Result<()>) -> Result<()> {
        let Some(started) = self.started else {
            self.report.failure = Some(match &result {
                Err(IpcError::Stopped { .. }) => "stopped before the first sample".into(),
                Err(e) => e.to_string(),
                Ok(()) => "ended before the first sample".into(),
            });
            self.write_report()?;
            return result;
        };
        if self.mode == Mode::Realtime && matches!(result, Err(IpcError::Watchdog { .. })) {
            // The watchdog fired as the sample's deadline passed: that sample missed it too.
            self.count_miss();
        }
        let elapsed = (now_ns() - started) as f64 * 1e-9;
        let flushed = self.log.finish();
        let report = &mut self.report;
        report.rows_logged = self.log.rows();
        report.completed = report.rows_logged == report.samples_planned;
        report.loop_seconds = elapsed;
        report.samples_per_second = report.rows_logged as f64 / elapsed.max(1e-9);
        report.latency = self.hists.summary();
        report.telemetry_dropped = self.telemetry.dropped();
        report.divergence = self.divergence.as_ref().map(|d| d.to_string());
        if let Err(e) = &result {
            report.failure = Some(e.to_string());
        }
        if let Err(e) = &flushed {
            report.failure.get_or_insert_with(|| e.to_string());
        }
        self.write_report()?;
        result.and(flushed)
    }
}

impl PlantNode {
    /// Release sample `k` (realtime: at its time) and publish its measurement, with the
    /// command held over the previous interval.
    fn begin(&mut self, k: u64) -> Result<Flow> {
        self.k = k;
        let due_ns = match self.mode {
            Mode::Lockstep => None,
            Mode::Realtime => {
                let release = self.t0 + k * self.timing.period_ns;
                clock::sleep_until(release);
                self.hists.jitter.record_span(release, now_ns());
                Some(release + self.timing.deadline_ns)
            }
        };
        let meas = self.plant.measure(k);
        self.outlet.send(MeasurementMsg {
            layout: LAYOUT_VERSION,
            _pad: 0,
            k,
            t: meas.t,
            state: meas.state.0,
            force: meas.force,
            applied: WireCommand::from(self.held.command),
            sent_ns: now_ns(),
        })?;
        Ok(Flow::Next {
            done: k + 1,
            due_ns,
        })
    }

    /// Log the current sample with the held output and integrate past it (the in-process
    /// loop's `finish`); then begin the next sample, or finish.
    fn end_sample(&mut self) -> Result<Flow> {
        let (k, out) = (self.k, self.held);
        let meas = self.plant.measure(k);
        let truth = self.plant.truth(k);
        let row = assemble_sample(self.plant.plant().params(), &meas, &truth, &out);
        self.log.push(&row);
        self.telemetry.send(TelemetryMsg::new(k, &row))?;
        let step = if k < self.intervals {
            self.plant.advance(k, &out.command)
        } else {
            self.plant.check_command(k, &out.command)
        };
        if let Err(d) = step {
            self.divergence = Some(d);
            return Ok(Flow::Finished);
        }
        if k == self.intervals {
            return Ok(Flow::Finished);
        }
        self.begin(k + 1)
    }

    fn count_miss(&mut self) {
        self.report.deadline_misses += 1;
        if self.report.missed_samples.len() < LISTED_MISSES {
            self.report.missed_samples.push(self.k);
        }
    }

    fn write_report(&self) -> Result<()> {
        let path = &self.report_path;
        let text = serde_json::to_string_pretty(&self.report)
            .map_err(|e| IpcError::json("serializing the plant report", e))?;
        std::fs::write(path, text)
            .map_err(|e| IpcError::io(format!("writing {}", path.display()), e))
    }
}

/// The plant's rejection of a command from the controller.
fn reject(what: String) -> IpcError {
    IpcError::Protocol {
        role: Role::Plant,
        from: Role::Controller,
        what,
    }
}
