//! A tap of a named domain's telemetry (`amsim/telemetry`): the Rust side of
//! `amsim_tap_open` / `amsim_tap_next`.
//!
//! [`Tap::open`] waits (bounded) for the live run of `--domain NAME` (its info file
//! `$TMPDIR/amsim-iceoryx2/amsim-NAME.json`, whose owner pid must be alive), joins the
//! domain with the prefix and root `--domain` derives, opens the telemetry service as a
//! subscriber and the control board as a reader. [`Tap::next`] hands out the rows in sample
//! order, skipping any it already gave (history) and counting the ones it never saw.
//!
//! Waiting: the telemetry service has no wake service on purpose (a tap must never cost the
//! loop a wake-up, docs/ipc-protocol.md), so between polls the tap sleeps in an iceoryx2
//! `WaitSet` on an interval of [`POLL`] — a blocking wait, not a busy loop. The run is over
//! when every row was seen, or when the control board says stopping (or the orchestrator is
//! gone) and no row came for [`DRAIN`].

use crate::error::{CapiError, Result};
use amsim_ipc::domain::{alive, Domain};
use amsim_ipc::orchestrator::domain_file::{DomainFile, ICEORYX2_VERSION};
use amsim_ipc::payload::{check_layout, ControlMsg, Phase, TelemetryMsg, LAYOUT_VERSION};
use amsim_ipc::services::{self, Svc, CONTROL_BOARD, TELEMETRY};
use iceoryx2::port::reader::EntryHandle;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::WaitSetBuilder;
use iceoryx2::prelude::{CallbackProgression, ServiceName, SignalHandlingMode, WaitSet};
use iceoryx2::service::port_factory::{blackboard, publish_subscribe};
use std::path::Path;
use std::time::{Duration, Instant};

/// How long the tap sleeps between polls of the telemetry subscriber.
pub const POLL: Duration = Duration::from_millis(1);
/// Once the run is stopping, how long without a row before the tap says the run ended.
pub const DRAIN: Duration = Duration::from_millis(200);
/// The iceoryx2 node name of a tap.
pub const NODE_NAME: &str = "c-tap";

/// What [`Tap::next`] found.
// Returned by value once per row and copied straight into the caller's struct: boxing the
// row would allocate per row for nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Next {
    /// The next row.
    Row(TelemetryMsg),
    /// No row within the timeout; the run goes on.
    Timeout,
    /// The run is over and every row it published was handed out.
    End,
}

/// A subscriber of one run's telemetry.
pub struct Tap {
    // Field order is drop order: ports before their services, services before the node.
    subscriber: Subscriber<Svc, TelemetryMsg, ()>,
    control: EntryHandle<Svc, u64, ControlMsg>,
    _telemetry: publish_subscribe::PortFactory<Svc, TelemetryMsg, ()>,
    _board: blackboard::PortFactory<Svc, u64>,
    waitset: WaitSet<Svc>,
    _node: iceoryx2::node::Node<Svc>,
    info: DomainFile,
    next_k: u64,
    missed: u64,
    quiet_since: Option<Instant>,
}

/// Call `f` until it succeeds or `deadline` passes (the last error is returned).
fn retry<T>(deadline: Instant, mut f: impl FnMut() -> Result<T>) -> Result<T> {
    loop {
        match f() {
            Ok(v) => return Ok(v),
            Err(e) if Instant::now() >= deadline => return Err(e),
            Err(_) => std::thread::sleep(Duration::from_millis(10)),
        }
    }
}

/// Read a live run's domain file at `path` (waiting until `deadline`).
fn read_info(name: &str, path: &Path, deadline: Instant, timeout: Duration) -> Result<DomainFile> {
    loop {
        let info = std::fs::read_to_string(path)
            .ok()
            .and_then(|t| serde_json::from_str::<DomainFile>(&t).ok())
            .filter(|d| alive(d.owner_pid));
        if let Some(d) = info {
            return Ok(d);
        }
        if Instant::now() >= deadline {
            return Err(CapiError::NoRun {
                name: name.to_string(),
                file: path.display().to_string(),
                timeout_ms: timeout.as_millis() as u64,
            });
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

impl Tap {
    /// Join the run of the named domain `name` (waiting up to `timeout` for it to appear) and
    /// subscribe to its telemetry.
    pub fn open(name: &str, timeout: Duration) -> Result<Self> {
        let deadline = Instant::now() + timeout;
        let domain = Domain::named(name)?;
        let path = domain
            .info_file()
            .ok_or_else(|| CapiError::Argument(format!("`{name}` is not a named domain")))?;
        let info = read_info(name, &path, deadline, timeout)?;
        let file = path.display().to_string();
        let bad = |why: String| CapiError::Incompatible {
            file: file.clone(),
            why,
        };
        if info.layout_version != LAYOUT_VERSION {
            return Err(bad(format!(
                "layout version {}, this library speaks {LAYOUT_VERSION}",
                info.layout_version
            )));
        }
        if info.iceoryx2_version != ICEORYX2_VERSION {
            return Err(bad(format!(
                "iceoryx2 {}, this library is built with {ICEORYX2_VERSION}",
                info.iceoryx2_version
            )));
        }
        if info.prefix != domain.prefix {
            return Err(bad(format!(
                "prefix `{}`, --domain {name} derives `{}`",
                info.prefix, domain.prefix
            )));
        }
        let node = services::create_node(NODE_NAME, &domain.config()?)?;
        // This tap's node directory is 0750 (docs/ipc-protocol.md, "Permissions").
        domain.restrict_permissions();
        let service = ServiceName::new(TELEMETRY).map_err(|e| CapiError::ice(TELEMETRY, e))?;
        let telemetry = retry(deadline, || {
            node.service_builder(&service)
                .publish_subscribe::<TelemetryMsg>()
                .open()
                .map_err(|e| CapiError::ice(format!("opening {TELEMETRY}"), e))
        })?;
        let subscriber = telemetry
            .subscriber_builder()
            .create()
            .map_err(|e| CapiError::ice(format!("subscriber of {TELEMETRY}"), e))?;
        let board = retry(deadline, || Ok(services::open_board(&node, CONTROL_BOARD)?))?;
        let control = services::board_reader::<ControlMsg>(&board, CONTROL_BOARD)?;
        let waitset = WaitSetBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Svc>()
            .map_err(|e| CapiError::ice("creating a WaitSet", e))?;
        Ok(Self {
            subscriber,
            control,
            _telemetry: telemetry,
            _board: board,
            waitset,
            _node: node,
            info,
            next_k: 0,
            missed: 0,
            quiet_since: None,
        })
    }

    /// The run's domain file (mode, sample time, samples, scenario, ...).
    pub fn info(&self) -> &DomainFile {
        &self.info
    }

    /// Rows of a complete run (N + 1).
    pub fn samples(&self) -> u64 {
        self.info.samples
    }

    /// Rows never seen so far (dropped for this tap before it read them).
    pub fn missed(&self) -> u64 {
        self.missed
    }

    /// The next unseen row, waiting up to `timeout` for it.
    pub fn next(&mut self, timeout: Duration) -> Result<Next> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(row) = self.take()? {
                return Ok(Next::Row(row));
            }
            if self.ended() {
                return Ok(Next::End);
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(Next::Timeout);
            }
            self.sleep((deadline - now).min(POLL))?;
        }
    }

    /// The next unseen row already received, if any.
    fn take(&mut self) -> Result<Option<TelemetryMsg>> {
        loop {
            let sample = self
                .subscriber
                .receive()
                .map_err(|e| CapiError::ice(format!("receiving on {TELEMETRY}"), e))?;
            let Some(sample) = sample else {
                return Ok(None);
            };
            let row = *sample.payload();
            check_layout("a telemetry row", row.layout).map_err(CapiError::Layout)?;
            if row.k < self.next_k {
                continue; // history already handed out
            }
            self.missed += row.k - self.next_k;
            self.next_k = row.k + 1;
            self.quiet_since = None;
            return Ok(Some(row));
        }
    }

    /// Whether the run is over and drained.
    fn ended(&mut self) -> bool {
        if self.info.samples > 0 && self.next_k >= self.info.samples {
            return true;
        }
        let control = *self.control.get();
        let stopping = Phase::from_u32(control.phase) as u32 >= Phase::Stopping as u32
            && control.layout == LAYOUT_VERSION;
        if !stopping && alive(self.info.owner_pid) {
            return false;
        }
        let since = *self.quiet_since.get_or_insert_with(Instant::now);
        since.elapsed() >= DRAIN
    }

    /// Block for `d` in the WaitSet (an interval attachment: no busy loop).
    fn sleep(&self, d: Duration) -> Result<()> {
        let tick = self
            .waitset
            .attach_interval(d)
            .map_err(|e| CapiError::ice("attaching an interval to the WaitSet", e))?;
        let r = self
            .waitset
            .wait_and_process_once_with_timeout(|_| CallbackProgression::Stop, d);
        drop(tick);
        r.map(|_| ())
            .map_err(|e| CapiError::ice("waiting in the WaitSet", e))
    }
}
