//! The plant node (MODEL.md §7 steps 1 and 4): measures, publishes, waits for the command,
//! logs the row, integrates. In lockstep it waits for every command (watchdog 1 s); in realtime
//! it is the clock — sample k is released at `t0 + k·period` on the monotonic clock, and a
//! command that has not arrived `deadline` after the release is not waited for: the plant holds
//! the last command, counts a miss and moves on.
//!
//! Every command is checked against the run's [`Envelope`] before it is applied: a command
//! outside ends the run as the failure of the controller node that sent it (policy `stop`), or
//! is clamped and counted (policy `clamp`). A non-finite command that the controller's law
//! computed (marked so by the controller) is the law's divergence, as in the in-process loop.
//!
//! With a plant FMU in the run spec, the FMU is the plant (amsim_fmu_cosim's `PlantSide`, the
//! in-process master's calls): its outputs read at each sample, the command set and
//! `fmi2DoStep` over the interval.

use super::context::Context;
use super::event_loop::{Flow, Node};
use super::plant_report::{BadCommand, Hists, PlantReport};
use crate::clock::{self, now_ns};
use crate::error::{IpcError, Result};
use crate::log::AsyncLog;
use crate::payload::{
    check_layout, CommandMsg, MeasurementMsg, ProgressMsg, TelemetryMsg, WireCommand,
    LAYOUT_VERSION,
};
use crate::role::Role;
use crate::services::{
    self, Intake, Outlet, Svc, TelemetryOutlet, COMMAND, MEASUREMENT, PROGRESS_BOARD,
    PROGRESS_EVERY,
};
use crate::spec::{CommandPolicy, Envelope, Mode, Timing};
use amsim_controller::closed_loop::{assemble_sample, ControllerOutput};
use amsim_controller::Divergence;
use amsim_fmu_cosim::{PlantSide, Stop};
use amsim_plant::PlantParams;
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
    progress: ProgressBoard,
    log: AsyncLog,
    plant: PlantSide,
    /// The parameters of the log's derived columns.
    params: PlantParams,
    /// The sample period, s.
    h: f64,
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
    envelope: Envelope,
}

impl Node for PlantNode {
    const ROLE: Role = Role::Plant;
    const WAITING_FOR: &'static str = "command from the controller";
    type Input = CommandMsg;

    fn open(ctx: &Context) -> Result<Self> {
        let outlet = Outlet::<MeasurementMsg>::open(&ctx.node, MEASUREMENT)?;
        let intake = Intake::<CommandMsg>::open(&ctx.node, COMMAND)?;
        let telemetry = TelemetryOutlet::open(&ctx.node)?;
        let progress = ProgressBoard::open(&ctx.node)?;
        let log = AsyncLog::create(&ctx.spec.log_path)?;
        let fmu = super::fmu::open(ctx)?;
        let plant = PlantSide::new(&ctx.scenario, fmu.as_ref())?;
        let params = plant.params(&ctx.scenario);
        let intervals = ctx.scenario.intervals();
        Ok(Self {
            outlet,
            intake,
            telemetry,
            progress,
            log,
            plant,
            params,
            h: ctx.scenario.simulation.h,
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
            envelope: ctx
                .spec
                .envelope
                .unwrap_or_else(|| Envelope::default_for(&ctx.scenario)),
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
        match screen(&self.envelope, &c, self.k) {
            Screened::Apply { output, clamped } => {
                if clamped {
                    self.report.commands_clamped += 1;
                    self.report.first_clamped_sample.get_or_insert(self.k);
                }
                self.held = output;
                self.end_sample()
            }
            Screened::Refuse(bad) => {
                self.report.bad_command = Some(bad);
                Ok(Flow::Finished)
            }
        }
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
        self.progress
            .write(report.rows_logged, report, &self.hists, now_ns());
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

/// The plant's writer of `amsim/progress` ([`ProgressMsg`]), refreshed at most every
/// [`PROGRESS_EVERY`].
struct ProgressBoard {
    entry: iceoryx2::port::writer::EntryHandleMut<Svc, u64, ProgressMsg>,
    next_ns: u64,
    _board: iceoryx2::service::port_factory::blackboard::PortFactory<Svc, u64>,
}

impl ProgressBoard {
    fn open(node: &iceoryx2::node::Node<Svc>) -> Result<Self> {
        let board = services::open_board(node, PROGRESS_BOARD)?;
        let entry = services::board_writer::<ProgressMsg>(&board, PROGRESS_BOARD)?;
        Ok(Self {
            entry,
            next_ns: 0,
            _board: board,
        })
    }

    /// Whether the board is due for a refresh at `now` (monotonic ns).
    #[inline]
    fn due(&self, now: u64) -> bool {
        now >= self.next_ns
    }

    /// Publish `done` rows and the counters and latency so far.
    fn write(&mut self, done: u64, report: &PlantReport, hists: &Hists, now: u64) {
        let [count, p50, p99, p999, max] = hists.sensor_to_actuator_ns();
        self.entry.update_with_copy(ProgressMsg {
            layout: LAYOUT_VERSION,
            _pad: 0,
            done,
            deadline_misses: report.deadline_misses,
            late_commands: report.late_commands,
            latency_count: count,
            latency_p50_ns: p50,
            latency_p99_ns: p99,
            latency_p999_ns: p999,
            latency_max_ns: max,
            updated_ns: now,
        });
        self.next_ns = now + PROGRESS_EVERY.as_nanos() as u64;
    }
}

/// What the plant does with a command ([`screen`]).
#[derive(Debug, Clone, PartialEq)]
pub enum Screened {
    /// Apply this output (`clamped`: its command was clamped to the envelope).
    Apply {
        /// The output to hold over the sample.
        output: ControllerOutput,
        /// Whether the command was clamped.
        clamped: bool,
    },
    /// Refuse it: the run ends as the failure of the node that sent it.
    Refuse(BadCommand),
}

/// Check the command `c` received for sample `k` against `envelope`: inside, it is applied;
/// outside, it is clamped (policy clamp, finite inputs) or refused. A non-finite command that
/// the controller's own law computed (`law_diverged`) is applied: the plant then reports the
/// law's divergence, as the in-process loop does.
pub fn screen(envelope: &Envelope, c: &CommandMsg, k: u64) -> Screened {
    const INPUTS: [&str; 4] = ["U1", "U2", "U3", "U4"];
    let mut output = c.output();
    let Some((i, value)) = envelope.violation(&output.command.u) else {
        return Screened::Apply {
            output,
            clamped: false,
        };
    };
    let non_finite = output.command.u.iter().any(|v| !v.is_finite());
    if non_finite && c.law_diverged != 0 {
        return Screened::Apply {
            output,
            clamped: false,
        };
    }
    if !non_finite && envelope.policy == CommandPolicy::Clamp {
        output.command.u = envelope.clamp(output.command.u);
        return Screened::Apply {
            output,
            clamped: true,
        };
    }
    // Name the first non-finite input if there is one, else the first one outside.
    let (i, value) = output
        .command
        .u
        .iter()
        .position(|v| !v.is_finite())
        .map_or((i, value), |j| (j, output.command.u[j]));
    Screened::Refuse(BadCommand {
        from: Role::Controller,
        sample: k,
        t: c.t,
        input: INPUTS[i].to_string(),
        value,
        limit: envelope.limit(i),
    })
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
        let meas = self.plant.measurement(k, k as f64 * self.h)?;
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
        let t = k as f64 * self.h;
        let reading = self.plant.measure(k, t)?;
        let mut row = assemble_sample(&self.params, &reading.meas, &reading.truth, &out);
        if let Some(f) = reading.force_f {
            row.F = f;
        }
        self.log.push(&row);
        self.telemetry.send(TelemetryMsg::new(k, &row))?;
        let now = now_ns();
        if self.progress.due(now) {
            self.progress.write(k + 1, &self.report, &self.hists, now);
        }
        let fmu_state = match &self.plant {
            // A plant FMU's state is checked as the in-process master checks it.
            PlantSide::Fmu(_) => reading.truth.state.first_non_finite(),
            PlantSide::Native(_) => None,
        };
        let step = match fmu_state {
            Some(channel) => Err(Stop::Diverged(Divergence { t, k, channel })),
            None if k < self.intervals => self.plant.advance(k, t, self.h, &out.command),
            None => self
                .plant
                .check_last(k, t, &out.command)
                .map_err(Stop::from),
        };
        match step {
            Ok(()) => {}
            Err(Stop::Diverged(d)) => {
                self.divergence = Some(d);
                return Ok(Flow::Finished);
            }
            Err(Stop::Fmu(e)) => return Err(e.into()),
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

#[cfg(test)]
mod tests {
    use super::*;

    fn command(u: [f64; 4], law_diverged: bool) -> CommandMsg {
        CommandMsg {
            k: 7,
            t: 0.007,
            command: WireCommand { u, virt: [0.0; 3] },
            law_diverged: u8::from(law_diverged),
            ..CommandMsg::default()
        }
    }

    const ENVELOPE: Envelope = Envelope {
        max_thrust: 100.0,
        max_torque: 10.0,
        policy: CommandPolicy::Stop,
    };

    #[test]
    fn commands_inside_the_envelope_are_applied_unchanged() {
        let c = command([50.0, 1.0, -2.0, 3.0], false);
        let Screened::Apply { output, clamped } = screen(&ENVELOPE, &c, 7) else {
            panic!("refused")
        };
        assert!(!clamped);
        assert_eq!(output.command.u, [50.0, 1.0, -2.0, 3.0]);
    }

    #[test]
    fn a_bad_command_is_blamed_on_the_node_that_sent_it_not_on_the_law() {
        // Non-finite, not computed by the controller's law (no mark): refused, even with clamp.
        for policy in [CommandPolicy::Stop, CommandPolicy::Clamp] {
            let e = Envelope { policy, ..ENVELOPE };
            let Screened::Refuse(bad) = screen(&e, &command([1.0, 0.0, f64::NAN, 0.0], false), 7)
            else {
                panic!("a NaN command was applied");
            };
            assert_eq!(
                (bad.from, bad.sample, bad.input.as_str()),
                (Role::Controller, 7, "U3")
            );
            let msg = bad.describe();
            assert!(
                msg.contains("non-finite") && msg.contains("U3 = NaN"),
                "{msg}"
            );
            assert!(!msg.contains("diverged"), "{msg}");
        }
        // Finite but absurd (U1 = 1e12): refused under stop, with the limit.
        let Screened::Refuse(bad) = screen(&ENVELOPE, &command([1e12, 0.0, 0.0, 0.0], false), 7)
        else {
            panic!("U1 = 1e12 was applied");
        };
        assert_eq!(
            (bad.input.as_str(), bad.value, bad.limit),
            ("U1", 1e12, 100.0)
        );
        assert!(
            bad.describe().contains("outside the envelope"),
            "{}",
            bad.describe()
        );
        // The law's own divergence (marked) is applied: the plant reports it as a divergence.
        let c = command([f64::NAN, 0.0, 0.0, 0.0], true);
        assert!(matches!(
            screen(&ENVELOPE, &c, 7),
            Screened::Apply { clamped: false, .. }
        ));
    }

    #[test]
    fn the_clamp_policy_clamps_each_input_to_its_limit() {
        let e = Envelope {
            policy: CommandPolicy::Clamp,
            ..ENVELOPE
        };
        let Screened::Apply { output, clamped } =
            screen(&e, &command([1e12, -30.0, 5.0, 11.0], false), 7)
        else {
            panic!("refused")
        };
        assert!(clamped);
        assert_eq!(output.command.u, [100.0, -10.0, 5.0, 10.0]);
    }
}
