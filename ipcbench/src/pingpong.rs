//! The two ends of a ping-pong over any [`Link`]: the handshake, the timed loop of the
//! benchmark side and the echo loop.

use crate::error::{BenchError, Result};
use crate::link::Link;
use crate::spec::{Case, EchoReport, Pacing};
use crate::stats::{histogram, record};
use crate::wire::{Header, HELLO, STOP};
use amsim_ipc::clock::{now_ns, process_cpu_ns, sleep_until};
use hdrhistogram::Histogram;
use std::time::{Duration, Instant};

/// How long either side waits for one message before giving up.
pub const MESSAGE_TIMEOUT: Duration = Duration::from_secs(10);
/// How long the benchmark side keeps sending hellos.
pub const HANDSHAKE_TIMEOUT: Duration = Duration::from_secs(20);
/// How long the echo side waits for the next message.
pub const IDLE_TIMEOUT: Duration = Duration::from_secs(30);

/// What the benchmark side measured.
#[derive(Debug)]
pub struct PingResult {
    /// Round trip: before serializing/loaning → after receiving/deserializing the reply, ns.
    pub rtt: Histogram<u64>,
    /// One way by the timestamps in the payload: send start → echo had it, ns.
    pub oneway: Histogram<u64>,
    /// Serialization + deserialization on the benchmark side per round trip, ns (sockets).
    pub serde: Histogram<u64>,
    /// CPU time of the benchmark process over the measured iterations, ns.
    pub cpu_ns: u64,
    /// Wall time of the measured iterations, ns.
    pub wall_ns: u64,
    /// Stale messages discarded (late handshake replies).
    pub discarded: u64,
}

/// Send hellos every 5 ms until one comes back (a sample sent before the peer's port exists
/// is lost, so the first measured message must wait for this). A lossless link gets one
/// hello: repeating a large one would have both sides blocked in `send` at once.
pub fn handshake(link: &mut dyn Link) -> Result<()> {
    if link.lossless() {
        link.send(&Header {
            seq: HELLO,
            ..Header::default()
        })?;
        return match link.recv(HANDSHAKE_TIMEOUT)? {
            Some(r) if r.header.seq == HELLO => Ok(()),
            Some(r) => Err(BenchError::Protocol(format!(
                "handshake reply {}",
                r.header.seq
            ))),
            None => Err(BenchError::Timeout("no handshake reply".into())),
        };
    }
    let start = Instant::now();
    let mut n = 0;
    while start.elapsed() < HANDSHAKE_TIMEOUT {
        link.send(&Header {
            seq: HELLO | n,
            ..Header::default()
        })?;
        n += 1;
        if let Some(r) = link.recv(Duration::from_millis(5))? {
            if r.header.seq & HELLO != 0 && r.header.seq != STOP {
                return Ok(());
            }
        }
    }
    Err(BenchError::Timeout(format!(
        "no handshake reply within {} s",
        HANDSHAKE_TIMEOUT.as_secs()
    )))
}

/// The benchmark side: handshake, `warmup` + `iterations` round trips, then stop the echo.
pub fn ping(link: &mut dyn Link, case: &Case) -> Result<PingResult> {
    handshake(link)?;
    let mut rtt = histogram();
    let mut oneway = histogram();
    let mut serde = histogram();
    let total = case.warmup + case.iterations;
    let period = match case.pacing {
        Pacing::BackToBack => None,
        Pacing::Paced { period_us } => Some(period_us * 1000),
    };
    let mut next = now_ns();
    let (mut cpu0, mut wall0) = (process_cpu_ns(), now_ns());
    let mut discarded = 0;
    for seq in 0..total {
        if seq == case.warmup {
            cpu0 = process_cpu_ns();
            wall0 = now_ns();
        }
        if let Some(p) = period {
            next += p;
            sleep_until(next);
            next = next.max(now_ns().saturating_sub(p));
        }
        link.take_serde_ns();
        let t0 = now_ns();
        link.send(&Header {
            seq,
            ping_send_ns: t0,
            ..Header::default()
        })?;
        let r = loop {
            match link.recv(MESSAGE_TIMEOUT)? {
                None => {
                    return Err(BenchError::Timeout(format!(
                        "no reply to message {seq} within {} s",
                        MESSAGE_TIMEOUT.as_secs()
                    )))
                }
                Some(r) if r.header.seq == seq => break r,
                Some(r) if r.header.seq & HELLO != 0 => discarded += 1,
                Some(r) => {
                    return Err(BenchError::Protocol(format!(
                        "reply {} to message {seq}",
                        r.header.seq
                    )))
                }
            }
        };
        let t1 = now_ns();
        if seq >= case.warmup {
            record(&mut rtt, t1 - t0);
            record(&mut oneway, r.header.echo_recv_ns.saturating_sub(t0));
            let s = link.take_serde_ns();
            if s > 0 {
                record(&mut serde, s);
            }
        }
    }
    let cpu_ns = process_cpu_ns() - cpu0;
    let wall_ns = now_ns() - wall0;
    link.send(&Header {
        seq: STOP,
        ..Header::default()
    })?;
    // Wait for the echo's acknowledgement before the ports go away (a request or sample
    // whose sender is gone may never be delivered).
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(2) {
        match link.recv(Duration::from_millis(100))? {
            Some(r) if r.header.seq == STOP => break,
            _ => {}
        }
    }
    Ok(PingResult {
        rtt,
        oneway,
        serde,
        cpu_ns,
        wall_ns,
        discarded,
    })
}

/// The echo side: answer every message (reading its header and last byte, stamping the
/// receive and send times) until [`STOP`], which it acknowledges.
pub fn echo(link: &mut dyn Link, warmup: u64) -> Result<EchoReport> {
    let mut rep = EchoReport::default();
    let mut cpu0 = None;
    loop {
        let Some(r) = link.recv(IDLE_TIMEOUT)? else {
            return Err(BenchError::Timeout(format!(
                "benchmark side silent for {} s",
                IDLE_TIMEOUT.as_secs()
            )));
        };
        let seq = r.header.seq;
        if seq == STOP {
            // Acknowledge (best effort: the benchmark side only waits for it briefly).
            let _ = link.send(&r.header);
            break;
        }
        rep.touched = rep.touched.wrapping_add(u64::from(r.last));
        if seq == warmup {
            cpu0 = Some(process_cpu_ns());
        }
        let reply = Header {
            seq,
            ping_send_ns: r.header.ping_send_ns,
            echo_recv_ns: r.recv_ns,
            echo_send_ns: now_ns(),
        };
        let sent = link.send(&reply);
        if seq & HELLO == 0 {
            sent?;
            if seq >= warmup {
                rep.measured += 1;
            }
        }
        rep.messages += 1;
    }
    rep.cpu_ns = cpu0.map_or(0, |c| process_cpu_ns() - c);
    Ok(rep)
}
