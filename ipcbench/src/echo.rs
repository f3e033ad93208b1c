//! The echo process's entry point (`amsim bench ipc-echo --spec <json>`).

use crate::chain;
use crate::error::{BenchError, Result};
use crate::iox_pubsub::{self, Side};
use crate::iox_reqres;
use crate::pingpong;
use crate::sockets;
use crate::spec::{EchoReport, EchoSpec, Scenario, Transport};
use amsim_ipc::domain::Domain;

/// Run the echo side described by the JSON `spec` to completion and return its report (the
/// caller prints it as one JSON line on stdout). The process dies with its parent
/// (`PR_SET_PDEATHSIG`), so a killed benchmark leaves no spinning echo behind.
pub fn run(spec: &str) -> Result<EchoReport> {
    // SAFETY: PR_SET_PDEATHSIG takes a signal number and affects only this process.
    unsafe {
        libc::prctl(
            libc::PR_SET_PDEATHSIG,
            libc::SIGKILL as libc::c_ulong,
            0,
            0,
            0,
        )
    };
    amsim_ipc::clock::tighten_timer_slack();
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    let spec: EchoSpec = serde_json::from_str(spec)?;
    spec.case.validate()?;
    amsim_ipc::sched::pin(spec.cpu)
        .map_err(|e| BenchError::io(format!("sched_setaffinity({:?})", spec.cpu), e))?;
    let domain = Domain {
        prefix: spec.prefix.clone(),
        root: spec.root.clone(),
        name: None,
    };
    let config = domain
        .config()
        .map_err(|source| BenchError::ipc("domain config", source))?;
    let case = spec.case;
    let warmup = case.warmup;
    let mut rep = match (case.scenario, spec.role) {
        (Scenario::Chain, Some(role)) => chain::node(&config, role, warmup)?,
        (Scenario::PingPong(Transport::IoxReqres), None) => {
            iox_reqres::with_link(Side::Echo, case.size, &config, |l| {
                pingpong::echo(l, warmup)
            })?
        }
        (Scenario::PingPong(t), None) if t.is_iceoryx() => {
            iox_pubsub::with_link(t, Side::Echo, case.size, &config, |l| {
                pingpong::echo(l, warmup)
            })?
        }
        (Scenario::PingPong(t), None) => {
            let dir = std::path::Path::new(&spec.endpoint)
                .parent()
                .map(|p| p.to_path_buf())
                .unwrap_or_else(std::env::temp_dir);
            let mut link = sockets::connect(t, &spec.endpoint, case.size, &dir)?;
            pingpong::echo(&mut *link, warmup)?
        }
        (s, r) => {
            return Err(BenchError::Spec(format!(
                "echo for {} with role {r:?}",
                s.name()
            )))
        }
    };
    rep.cpu = spec.cpu.map_or(-1, |c| c as i64);
    Ok(rep)
}
