//! The watch's side of a run's iceoryx2 domain: the live named domains (from the domain files
//! that `amsim run --domain NAME` publishes under `$TMPDIR/amsim-iceoryx2/`), and a reader of
//! one run's telemetry, control, status and progress — only readers: the watch never writes
//! a service of the run, so the loop neither waits for it nor needs it.

use super::model::Model;
use amsim_controller::sample::NUM_COLUMNS;
use amsim_ipc::domain::{self, alive, Domain};
use amsim_ipc::orchestrator::domain_file::DomainFile;
use amsim_ipc::payload::{ControlMsg, ProgressMsg, StatusMsg, TelemetryMsg, LAYOUT_VERSION};
use amsim_ipc::services::{self, Svc, CONTROL_BOARD, PROGRESS_BOARD, TELEMETRY};
use amsim_ipc::Role;
use anyhow::{anyhow, bail, Context, Result};
use iceoryx2::port::reader::EntryHandle;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::ServiceName;
use iceoryx2::service::port_factory::{blackboard, publish_subscribe};
use std::path::PathBuf;

/// A live run in a named domain.
#[derive(Debug, Clone)]
pub struct LiveDomain {
    /// The domain name (`--domain NAME`).
    pub name: String,
    /// Its domain file.
    pub file: DomainFile,
    /// Where the domain file is.
    pub path: PathBuf,
}

/// The named domains whose orchestrator is alive, sorted by name.
pub fn live_domains() -> Vec<LiveDomain> {
    let mut out = Vec::new();
    let entries = std::fs::read_dir(domain::roots_dir()).into_iter().flatten();
    for e in entries.flatten() {
        let file_name = e.file_name().to_string_lossy().into_owned();
        let Some(name) = file_name
            .strip_prefix(domain::NAMED_STEM)
            .and_then(|n| n.strip_suffix(".json"))
        else {
            continue;
        };
        if domain::check_name(name).is_err() {
            continue;
        }
        let Ok(file) = read_domain_file(&e.path()) else {
            continue;
        };
        if alive(file.owner_pid) {
            out.push(LiveDomain {
                name: name.to_string(),
                file,
                path: e.path(),
            });
        }
    }
    out.sort_by(|a, b| a.name.cmp(&b.name));
    out
}

fn read_domain_file(path: &std::path::Path) -> Result<DomainFile> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("reading {}", path.display()))
}

/// The live domains as a list for people (`  NAME  realtime, 50001 samples, pid 123`), or a
/// line saying there are none.
pub fn describe(live: &[LiveDomain]) -> String {
    if live.is_empty() {
        return format!(
            "no live amsim run in a named domain (none in {}; start one with `amsim run \
             --domain NAME`)",
            domain::roots_dir().display()
        );
    }
    let mut s = String::from("live amsim domains:\n");
    for d in live {
        s.push_str(&format!(
            "  {:<20} {}, {} samples of {} s, orchestrator pid {}\n",
            d.name, d.file.mode, d.file.samples, d.file.sample_time, d.file.owner_pid
        ));
    }
    s.trim_end().to_string()
}

/// The live run of the named domain `name`: its domain file, checked for this amsim's layout
/// version. A domain that does not exist or whose run ended is an error listing the live ones.
pub fn find(name: &str) -> Result<LiveDomain> {
    domain::check_name(name)?;
    let d = Domain::named(name)?;
    let path = d.info_file().expect("a named domain has an info file");
    let file = read_domain_file(&path)
        .ok()
        .filter(|f| alive(f.owner_pid))
        .ok_or_else(|| {
            anyhow!(
                "no live run in domain `{name}` ({} does not exist or its run ended)\n{}",
                path.display(),
                describe(&live_domains())
            )
        })?;
    if file.layout_version != LAYOUT_VERSION {
        bail!(
            "the run in domain `{name}` (orchestrator pid {}) speaks layout version {}, this \
             amsim speaks {LAYOUT_VERSION}: watch it with the amsim that started it",
            file.owner_pid,
            file.layout_version
        );
    }
    Ok(LiveDomain {
        name: name.to_string(),
        file,
        path,
    })
}

/// The readers of one run's services.
pub struct Source {
    telemetry: Subscriber<Svc, TelemetryMsg, ()>,
    control: EntryHandle<Svc, u64, ControlMsg>,
    status: Vec<EntryHandle<Svc, u64, StatusMsg>>,
    progress: Option<EntryHandle<Svc, u64, ProgressMsg>>,
    _telemetry: publish_subscribe::PortFactory<Svc, TelemetryMsg, ()>,
    _boards: Vec<blackboard::PortFactory<Svc, u64>>,
    /// The iceoryx2 node (dropped last).
    _node: iceoryx2::node::Node<Svc>,
}

impl Source {
    /// Join the run's domain and open a subscriber of `amsim/telemetry` and readers of the
    /// control, status and progress blackboards.
    pub fn open(live: &LiveDomain) -> Result<Self> {
        let domain = Domain::named(&live.name)?;
        let config = domain.config()?;
        let node = services::create_node(&format!("watch{}", std::process::id()), &config)?;
        // The boards first: the subscriber's arrival may start the run (`--wait-for-taps`), and
        // from then on a lockstep plant waits for a reader whose buffer is full.
        let mut boards = Vec::new();
        let control_board = services::open_board(&node, CONTROL_BOARD)?;
        let control = services::board_reader::<ControlMsg>(&control_board, CONTROL_BOARD)?;
        boards.push(control_board);
        let mut status = Vec::new();
        for role in Role::ALL {
            let name = services::status_name(role);
            let b = services::open_board(&node, &name)?;
            status.push(services::board_reader::<StatusMsg>(&b, &name)?);
            boards.push(b);
        }
        // A run of an amsim without the progress board is still watched (without latency).
        let progress = services::open_board(&node, PROGRESS_BOARD)
            .ok()
            .and_then(|b| {
                let r = services::board_reader::<ProgressMsg>(&b, PROGRESS_BOARD).ok();
                boards.push(b);
                r
            });
        let svc = ServiceName::new(TELEMETRY).map_err(|e| anyhow!("{e:?}"))?;
        let ps = node
            .service_builder(&svc)
            .publish_subscribe::<TelemetryMsg>()
            .open()
            .map_err(|e| anyhow!("opening {TELEMETRY} in domain `{}`: {e:?}", live.name))?;
        let telemetry = ps.subscriber_builder().create().map_err(|e| {
            anyhow!(
                "subscribing to {TELEMETRY} in domain `{}`: {e:?} (at most {} subscribers \
                 at once)",
                live.name,
                services::TELEMETRY_MAX_SUBSCRIBERS
            )
        })?;
        Ok(Self {
            telemetry,
            control,
            status,
            progress,
            _telemetry: ps,
            _boards: boards,
            _node: node,
        })
    }

    /// Hand every telemetry row received so far to `model`; returns how many arrived. A row
    /// of another layout is an error.
    pub fn drain(&mut self, model: &mut Model) -> Result<usize> {
        let mut n = 0;
        loop {
            let sample = self
                .telemetry
                .receive()
                .map_err(|e| anyhow!("receiving on {TELEMETRY}: {e:?}"))?;
            let Some(s) = sample else {
                return Ok(n);
            };
            let msg: &TelemetryMsg = s.payload();
            if msg.layout != LAYOUT_VERSION || msg.columns as usize != NUM_COLUMNS {
                bail!(
                    "a telemetry row has layout version {} with {} columns; this amsim speaks \
                     layout version {LAYOUT_VERSION} with {NUM_COLUMNS}",
                    msg.layout,
                    msg.columns
                );
            }
            model.push(msg.k, &msg.row);
            n += 1;
        }
    }

    /// The orchestrator's latest control message.
    pub fn control(&self) -> ControlMsg {
        *self.control.get()
    }

    /// The nodes' latest statuses, in [`Role::ALL`] order.
    pub fn statuses(&self) -> [StatusMsg; 3] {
        [0, 1, 2].map(|i| *self.status[i].get())
    }

    /// The plant's latest progress board (layout 0 before it was first written).
    pub fn progress(&self) -> ProgressMsg {
        self.progress.as_ref().map(|p| *p.get()).unwrap_or_default()
    }
}
