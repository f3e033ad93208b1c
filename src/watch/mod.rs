//! `amsim watch [--domain NAME]`: look at a live run from another terminal.
//!
//! Without a domain it lists the live named domains. With one it joins the run's iceoryx2
//! domain as a reader only ([`source`]: a subscriber of `amsim/telemetry` and readers of the
//! control, status and progress blackboards), accumulates the rows ([`model`]) and shows them
//! ([`view`]): a ratatui view on a terminal, redrawn a few times per second, or one plain line
//! per redraw when stdout is not a terminal (`--plain`). It ends when the run ends (its last
//! row, the orchestrator's stop, the plant's end, or the orchestrator gone), on `q` / Ctrl-C
//! or SIGINT / SIGTERM, and prints a last summary.
//!
//! CPU: between reads the watch sleeps (in the terminal's input poll): 1 ms in lockstep, where
//! the plant waits for a full telemetry buffer of a tap (docs/ipc.md), 20 ms in realtime,
//! where the oldest rows are dropped for a slow reader instead.

pub mod model;
pub mod source;
pub mod view;

use amsim_ipc::payload::{Phase, ProgressMsg, StatusMsg};
use amsim_ipc::Role;
use anyhow::{Context, Result};
use clap::Args;
use model::Model;
use source::{LiveDomain, Source};
use std::io::IsTerminal;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// `amsim watch`.
#[derive(Debug, Clone, Args)]
pub struct WatchCmd {
    /// The run's domain (`amsim run --domain NAME`); without it, list the live domains.
    #[arg(long, value_name = "NAME")]
    pub domain: Option<String>,
    /// Redraw period, ms (50 to 10 000).
    #[arg(long, default_value_t = 250, value_parser = clap::value_parser!(u64).range(50..=10_000))]
    pub interval_ms: u64,
    /// Print one plain line per redraw instead of the terminal view (the default when stdout
    /// is not a terminal).
    #[arg(long)]
    pub plain: bool,
}

/// After the run said stop, how long the watch still drains rows already published.
const DRAIN_AFTER_STOP: Duration = Duration::from_millis(200);

/// Whether colour is wanted (`NO_COLOR` set and not empty turns it off, no-color.org).
pub fn colour() -> bool {
    std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty())
}

/// Run `amsim watch`. Exit 0 when the run ended or the user quit, 1 when the domain does not
/// exist or speaks another layout version.
pub fn run(cmd: &WatchCmd) -> Result<ExitCode> {
    let Some(name) = &cmd.domain else {
        println!("{}", source::describe(&source::live_domains()));
        return Ok(ExitCode::SUCCESS);
    };
    let live = source::find(name)?;
    let sc = amsim_controller::Scenario::parse(&live.file.scenario_toml, "domain.json", &[])
        .with_context(|| format!("the scenario in {}", live.path.display()))?;
    let mut model = Model::new(
        sc.reference.clone(),
        live.file.samples,
        live.file.sample_time,
    );
    amsim_ipc::signals::install();
    let mut src = Source::open(&live)?;
    let plain = cmd.plain || !std::io::stdout().is_terminal();
    let mut watch = Watch {
        live: &live,
        interval: Duration::from_millis(cmd.interval_ms),
        tick: if live.file.mode == "lockstep" {
            Duration::from_millis(1)
        } else {
            Duration::from_millis(20)
        },
        stop_seen: None,
        ended: None,
    };
    let ended = if plain {
        watch.plain(&mut src, &mut model)?
    } else {
        watch.terminal(&mut src, &mut model)?
    };
    let boards = Boards::read(&src);
    drop(src);
    let status = watch.status(&model, &boards, Some(&ended));
    println!("{}", view::lines(&status).join("\n"));
    Ok(ExitCode::SUCCESS)
}

/// The latest blackboards.
struct Boards {
    phase: Phase,
    nodes: [StatusMsg; 3],
    progress: ProgressMsg,
    control_layout: u32,
}

impl Boards {
    fn read(src: &Source) -> Self {
        let c = src.control();
        Self {
            phase: Phase::from_u32(c.phase),
            nodes: src.statuses(),
            progress: src.progress(),
            control_layout: c.layout,
        }
    }
}

struct Watch<'a> {
    live: &'a LiveDomain,
    interval: Duration,
    tick: Duration,
    stop_seen: Option<Instant>,
    ended: Option<String>,
}

impl Watch<'_> {
    fn status<'b>(
        &'b self,
        model: &'b Model,
        b: &Boards,
        ended: Option<&'b str>,
    ) -> view::Status<'b> {
        view::Status {
            domain: &self.live.name,
            mode: &self.live.file.mode,
            model,
            // Before the orchestrator first wrote the board its phase reads as starting.
            run_phase: if b.control_layout == 0 {
                Phase::Starting
            } else {
                b.phase
            },
            nodes: b.nodes,
            progress: b.progress,
            ended,
            colour: colour(),
        }
    }

    /// One step: read what arrived and decide whether the run ended.
    fn step(&mut self, src: &mut Source, model: &mut Model) -> Result<Boards> {
        src.drain(model)?;
        let b = Boards::read(src);
        if self.ended.is_some() {
            return Ok(b);
        }
        let plant = b.nodes[Role::Plant.index()];
        let plant_over =
            matches!(Phase::from_u32(plant.phase), Phase::Done | Phase::Failed) && plant.pid != 0;
        if model.complete() {
            self.ended = Some(format!("all {} samples", model.planned));
        } else if b.phase == Phase::Stopping && b.control_layout != 0 || plant_over {
            // Rows published before the stop may still be on their way: drain a little.
            let since = *self.stop_seen.get_or_insert_with(Instant::now);
            if since.elapsed() >= DRAIN_AFTER_STOP {
                self.ended = Some(format!(
                    "stopped after {} of {} samples (plant {}; see the run's output)",
                    model.next_k(),
                    model.planned,
                    view::phase_name(Phase::from_u32(plant.phase))
                ));
            }
        } else if !amsim_ipc::domain::alive(self.live.file.owner_pid) {
            self.ended = Some(format!(
                "the orchestrator (pid {}) is gone after {} of {} samples",
                self.live.file.owner_pid,
                model.next_k(),
                model.planned
            ));
        } else if amsim_ipc::signals::stop_requested() {
            self.ended = Some("watch interrupted (the run goes on)".into());
        }
        Ok(b)
    }

    /// Plain lines (stdout not a terminal): one line per redraw period.
    fn plain(&mut self, src: &mut Source, model: &mut Model) -> Result<String> {
        let mut next = Instant::now();
        loop {
            self.step(src, model)?;
            if let Some(e) = self.ended.clone() {
                return Ok(e);
            }
            if Instant::now() >= next {
                next += self.interval;
                let b = Boards::read(src);
                let s = self.status(model, &b, None);
                println!("{}", view::lines(&s)[0]);
            }
            std::thread::sleep(self.tick);
        }
    }

    /// The ratatui view, until the run ends or the user quits.
    fn terminal(&mut self, src: &mut Source, model: &mut Model) -> Result<String> {
        use ratatui::crossterm::event::{self, Event, KeyCode, KeyEventKind, KeyModifiers};
        let mut term = ratatui::try_init().context("setting up the terminal")?;
        let result = (|| -> Result<String> {
            let mut next = Instant::now();
            loop {
                let b = self.step(src, model)?;
                if Instant::now() >= next || self.ended.is_some() {
                    next = Instant::now() + self.interval;
                    let s = self.status(model, &b, self.ended.as_deref());
                    term.draw(|f| view::draw(f, &s))
                        .context("drawing the terminal view")?;
                }
                if let Some(e) = self.ended.clone() {
                    return Ok(e);
                }
                // The input poll is the sleep between reads.
                if event::poll(self.tick).context("reading the terminal")? {
                    if let Event::Key(k) = event::read().context("reading the terminal")? {
                        let ctrl_c = k.code == KeyCode::Char('c')
                            && k.modifiers.contains(KeyModifiers::CONTROL);
                        let quit = matches!(k.code, KeyCode::Char('q') | KeyCode::Esc);
                        if k.kind == KeyEventKind::Press && (quit || ctrl_c) {
                            return Ok("watch quit (the run goes on)".into());
                        }
                    }
                }
            }
        })();
        drop(term);
        ratatui::restore();
        result
    }
}
