//! One `amsim run` as a value: [`Run::start`] (domain, scratch directory, spec, services,
//! nodes), [`Run::handshake`], [`Run::supervise`], [`Run::stop`], [`Run::finish`] (log, report,
//! cleanup). Dropping a `Run` — after an error, a panic, or `finish` — kills the nodes still
//! running and removes the run's scratch directory and every file of its domain.

use super::blame::{self, Stage};
use super::children::{describe, Children};
use super::collect;
use super::domain_file::{DomainFile, DOMAIN_FILE};
use super::hub_link::HubLink;
use super::options::{RunOptions, POLL, STOP_GRACE};
use super::report::{MachineStall, NodeFailure, NodeSummary, RunOutcome, RunProgress, RunReport};
use crate::domain::{self, alive, Domain, DomainClaim};
use crate::error::{IpcError, Result};
use crate::load;
use crate::payload::{Phase, StatusMsg, LAYOUT_VERSION};
use crate::role::Role;
use crate::services::PROGRESS_EVERY;
use crate::signals;
use crate::spec::{self, RunSpec};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// How long a node that ignored the stop gets to report after SIGUSR1 before it is killed.
const BLOCKED_GRACE: Duration = Duration::from_millis(500);

/// While supervising, the status boards are read every this many polls.
const STATUS_EVERY: u64 = 16;

/// A run under way. See the module documentation for its life cycle.
pub struct Run {
    opts: RunOptions,
    started: Instant,
    stale_files_removed: usize,
    domain: Domain,
    /// The owner file of a named domain (released when the run is dropped).
    _claim: Option<DomainClaim>,
    scratch: PathBuf,
    spec: RunSpec,
    hub: Option<HubLink>,
    /// The statuses the hub reported last.
    last_statuses: [StatusMsg; 3],
    /// Why the hub was lost (the run's shared memory became unusable), if it was.
    hub_lost: Option<String>,
    /// Keep the scratch directory when the run is dropped (outputs not saved).
    keep_scratch: bool,
    children: Children,
    load0: load::Snapshot,
    handshake_ms: f64,
    /// Taps attached at go.
    taps: usize,
    ready: bool,
    stopped: bool,
    failure: Option<NodeFailure>,
    interrupted: bool,
    cleaned: bool,
}

impl Run {
    /// Remove stale domains of dead runs, create this run's domain and scratch directory,
    /// write the spec, create the services and start the three nodes.
    pub fn start(opts: &RunOptions) -> Result<Self> {
        let started = Instant::now();
        signals::install();
        let stale_files_removed = domain::remove_stale_domains();
        // The scratch directory is named for a unique token (with this process's pid, for
        // recovery), whatever the domain.
        let token = Domain::unique();
        let domain = match &opts.service.domain {
            Some(name) => Domain::named(name)?,
            None => token.clone(),
        };
        let claim = domain.claim(&opts.out_dir)?;
        let scratch = opts.out_dir.join(format!(
            "{}{}",
            super::recover::SCRATCH_STEM,
            token.prefix.trim_end_matches('_')
        ));
        let _ = std::fs::remove_file(opts.out_dir.join(DOMAIN_FILE));
        std::fs::create_dir_all(&scratch)
            .map_err(|e| IpcError::io(format!("creating {}", scratch.display()), e))?;
        let spec = RunSpec {
            domain: domain.clone(),
            mode: opts.mode,
            controller: opts.controller,
            timing: opts.timing,
            placement: opts.placement,
            scenario_toml: String::new(),
            log_path: scratch.join("plant.log"),
            report_path: scratch.join("plant-report.json"),
            envelope: Some(
                opts.envelope
                    .unwrap_or_else(|| crate::spec::Envelope::default_for(&opts.scenario)),
            ),
            fmus: opts.fmus.clone(),
        };
        // From here on, dropping `run` cleans up whatever exists.
        let mut run = Self {
            opts: opts.clone(),
            started,
            stale_files_removed,
            domain,
            _claim: claim,
            scratch,
            spec,
            hub: None,
            last_statuses: [StatusMsg::default(); 3],
            hub_lost: None,
            keep_scratch: false,
            children: Children::default(),
            load0: load::Snapshot::take(),
            handshake_ms: 0.0,
            taps: 0,
            ready: false,
            stopped: false,
            failure: None,
            interrupted: false,
            cleaned: false,
        };
        run.spec.scenario_toml = spec::scenario_toml(&opts.scenario)?;
        let spec_path = run.scratch.join("spec.json");
        run.spec.write(&spec_path)?;
        // The hub's start-up is not the nodes' handshake: a short handshake timeout must not
        // fail a hub that a loaded machine starts slowly.
        run.hub = Some(HubLink::start(
            &opts.exe,
            &spec_path,
            opts.handshake_timeout,
        )?);
        let file = DomainFile::new(
            &run.spec,
            &std::path::absolute(&spec_path).unwrap_or_else(|_| spec_path.clone()),
            &run.domain,
            opts.service.external,
            opts.service.wait_for_taps,
        );
        let path = file.write(&opts.out_dir)?;
        if let Some(info) = run.domain.info_file() {
            file.write_private(&info)?;
        }
        eprintln!("{}", file.announce(&path));
        run.load0 = load::Snapshot::take();
        for role in Role::ALL
            .into_iter()
            .filter(|&r| Some(r) != opts.service.external)
        {
            if let Err(e) = run.children.spawn(&opts.exe, role, &spec_path) {
                run.stop();
                return Err(e);
            }
        }
        Ok(run)
    }

    /// The iceoryx2 domain of the run.
    pub fn domain(&self) -> &Domain {
        &self.domain
    }

    /// The run's scratch directory (spec, plant log and report; removed at the end).
    pub fn scratch_dir(&self) -> &std::path::Path {
        &self.scratch
    }

    /// The pid of `role`'s node process (an external role's as it last reported it).
    pub fn pid(&self, role: Role) -> u32 {
        match self.children.pid(role) {
            0 => self.last_statuses[role.index()].pid as u32,
            p => p,
        }
    }

    /// Wait until every node has created its ports and reports ready (so no sample can be
    /// lost). A node that exits meanwhile, or SIGINT/SIGTERM, ends the wait without error (the
    /// failure goes into the report); a node still not ready after the handshake timeout is
    /// [`IpcError::Handshake`] (the nodes are stopped first).
    pub fn handshake(&mut self) -> Result<()> {
        let t = Instant::now();
        loop {
            self.poll_exits(Stage::Starting);
            if self.failure.is_some() {
                break;
            }
            if signals::stop_requested() {
                self.interrupted = true;
                break;
            }
            let statuses = self.statuses();
            if let Some(why) = self.hub_lost.clone() {
                self.stop();
                return Err(IpcError::HubLost { why });
            }
            if let Err(e) = self.check_external(&statuses, t.elapsed()) {
                self.stop();
                return Err(e);
            }
            if let Some(bad) = Role::ALL.into_iter().find(|&r| {
                let s = statuses[r.index()];
                s.pid != 0 && s.layout != LAYOUT_VERSION
            }) {
                self.stop();
                return Err(IpcError::External {
                    role: bad,
                    why: format!(
                        "joined (pid {}) with layout version {}; this amsim speaks {}",
                        statuses[bad.index()].pid,
                        statuses[bad.index()].layout,
                        LAYOUT_VERSION
                    ),
                });
            }
            let not_ready = Role::ALL
                .into_iter()
                .find(|&r| Phase::from_u32(statuses[r.index()].phase) != Phase::Ready);
            let Some(role) = not_ready else {
                self.ready = true;
                break;
            };
            if Some(role) != self.opts.service.external && t.elapsed() > self.opts.handshake_timeout
            {
                self.stop();
                return Err(IpcError::Handshake {
                    role,
                    timeout_ms: self.opts.handshake_timeout.as_millis() as u64,
                });
            }
            std::thread::sleep(Duration::from_micros(500));
        }
        if self.ready {
            if let Err(e) = self.wait_for_taps(t) {
                self.stop();
                return Err(e);
            }
        }
        self.handshake_ms = t.elapsed().as_secs_f64() * 1e3;
        Ok(())
    }

    /// During the handshake: the external role's process must join within the join timeout
    /// and stay alive.
    fn check_external(&self, statuses: &[StatusMsg; 3], waited: Duration) -> Result<()> {
        let Some(role) = self.opts.service.external else {
            return Ok(());
        };
        let s = statuses[role.index()];
        let timeout = self.opts.service.join_timeout;
        if s.pid == 0 && waited > timeout {
            return Err(IpcError::External {
                role,
                why: format!(
                    "no process joined within {} s (none wrote `{}` in domain {}; see {})",
                    timeout.as_secs_f64(),
                    crate::services::status_name(role),
                    self.domain.prefix,
                    self.opts.out_dir.join(DOMAIN_FILE).display()
                ),
            });
        }
        if s.pid != 0 && !alive(s.pid as u32) {
            return Err(IpcError::External {
                role,
                why: format!("its process (pid {}) died before go", s.pid),
            });
        }
        if s.pid != 0 && waited > timeout + self.opts.handshake_timeout {
            return Err(IpcError::External {
                role,
                why: format!(
                    "pid {} joined but never reported ready (phase {})",
                    s.pid, s.phase
                ),
            });
        }
        Ok(())
    }

    /// `--wait-for-taps N`: wait (bounded by the join timeout from `since`) until N
    /// subscribers are on the telemetry service.
    fn wait_for_taps(&mut self, since: Instant) -> Result<()> {
        let wanted = self.opts.service.wait_for_taps;
        if wanted == 0 {
            return Ok(());
        }
        let timeout = self.opts.service.join_timeout;
        loop {
            let got = self.hub.as_mut().and_then(|h| h.taps());
            let Some(got) = got else {
                let why = self.hub.as_ref().and_then(|h| h.lost()).unwrap_or("lost");
                return Err(IpcError::HubLost { why: why.into() });
            };
            if got >= wanted {
                self.taps = got;
                return Ok(());
            }
            if since.elapsed() > timeout || signals::stop_requested() {
                return Err(IpcError::Taps {
                    wanted,
                    got,
                    timeout_ms: timeout.as_millis() as u64,
                });
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    /// While running: the external role's process must stay alive and not fail.
    fn watch_external(&mut self) {
        let Some(role) = self.opts.service.external else {
            return;
        };
        if self.failure.is_some() {
            return;
        }
        let s = self.last_statuses[role.index()];
        if Phase::from_u32(s.phase) == Phase::Done {
            // It finished (an external plant: the run is complete, `plant_ended` says so next)
            // and may already have exited: that is no death.
            return;
        }
        let gone = s.pid != 0 && !alive(s.pid as u32);
        let failed = Phase::from_u32(s.phase) == Phase::Failed;
        if gone || failed {
            self.failure = Some(NodeFailure {
                node: role,
                pid: s.pid as u32,
                at_sample: blame::at_sample(role, &s),
                cause: if gone {
                    "(external) died: its process is gone".into()
                } else {
                    "(external) reported failure".into()
                },
            });
            self.tell_stop();
        }
    }

    /// Say go and watch the nodes until the plant exits, a node fails, or SIGINT/SIGTERM.
    /// Does nothing unless the handshake completed.
    pub fn supervise(&mut self) {
        self.supervise_with(None);
    }

    /// [`Run::supervise`], telling `on_progress` (if any) how far the loop is about every
    /// [`PROGRESS_EVERY`] (for `amsim run`'s progress line).
    pub fn supervise_with(&mut self, mut on_progress: Option<&mut dyn FnMut(&RunProgress)>) {
        if !self.ready || self.failure.is_some() || self.interrupted || self.stopped {
            return;
        }
        if !self.set_phase(Phase::Running) {
            tracing::warn!("the hub was lost before go: {:?}", self.hub_lost);
            return;
        }
        let mut next_progress = Instant::now();
        for n in 0u64.. {
            self.poll_exits(Stage::Running);
            if self.failure.is_some() || self.plant_ended() {
                break;
            }
            if n % STATUS_EVERY == 0 {
                // Keep the progress known, should the hub be lost later.
                self.statuses();
                self.watch_external();
                if self.failure.is_some() {
                    break;
                }
                if let Some(report) = on_progress.as_mut() {
                    if Instant::now() >= next_progress {
                        next_progress = Instant::now() + PROGRESS_EVERY;
                        let progress = self.progress();
                        report(&progress);
                    }
                }
            }
            if signals::stop_requested() {
                self.interrupted = true;
                break;
            }
            std::thread::sleep(POLL);
        }
    }

    /// Tell every node to stop, give them [`STOP_GRACE`] to exit (the plant flushes its log),
    /// kill what is left, and judge how the plant ended. Idempotent.
    pub fn stop(&mut self) {
        if self.stopped {
            return;
        }
        self.stopped = true;
        self.tell_stop();
        let deadline = Instant::now() + STOP_GRACE;
        while self.children.any_running() && Instant::now() < deadline {
            self.poll_exits(Stage::Stopping);
            std::thread::sleep(POLL);
        }
        if self.children.any_running() {
            // A node that did not stop may be blocked inside its FMU: SIGUSR1 lets it say in
            // which call (ipc/src/signals.rs) before it is killed.
            self.children.ask_blocked();
            self.children.reap(BLOCKED_GRACE);
        }
        self.children.reap(Duration::ZERO);
        if self.failure.is_none() && !self.interrupted {
            // The plant ended; did it end well?
            if let Some(st) = self.children.exit(Role::Plant).filter(|s| !s.success()) {
                self.failure = Some(NodeFailure {
                    node: Role::Plant,
                    pid: self.children.pid(Role::Plant),
                    at_sample: self.at_sample(Role::Plant),
                    cause: describe(&st),
                });
            }
        }
    }

    /// Stop (if not yet), let the hub clean up and exit, collect the plant's log and report,
    /// remove the run's shared-memory files, and say how it went. A node failure is reported
    /// in `report.failure`, not as an error. The scratch directory goes when the `Run` is
    /// dropped; [`Run::finish_then`] saves the outputs first.
    pub fn finish(self) -> Result<RunOutcome> {
        self.finish_then(|_| Ok::<(), std::convert::Infallible>(()))
            .map(|(outcome, _)| outcome)
    }

    /// [`Run::finish`], then `save` the outcome (the CLI writes the CSV and `run.json`) while
    /// the plant's log still exists; the scratch directory is removed only after `save`
    /// succeeded. If `save` fails or panics, the scratch directory stays, for
    /// `amsim run --recover`.
    pub fn finish_then<E>(
        mut self,
        save: impl FnOnce(&RunOutcome) -> std::result::Result<(), E>,
    ) -> Result<(RunOutcome, std::result::Result<(), E>)> {
        self.stop();
        let load = self.load0.load_since();
        let statuses = self.statuses();
        let external = self.opts.service.external;
        let nodes: Vec<NodeSummary> = Role::ALL
            .into_iter()
            .filter(|&r| Some(r) == external || self.children.pid(r) != 0)
            .map(|role| {
                let s = statuses[role.index()];
                let external = Some(role) == external;
                NodeSummary {
                    node: role,
                    pid: if external {
                        s.pid as u32
                    } else {
                        self.children.pid(role)
                    },
                    external,
                    exit: match self.children.exit(role) {
                        Some(e) => describe(&e),
                        None if external => {
                            format!("external, last phase {:?}", Phase::from_u32(s.phase))
                        }
                        None => "unknown".into(),
                    },
                    samples_done: s.done,
                    cpu: (s.cpu >= 0).then_some(s.cpu),
                    fifo: (s.fifo > 0).then_some(s.fifo),
                    stalls: s.stalls,
                    longest_stall_ms: s.stall_longest_ns as f64 * 1e-6,
                }
            })
            .collect();
        let machine_stall = crate::node::stall::common_stall(
            &statuses.map(|s| (s.stall_longest_ns, s.stall_longest_end_ns)),
        )
        .map(|ns| MachineStall {
            seconds: ns as f64 * 1e-9,
            nodes_longest_ms: statuses.map(|s| s.stall_longest_ns as f64 * 1e-6),
        });
        // iceoryx2's dead-node cleanup runs in the hub process: corrupted shared memory can
        // crash it there, never here.
        let hub = self.close_hub();

        let ended_early = self.failure.is_some() || self.interrupted;
        let (rows, plant) = if external == Some(Role::Plant) && !self.spec.log_path.exists() {
            // An outside plant that is not an amsim plant node on the run's spec (which
            // writes the spec's log) keeps its own log.
            (Vec::new(), None)
        } else {
            collect::plant_outputs(&self.spec, ended_early)?
        };
        if let (false, Some(p)) = (ended_early, &plant) {
            let pids = |r| self.children.pid(r);
            self.failure = blame::plant_ended_early(p, pids);
        }
        if let (Some(f), Some(why)) = (
            self.failure.as_mut(),
            plant.as_ref().and_then(|p| p.failure.as_ref()),
        ) {
            if f.cause.contains("rejected") {
                f.cause = format!("{}: {why}", f.cause);
            }
        }
        if let Some(f) = self.failure.as_mut() {
            // The node's own account (an FMU call that failed, crashed or blocked).
            let own = std::fs::read_to_string(self.spec.failure_path(f.node)).unwrap_or_default();
            let own = own.trim();
            if !own.is_empty() && !f.cause.contains(own) {
                f.cause = format!("{}: {own}", f.cause);
            }
        }
        self.domain.remove_resources();
        let report = RunReport {
            controller: self.opts.controller,
            mode: self.opts.mode,
            timing: self.opts.timing,
            placement: self.opts.placement,
            domain_prefix: self.domain.prefix.clone(),
            domain_name: self.domain.name.clone(),
            external,
            fmus: self.opts.fmus.clone(),
            taps_at_go: self.taps,
            wall_seconds: self.started.elapsed().as_secs_f64(),
            handshake_ms: self.handshake_ms,
            plant,
            rows: rows.len() as u64,
            failure: self.failure.take(),
            interrupted: self.interrupted,
            nodes,
            hub,
            shared_memory_fault: self.hub_lost.clone(),
            machine_stall,
            load,
            stale_files_removed: self.stale_files_removed,
            files_left: self.domain.shm_files().len() + self.domain.root_files().len(),
        };
        let outcome = RunOutcome { rows, report };
        // Until `save` returns, a panic or an error keeps the scratch directory (Drop).
        self.keep_scratch = true;
        let saved = save(&outcome);
        self.keep_scratch = saved.is_err();
        if self.keep_scratch {
            tracing::warn!(
                "the outputs were not saved; the plant log stays in {} (amsim run --recover)",
                self.scratch.display()
            );
        }
        Ok((outcome, saved))
    }

    /// The status boards: from the hub, or the last ones it reported if it is lost.
    fn statuses(&mut self) -> [StatusMsg; 3] {
        let Some(hub) = self.hub.as_mut() else {
            return self.last_statuses;
        };
        self.last_statuses = hub.statuses();
        if let Some(why) = hub.lost() {
            self.hub_lost.get_or_insert_with(|| why.to_string());
        }
        self.last_statuses
    }

    /// How far the loop is: the plant's samples done (its status board), the samples planned,
    /// and the plant's progress board (misses, latency so far) if the hub could read it.
    pub fn progress(&mut self) -> RunProgress {
        let planned = self.opts.scenario.intervals() + 1;
        let board = self
            .hub
            .as_mut()
            .and_then(|h| h.progress())
            .filter(|p| p.layout == LAYOUT_VERSION);
        RunProgress {
            done: self.last_statuses[Role::Plant.index()].done.min(planned),
            planned,
            board,
        }
    }

    /// Set the phase of every node through the hub; false if the hub is lost.
    fn set_phase(&mut self, phase: Phase) -> bool {
        let ok = self.hub.as_mut().is_some_and(|h| h.set_phase(phase));
        if let Some(why) = self.hub.as_ref().and_then(|h| h.lost()) {
            self.hub_lost.get_or_insert_with(|| why.to_string());
        }
        ok
    }

    /// Whether the plant's part is over: our plant node exited, or an external plant reported
    /// done or failed.
    fn plant_ended(&self) -> bool {
        if self.opts.service.external == Some(Role::Plant) {
            let phase = Phase::from_u32(self.last_statuses[Role::Plant.index()].phase);
            matches!(phase, Phase::Done | Phase::Failed)
        } else {
            self.children.exit(Role::Plant).is_some()
        }
    }

    fn at_sample(&mut self, role: Role) -> u64 {
        let s = self.statuses();
        blame::at_sample(role, &s[role.index()])
    }

    /// Collect exits; on the first unexpected one, decide who is to blame and begin the stop.
    fn poll_exits(&mut self, stage: Stage) {
        let watchdog_ms = self.opts.timing.watchdog_ns / 1_000_000;
        for (role, status) in self.children.poll() {
            if self.failure.is_some() {
                continue;
            }
            let statuses = self.statuses();
            let pid = |r: Role| match self.children.pid(r) {
                0 => statuses[r.index()].pid as u32,
                p => p,
            };
            if let Some(f) = blame::judge(role, &status, stage, &statuses, pid, watchdog_ms) {
                tracing::debug!("{f}");
                self.failure = Some(f);
                self.tell_stop();
            }
        }
        if let Some(hub) = self.hub.as_mut() {
            if !hub.check() {
                let why = hub.lost().unwrap_or_default().to_string();
                self.hub_lost.get_or_insert(why);
            }
        }
    }

    /// Tell every node to stop: through the control board, or by SIGTERM (which a node takes
    /// as the same request) if the hub is lost.
    fn tell_stop(&mut self) {
        if !self.set_phase(Phase::Stopping) {
            self.children.terminate();
        }
    }

    /// End the hub process (after its dead-node cleanup); how it ended, for the report.
    fn close_hub(&mut self) -> String {
        match self.hub.take() {
            Some(hub) => {
                let how = hub.close();
                if how.starts_with("lost") || how.starts_with("killed") {
                    self.hub_lost.get_or_insert_with(|| how.clone());
                }
                how
            }
            None => "not started".into(),
        }
    }

    fn clean_files(&mut self) {
        if !self.cleaned {
            self.cleaned = true;
            let keep = self.keep_scratch
                || (std::thread::panicking() && collect::log_has_rows(&self.spec));
            if keep {
                eprintln!(
                    "the plant log of the unfinished run is kept in {}; \
                     `amsim run --recover {}` turns it into the CSV",
                    self.scratch.display(),
                    self.opts.out_dir.display()
                );
            } else {
                let _ = std::fs::remove_dir_all(&self.scratch);
            }
            self.domain.remove_resources();
        }
    }
}

impl Drop for Run {
    /// Every exit path ends here: kill the nodes still running, close the services, remove
    /// the scratch directory and the domain's files.
    fn drop(&mut self) {
        self.children.reap(Duration::ZERO);
        drop(self.hub.take());
        self.clean_files();
    }
}
