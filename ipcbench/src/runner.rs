//! Running one case: its own iceoryx2 domain and socket directory, CPU placement, the echo
//! process(es), the measurement, and cleanup of everything — also when something fails.

use crate::chain;
use crate::error::{BenchError, Result};
use crate::iox_pubsub::{self, Side};
use crate::iox_reqres;
use crate::link::Link;
use crate::pingpong::{self, PingResult};
use crate::result::{CaseResult, Status};
use crate::sockets;
use crate::spec::{Case, ChainRole, EchoReport, EchoSpec, Scenario, Transport};
use crate::stats::Summary;
use amsim_ipc::domain::Domain;
use amsim_ipc::load::{Load, Snapshot};
use amsim_ipc::sched;
use std::ffi::OsString;
use std::io::Read;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// How to start an echo process: a program, the arguments that select its echo entry point,
/// and how it gets the [`EchoSpec`] JSON.
#[derive(Debug, Clone)]
pub struct EchoCommand {
    /// The executable (usually the running `amsim` itself).
    pub program: PathBuf,
    /// Arguments that select the echo entry point, e.g. `["bench", "ipc-echo"]`.
    pub args: Vec<OsString>,
    /// `None`: the spec follows as `--spec <json>`; `Some(var)`: it is passed in the
    /// environment variable `var` instead (for hosts that reject unknown flags, e.g. a test
    /// harness re-executing itself).
    pub spec_env: Option<String>,
}

/// Removes the domain's shared memory and the socket directory on drop.
struct Resources {
    domain: Domain,
    dir: PathBuf,
}

impl Drop for Resources {
    fn drop(&mut self) {
        let n = self.domain.remove_resources();
        tracing::debug!(files = n, prefix = %self.domain.prefix, "removed iceoryx2 resources");
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Kills and reaps the child on drop unless it was [`Echo::finish`]ed.
struct Echo {
    child: Option<Child>,
}

impl Echo {
    fn spawn(cmd: &EchoCommand, spec: &EchoSpec) -> Result<Self> {
        let json = serde_json::to_string(spec)?;
        let mut c = Command::new(&cmd.program);
        c.args(&cmd.args);
        match &cmd.spec_env {
            None => c.arg("--spec").arg(json),
            Some(var) => c.env(var, json),
        };
        let child = c
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| BenchError::io(format!("starting {}", cmd.program.display()), e))?;
        Ok(Self { child: Some(child) })
    }

    /// Wait (up to 20 s) for the echo to exit and parse its report.
    fn finish(mut self) -> Result<EchoReport> {
        let mut child = self.child.take().expect("finish is called once");
        let start = Instant::now();
        let status = loop {
            match child.try_wait() {
                Ok(Some(s)) => break s,
                Ok(None) if start.elapsed() < Duration::from_secs(20) => {
                    std::thread::sleep(Duration::from_millis(2))
                }
                Ok(None) => {
                    let _ = child.kill();
                    let _ = child.wait();
                    return Err(BenchError::Echo("did not exit after stop".into()));
                }
                Err(e) => return Err(BenchError::io("waiting for the echo", e)),
            }
        };
        let mut out = String::new();
        if let Some(mut s) = child.stdout.take() {
            s.read_to_string(&mut out)
                .map_err(|e| BenchError::io("reading the echo report", e))?;
        }
        if !status.success() {
            return Err(BenchError::Echo(format!("exited with {status}")));
        }
        // The report is the last line's JSON object (a test harness host may prefix it).
        let last = out.lines().last().unwrap_or_default();
        let line = last.find('{').map_or(last, |i| &last[i..]);
        serde_json::from_str(line)
            .map_err(|e| BenchError::Echo(format!("bad report `{line}`: {e}")))
    }
}

impl Drop for Echo {
    fn drop(&mut self) {
        if let Some(c) = &mut self.child {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn socket_dir() -> Result<PathBuf> {
    static N: AtomicU64 = AtomicU64::new(0);
    let d = std::env::temp_dir().join(format!(
        "amsim-ipcbench-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&d)
        .map_err(|e| BenchError::io(format!("creating {}", d.display()), e))?;
    Ok(d)
}

/// Pin the calling (single-threaded benchmark) process to `cpu`, or unpin it with `None`.
fn pin(cpu: Option<usize>) -> Result<()> {
    sched::pin(cpu).map_err(|e| BenchError::io(format!("sched_setaffinity({cpu:?})"), e))
}

/// Run `case` (echo processes started with `cmd`). Never panics on a failed case: the
/// result's [`Status`] says what happened — [`Status::NotApplicable`] (nothing run) when the
/// transport cannot carry the case. The benchmark process is unpinned afterwards.
pub fn run_case(case: &Case, cmd: &EchoCommand) -> CaseResult {
    if let Some(reason) = case.not_applicable() {
        return CaseResult::unmeasured(*case, Status::NotApplicable { reason });
    }
    if let Err(e) = case.validate() {
        let reason = e.to_string();
        return CaseResult::unmeasured(*case, Status::Failed { reason });
    }
    let started = Instant::now();
    let snap = Snapshot::take();
    let r = measure(case, cmd);
    let unpin = pin(None);
    let mut out = match r {
        Ok(r) => r,
        Err(e) => CaseResult::unmeasured(
            *case,
            Status::Failed {
                reason: e.to_string(),
            },
        ),
    };
    if let Err(e) = unpin {
        tracing::warn!("cannot unpin the benchmark process: {e}");
    }
    out.load = snap.load_since();
    out.elapsed_s = started.elapsed().as_secs_f64();
    out
}

fn measure(case: &Case, cmd: &EchoCommand) -> Result<CaseResult> {
    let res = Resources {
        domain: Domain::unique(),
        dir: socket_dir()?,
    };
    let config = res
        .domain
        .config()
        .map_err(|source| BenchError::ipc("domain config", source))?;
    let ping_cpu = case.placement.cpu(0);
    pin(ping_cpu)?;
    let spec = |index: usize, role: Option<ChainRole>, endpoint: &str| EchoSpec {
        case: *case,
        role,
        cpu: case.placement.cpu(index),
        prefix: res.domain.prefix.clone(),
        root: res.domain.root.clone(),
        endpoint: endpoint.to_string(),
    };
    let mut echoes: Vec<Echo> = Vec::new();
    let mut hops = None;
    let ping: PingResult = match case.scenario {
        Scenario::PingPong(t) if t.is_iceoryx() => {
            let mut run = |link: &mut dyn Link| {
                echoes.push(Echo::spawn(cmd, &spec(1, None, ""))?);
                pingpong::ping(link, case)
            };
            if t == Transport::IoxReqres {
                iox_reqres::with_link(Side::Ping, case.size, &config, run)?
            } else {
                iox_pubsub::with_link(t, Side::Ping, case.size, &config, &mut run)?
            }
        }
        Scenario::PingPong(t) => {
            let (ep, endpoint) = sockets::prepare(t, &res.dir)?;
            echoes.push(Echo::spawn(cmd, &spec(1, None, &endpoint))?);
            let mut link = sockets::accept(ep, case.size, pingpong::HANDSHAKE_TIMEOUT)?;
            pingpong::ping(&mut *link, case)?
        }
        Scenario::Chain => {
            let r = chain::plant(&config, case, || {
                echoes.push(Echo::spawn(cmd, &spec(1, Some(ChainRole::Observer), ""))?);
                echoes.push(Echo::spawn(cmd, &spec(2, Some(ChainRole::Controller), ""))?);
                Ok(())
            })?;
            hops = Some(r.hops.each_ref().map(Summary::of));
            r.ping
        }
    };
    let mut cpus = vec![ping_cpu.map_or(-1, |c| c as i64)];
    let mut echo_cpu = 0u64;
    for e in echoes {
        let rep = e.finish()?;
        if rep.measured != case.iterations {
            return Err(BenchError::Echo(format!(
                "answered {} measured messages, expected {}",
                rep.measured, case.iterations
            )));
        }
        echo_cpu += rep.cpu_ns;
        cpus.push(rep.cpu);
    }
    let n = case.iterations as f64;
    let serde = (!ping.serde.is_empty()).then_some(ping.serde);
    Ok(CaseResult {
        case: *case,
        status: Status::Ok,
        rtt: Some(ping.rtt),
        oneway: Some(ping.oneway),
        serde,
        hops,
        cpu_ping_ns: ping.cpu_ns as f64 / n,
        cpu_echo_ns: echo_cpu as f64 / n,
        cpus,
        load: Load::default(),
        elapsed_s: 0.0,
    })
}
