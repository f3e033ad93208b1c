//! The three-hop chain plant → observer → controller → plant over iceoryx2, with the real
//! payload types (`MeasurementMsg`, `EstimateMsg`, `CommandMsg`) and the real service layout
//! (pub/sub paired with event services) of `amsim-ipc`.
//!
//! The benchmark process plays the plant; the observer and the controller are echo processes.
//! Every node blocks on its listener — on two cores, three busy-polling processes collapse.
//! The nodes copy fields from their input into their output (touching the payload) but do
//! not run the estimator or the control law: this measures the transport of the loop, not
//! its arithmetic. One-way hop latencies come from the timestamps the payloads carry.

use crate::error::{BenchError, Result};
use crate::pingpong::{PingResult, HANDSHAKE_TIMEOUT, IDLE_TIMEOUT, MESSAGE_TIMEOUT};
use crate::spec::{Case, ChainRole, EchoReport, Pacing};
use crate::stats::{histogram, record};
use crate::wire::{HELLO, STOP};
use amsim_ipc::clock::{now_ns, process_cpu_ns, sleep_until};
use amsim_ipc::payload::{CommandMsg, EstimateMsg, MeasurementMsg};
use amsim_ipc::services::{create_node, Inbox, Intake, Outlet, COMMAND, ESTIMATE, MEASUREMENT};
use hdrhistogram::Histogram;
use std::time::{Duration, Instant};

fn ice(what: &'static str) -> impl FnOnce(amsim_ipc::IpcError) -> BenchError {
    move |source| BenchError::ipc(what, source)
}

/// What the plant side measured, beyond the loop latency.
#[derive(Debug)]
pub struct ChainResult {
    /// Loop (`rtt`: measurement sent → command received) and the first hop as `oneway`.
    pub ping: PingResult,
    /// One-way latency of each hop: plant → observer, observer → controller,
    /// controller → plant, ns.
    pub hops: [Histogram<u64>; 3],
}

/// Wait on `inbox` until `take` yields a value or `timeout` passes.
fn next<T>(
    inbox: &Inbox,
    timeout: Duration,
    mut take: impl FnMut() -> Result<Option<T>>,
) -> Result<Option<T>> {
    let start = Instant::now();
    loop {
        if let Some(v) = take()? {
            return Ok(Some(v));
        }
        let left = timeout.saturating_sub(start.elapsed());
        if left.is_zero() {
            return Ok(None);
        }
        inbox.wait(left).map_err(ice("listener wait"))?;
    }
}

/// The plant: handshake, then `warmup` + `iterations` loops; stops the nodes at the end.
pub fn plant(
    config: &iceoryx2::config::Config,
    case: &Case,
    spawn: impl FnOnce() -> Result<()>,
) -> Result<ChainResult> {
    let node = create_node("bench-plant", config).map_err(ice("node"))?;
    let out =
        Outlet::<MeasurementMsg>::open(&node, MEASUREMENT).map_err(ice("measurement outlet"))?;
    let inp = Intake::<CommandMsg>::open(&node, COMMAND).map_err(ice("command intake"))?;
    let inbox = Inbox::open(&node, COMMAND).map_err(ice("command inbox"))?;
    spawn()?;
    let take = || inp.take().map_err(ice("receive command"));

    let start = Instant::now();
    let mut n = 0;
    loop {
        if start.elapsed() > HANDSHAKE_TIMEOUT {
            return Err(BenchError::Timeout("chain handshake".into()));
        }
        out.send(MeasurementMsg {
            layout: amsim_ipc::payload::LAYOUT_VERSION,
            _pad: 0,
            k: HELLO | n,
            ..MeasurementMsg::default()
        })
        .map_err(ice("send measurement"))?;
        n += 1;
        if let Some(c) = next(&inbox, Duration::from_millis(5), take)? {
            if c.k & HELLO != 0 {
                break;
            }
        }
    }

    let mut rtt = histogram();
    let mut oneway = histogram();
    let mut hops = [histogram(), histogram(), histogram()];
    let period = match case.pacing {
        Pacing::BackToBack => None,
        Pacing::Paced { period_us } => Some(period_us * 1000),
    };
    let mut next_tick = now_ns();
    let (mut cpu0, mut wall0) = (process_cpu_ns(), now_ns());
    let mut discarded = 0;
    let mut state = [0.0; 12];
    for k in 0..case.warmup + case.iterations {
        if k == case.warmup {
            cpu0 = process_cpu_ns();
            wall0 = now_ns();
        }
        if let Some(p) = period {
            next_tick += p;
            sleep_until(next_tick);
            next_tick = next_tick.max(now_ns().saturating_sub(p));
        }
        state[0] = k as f64;
        let t0 = now_ns();
        out.send(MeasurementMsg {
            layout: amsim_ipc::payload::LAYOUT_VERSION,
            _pad: 0,
            k,
            t: k as f64 * 1e-3,
            state,
            sent_ns: t0,
            ..MeasurementMsg::default()
        })
        .map_err(ice("send measurement"))?;
        let c = loop {
            match next(&inbox, MESSAGE_TIMEOUT, take)? {
                None => return Err(BenchError::Timeout(format!("no command for sample {k}"))),
                Some(c) if c.k == k => break c,
                Some(c) if c.k & HELLO != 0 => discarded += 1,
                Some(c) => {
                    return Err(BenchError::Protocol(format!(
                        "command {} for sample {k}",
                        c.k
                    )))
                }
            }
        };
        let t1 = now_ns();
        if k >= case.warmup {
            let [meas_sent, obs_recv, est_sent] = c.chain_ns;
            record(&mut rtt, t1 - t0);
            record(&mut oneway, obs_recv.saturating_sub(meas_sent));
            record(&mut hops[0], obs_recv.saturating_sub(meas_sent));
            record(&mut hops[1], c.ctl_recv_ns.saturating_sub(est_sent));
            record(&mut hops[2], t1.saturating_sub(c.sent_ns));
        }
    }
    let cpu_ns = process_cpu_ns() - cpu0;
    let wall_ns = now_ns() - wall0;
    out.send(MeasurementMsg {
        layout: amsim_ipc::payload::LAYOUT_VERSION,
        _pad: 0,
        k: STOP,
        ..MeasurementMsg::default()
    })
    .map_err(ice("send stop"))?;
    // Wait for the stop to come around before the ports go away.
    let stop_start = Instant::now();
    while stop_start.elapsed() < Duration::from_secs(2) {
        if let Some(c) = next(&inbox, Duration::from_millis(100), take)? {
            if c.k == STOP {
                break;
            }
        }
    }
    Ok(ChainResult {
        ping: PingResult {
            rtt,
            oneway,
            serde: histogram(),
            cpu_ns,
            wall_ns,
            discarded,
        },
        hops,
    })
}

/// Run the observer or controller node until the plant's stop passes through (each node
/// forwards it, so it comes back to the plant).
pub fn node(config: &iceoryx2::config::Config, role: ChainRole, warmup: u64) -> Result<EchoReport> {
    let node = create_node(
        match role {
            ChainRole::Observer => "bench-observer",
            ChainRole::Controller => "bench-controller",
        },
        config,
    )
    .map_err(ice("node"))?;
    let mut rep = EchoReport::default();
    let mut cpu0 = None;
    let mut step = |k: u64, rep: &mut EchoReport| {
        if k == warmup {
            cpu0 = Some(process_cpu_ns());
        }
        if k & HELLO == 0 && k >= warmup {
            rep.measured += 1;
        }
        rep.messages += 1;
    };
    match role {
        ChainRole::Observer => {
            let inp = Intake::<MeasurementMsg>::open(&node, MEASUREMENT).map_err(ice("intake"))?;
            let inbox = Inbox::open(&node, MEASUREMENT).map_err(ice("inbox"))?;
            let out = Outlet::<EstimateMsg>::open(&node, ESTIMATE).map_err(ice("outlet"))?;
            loop {
                let m = next(&inbox, IDLE_TIMEOUT, || inp.take().map_err(ice("receive")))?
                    .ok_or_else(|| BenchError::Timeout("plant silent".into()))?;
                let recv = now_ns();
                rep.touched = rep.touched.wrapping_add(m.state[0] as u64);
                out.send(EstimateMsg {
                    layout: amsim_ipc::payload::LAYOUT_VERSION,
                    _pad: 0,
                    k: m.k,
                    t: m.t,
                    d_m: [m.state[0], m.state[1], m.state[2]],
                    l: [m.applied.u[1], m.applied.u[2], m.applied.u[3]],
                    meas_sent_ns: m.sent_ns,
                    obs_recv_ns: recv,
                    sent_ns: now_ns(),
                })
                .map_err(ice("send estimate"))?;
                if m.k == STOP {
                    break;
                }
                step(m.k, &mut rep);
            }
        }
        ChainRole::Controller => {
            let inp = Intake::<EstimateMsg>::open(&node, ESTIMATE).map_err(ice("intake"))?;
            let inbox = Inbox::open(&node, ESTIMATE).map_err(ice("inbox"))?;
            let out = Outlet::<CommandMsg>::open(&node, COMMAND).map_err(ice("outlet"))?;
            loop {
                let e = next(&inbox, IDLE_TIMEOUT, || inp.take().map_err(ice("receive")))?
                    .ok_or_else(|| BenchError::Timeout("observer silent".into()))?;
                let recv = now_ns();
                rep.touched = rep.touched.wrapping_add(e.d_m[0] as u64);
                out.send(CommandMsg {
                    layout: amsim_ipc::payload::LAYOUT_VERSION,
                    _pad0: 0,
                    k: e.k,
                    t: e.t,
                    d_m: e.d_m,
                    l: e.l,
                    chain_ns: [e.meas_sent_ns, e.obs_recv_ns, e.sent_ns],
                    ctl_recv_ns: recv,
                    sent_ns: now_ns(),
                    ..CommandMsg::default()
                })
                .map_err(ice("send command"))?;
                if e.k == STOP {
                    break;
                }
                step(e.k, &mut rep);
            }
        }
    }
    rep.cpu_ns = cpu0.map_or(0, |c| process_cpu_ns() - c);
    Ok(rep)
}
