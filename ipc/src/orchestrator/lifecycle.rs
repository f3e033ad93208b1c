//! One `amsim run` as a value: [`Run::start`] (domain, scratch directory, spec, services,
//! nodes), [`Run::handshake`], [`Run::supervise`], [`Run::stop`], [`Run::finish`] (log, report,
//! cleanup). Dropping a `Run` — after an error, a panic, or `finish` — kills the nodes still
//! running and removes the run's scratch directory and every file of its domain.

use super::blame::{self, Stage};
use super::children::{describe, Children};
use super::collect;
use super::hub::Hub;
use super::options::{RunOptions, POLL, STOP_GRACE};
use super::report::{NodeFailure, NodeSummary, RunOutcome, RunReport};
use crate::domain::{self, Domain};
use crate::error::{IpcError, Result};
use crate::load;
use crate::payload::Phase;
use crate::role::Role;
use crate::signals;
use crate::spec::{self, RunSpec};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// A run under way. See the module documentation for its life cycle.
pub struct Run {
    opts: RunOptions,
    started: Instant,
    stale_files_removed: usize,
    domain: Domain,
    scratch: PathBuf,
    spec: RunSpec,
    hub: Option<Hub>,
    children: Children,
    load0: load::Snapshot,
    handshake_ms: f64,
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
        let domain = Domain::unique();
        let scratch = opts.out_dir.join(format!(
            ".amsim-run-{}",
            domain.prefix.trim_end_matches('_')
        ));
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
        };
        // From here on, dropping `run` cleans up whatever exists.
        let mut run = Self {
            opts: opts.clone(),
            started,
            stale_files_removed,
            domain,
            scratch,
            spec,
            hub: None,
            children: Children::default(),
            load0: load::Snapshot::take(),
            handshake_ms: 0.0,
            ready: false,
            stopped: false,
            failure: None,
            interrupted: false,
            cleaned: false,
        };
        run.spec.scenario_toml = spec::scenario_toml(&opts.scenario)?;
        let spec_path = run.scratch.join("spec.json");
        run.spec.write(&spec_path)?;
        run.hub = Some(Hub::open(&run.domain)?);
        run.load0 = load::Snapshot::take();
        for role in Role::ALL {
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

    /// The pid of `role`'s node process.
    pub fn pid(&self, role: Role) -> u32 {
        self.children.pid(role)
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
            let not_ready = Role::ALL
                .into_iter()
                .find(|&r| Phase::from_u32(self.hub().status(r).phase) != Phase::Ready);
            let Some(role) = not_ready else {
                self.ready = true;
                break;
            };
            if t.elapsed() > self.opts.handshake_timeout {
                self.stop();
                return Err(IpcError::Handshake {
                    role,
                    timeout_ms: self.opts.handshake_timeout.as_millis() as u64,
                });
            }
            std::thread::sleep(Duration::from_micros(500));
        }
        self.handshake_ms = t.elapsed().as_secs_f64() * 1e3;
        Ok(())
    }

    /// Say go and watch the nodes until the plant exits, a node fails, or SIGINT/SIGTERM.
    /// Does nothing unless the handshake completed.
    pub fn supervise(&mut self) {
        if !self.ready || self.failure.is_some() || self.interrupted || self.stopped {
            return;
        }
        self.hub().set_phase(Phase::Running);
        loop {
            self.poll_exits(Stage::Running);
            if self.failure.is_some() || self.children.exit(Role::Plant).is_some() {
                break;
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
        if let Some(hub) = &self.hub {
            hub.set_phase(Phase::Stopping);
        }
        let deadline = Instant::now() + STOP_GRACE;
        while self.children.any_running() && Instant::now() < deadline {
            self.poll_exits(Stage::Stopping);
            std::thread::sleep(POLL);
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

    /// Stop (if not yet), collect the plant's log and report, remove every file of the run,
    /// and say how it went. A node failure is reported in `report.failure`, not as an error.
    pub fn finish(mut self) -> Result<RunOutcome> {
        self.stop();
        let load = self.load0.load_since();
        let nodes: Vec<NodeSummary> = self
            .children
            .roles()
            .into_iter()
            .map(|role| {
                let s = self.hub().status(role);
                NodeSummary {
                    node: role,
                    pid: self.children.pid(role),
                    exit: self
                        .children
                        .exit(role)
                        .map_or("unknown".into(), |e| describe(&e)),
                    samples_done: s.done,
                    cpu: (s.cpu >= 0).then_some(s.cpu),
                    fifo: (s.fifo > 0).then_some(s.fifo),
                }
            })
            .collect();
        // Resources of killed nodes: let iceoryx2 reclaim them, then drop our side.
        self.close_hub();

        let ended_early = self.failure.is_some() || self.interrupted;
        let (rows, plant) = collect::plant_outputs(&self.spec, ended_early)?;
        if let (false, Some(p)) = (ended_early, &plant) {
            self.failure = blame::plant_ended_early(p, self.children.pid(Role::Plant));
        }
        // Whatever happened above, nothing of this run stays in /dev/shm or the root.
        self.clean_files();
        let report = RunReport {
            controller: self.opts.controller,
            mode: self.opts.mode,
            timing: self.opts.timing,
            placement: self.opts.placement,
            domain_prefix: self.domain.prefix.clone(),
            wall_seconds: self.started.elapsed().as_secs_f64(),
            handshake_ms: self.handshake_ms,
            plant,
            rows: rows.len() as u64,
            failure: self.failure.take(),
            interrupted: self.interrupted,
            nodes,
            load,
            stale_files_removed: self.stale_files_removed,
            files_left: self.domain.shm_files().len() + self.domain.root_files().len(),
        };
        Ok(RunOutcome { rows, report })
    }

    fn hub(&self) -> &Hub {
        self.hub
            .as_ref()
            .expect("the hub is open until the run is finished")
    }

    fn at_sample(&self, role: Role) -> u64 {
        self.hub
            .as_ref()
            .map_or(0, |h| blame::at_sample(role, &h.status(role)))
    }

    /// Collect exits; on the first unexpected one, decide who is to blame and begin the stop.
    fn poll_exits(&mut self, stage: Stage) {
        let Some(hub) = &self.hub else {
            return;
        };
        let watchdog_ms = self.opts.timing.watchdog_ns / 1_000_000;
        for (role, status) in self.children.poll() {
            if self.failure.is_some() {
                continue;
            }
            let statuses = hub.statuses();
            let pid = |r| self.children.pid(r);
            if let Some(f) = blame::judge(role, &status, stage, &statuses, pid, watchdog_ms) {
                tracing::debug!("{f}");
                self.failure = Some(f);
                hub.set_phase(Phase::Stopping);
            }
        }
    }

    fn close_hub(&mut self) {
        if let Some(hub) = self.hub.take() {
            hub.cleanup_dead_nodes();
        }
    }

    fn clean_files(&mut self) {
        if !self.cleaned {
            self.cleaned = true;
            let _ = std::fs::remove_dir_all(&self.scratch);
            self.domain.remove_resources();
        }
    }
}

impl Drop for Run {
    /// Every exit path ends here: kill the nodes still running, close the services, remove
    /// the scratch directory and the domain's files.
    fn drop(&mut self) {
        self.children.reap(Duration::ZERO);
        self.close_hub();
        self.clean_files();
    }
}
