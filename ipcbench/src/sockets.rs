//! Socket links: Unix stream, Unix datagram and UDP on loopback, all blocking, carrying the
//! postcard form of the message (see [`crate::wire`]).
//!
//! - Unix stream: one frame (`u32` length + postcard) per message, `write_all` / `read_exact`.
//! - Unix datagram: the frame is cut into datagrams of at most [`DGRAM_CHUNK`] bytes (Unix
//!   datagrams are reliable and ordered; one is limited by the socket buffer, 208 KiB here).
//! - UDP: one datagram per message; messages above [`crate::wire::UDP_MAX_PAYLOAD`] are not
//!   applicable (the IPv4 limit), never fragmented by us.
//!
//! Rendezvous: the benchmark side binds first ([`prepare`]), passes the address to the echo
//! process, then [`accept`]s it (stream) or waits for its registration datagram.

use crate::error::{BenchError, Result};
use crate::link::Link;
use crate::spec::Transport;
use crate::wire::{self, Header, Received, HEADER_LEN};
use std::io::{ErrorKind, Read, Write};
use std::net::UdpSocket;
use std::os::unix::net::{UnixDatagram, UnixListener, UnixStream};
use std::path::Path;
use std::time::{Duration, Instant};

/// Largest Unix datagram sent.
pub const DGRAM_CHUNK: usize = 64 * 1024;
/// Longest wait for the rest of a message once its first bytes arrived.
const REST_TIMEOUT: Duration = Duration::from_secs(10);
/// The echo side's registration datagram.
const REGISTER: &[u8] = b"amsim-ipcbench-hello";

/// The benchmark side's socket before the echo process connected.
pub enum Endpoint {
    /// Listening Unix stream socket.
    Stream(UnixListener),
    /// Bound Unix datagram socket.
    UnixDgram(UnixDatagram),
    /// Bound UDP socket.
    Udp(UdpSocket),
}

fn io(what: &str) -> impl FnOnce(std::io::Error) -> BenchError + '_ {
    move |e| BenchError::io(what, e)
}

/// Bind the benchmark side of `transport` (Unix sockets inside `dir`); returns the endpoint
/// and the address to give to the echo process.
pub fn prepare(transport: Transport, dir: &Path) -> Result<(Endpoint, String)> {
    match transport {
        Transport::UdsStream => {
            let p = dir.join("stream.sock");
            let l = UnixListener::bind(&p).map_err(io("bind unix stream"))?;
            Ok((Endpoint::Stream(l), p.display().to_string()))
        }
        Transport::UdsDgram => {
            let p = dir.join("ping.sock");
            let s = UnixDatagram::bind(&p).map_err(io("bind unix datagram"))?;
            Ok((Endpoint::UnixDgram(s), p.display().to_string()))
        }
        Transport::Udp => {
            let s = UdpSocket::bind("127.0.0.1:0").map_err(io("bind udp"))?;
            let a = s.local_addr().map_err(io("udp address"))?;
            Ok((Endpoint::Udp(s), a.to_string()))
        }
        other => Err(BenchError::Spec(format!(
            "{other} is not a socket transport"
        ))),
    }
}

/// Wait (up to `timeout`) for the echo process to connect; return the benchmark side's link.
pub fn accept(ep: Endpoint, size: usize, timeout: Duration) -> Result<Box<dyn Link>> {
    let kind = match ep {
        Endpoint::Stream(l) => {
            l.set_nonblocking(true)
                .map_err(io("nonblocking listener"))?;
            let start = Instant::now();
            loop {
                match l.accept() {
                    Ok((s, _)) => {
                        s.set_nonblocking(false).map_err(io("blocking stream"))?;
                        break Kind::Stream(s);
                    }
                    Err(e) if e.kind() == ErrorKind::WouldBlock => {
                        if start.elapsed() > timeout {
                            return Err(BenchError::Timeout("echo never connected".into()));
                        }
                        std::thread::sleep(Duration::from_millis(1));
                    }
                    Err(e) => return Err(BenchError::io("accept", e)),
                }
            }
        }
        Endpoint::UnixDgram(s) => {
            s.set_read_timeout(Some(timeout)).map_err(io("timeout"))?;
            let mut b = [0u8; 64];
            let (_, peer) = s.recv_from(&mut b).map_err(io("echo registration"))?;
            let path = peer
                .as_pathname()
                .ok_or_else(|| BenchError::Protocol("unnamed datagram peer".into()))?
                .to_path_buf();
            s.connect(&path).map_err(io("connect datagram"))?;
            Kind::UnixDgram(s)
        }
        Endpoint::Udp(s) => {
            s.set_read_timeout(Some(timeout)).map_err(io("timeout"))?;
            let mut b = [0u8; 64];
            let (_, peer) = s.recv_from(&mut b).map_err(io("echo registration"))?;
            s.connect(peer).map_err(io("connect udp"))?;
            Kind::Udp(s)
        }
    };
    SockLink::new(kind, size).map(|l| Box::new(l) as Box<dyn Link>)
}

/// The echo side: connect to the benchmark side at `endpoint` (Unix sockets of the echo go
/// into `dir`).
pub fn connect(
    transport: Transport,
    endpoint: &str,
    size: usize,
    dir: &Path,
) -> Result<Box<dyn Link>> {
    let kind = match transport {
        Transport::UdsStream => {
            Kind::Stream(UnixStream::connect(endpoint).map_err(io("connect stream"))?)
        }
        Transport::UdsDgram => {
            let s = UnixDatagram::bind(dir.join("echo.sock")).map_err(io("bind echo datagram"))?;
            s.connect(endpoint).map_err(io("connect datagram"))?;
            s.send(REGISTER).map_err(io("register"))?;
            Kind::UnixDgram(s)
        }
        Transport::Udp => {
            let s = UdpSocket::bind("127.0.0.1:0").map_err(io("bind udp"))?;
            s.connect(endpoint).map_err(io("connect udp"))?;
            s.send(REGISTER).map_err(io("register"))?;
            Kind::Udp(s)
        }
        other => {
            return Err(BenchError::Spec(format!(
                "{other} is not a socket transport"
            )))
        }
    };
    SockLink::new(kind, size).map(|l| Box::new(l) as Box<dyn Link>)
}

enum Kind {
    Stream(UnixStream),
    UnixDgram(UnixDatagram),
    Udp(UdpSocket),
}

struct SockLink {
    kind: Kind,
    body: Vec<u8>,
    out: Vec<u8>,
    inp: Vec<u8>,
    serde_ns: u64,
    timeout: Option<Duration>,
}

fn timed_out(e: &std::io::Error) -> bool {
    matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut)
}

impl SockLink {
    /// A link over `kind`; sends time out after [`REST_TIMEOUT`] (a peer that stopped
    /// reading is an error, not a hang).
    fn new(kind: Kind, size: usize) -> Result<Self> {
        let w = match &kind {
            Kind::Stream(s) => s.set_write_timeout(Some(REST_TIMEOUT)),
            Kind::UnixDgram(s) => s.set_write_timeout(Some(REST_TIMEOUT)),
            Kind::Udp(s) => s.set_write_timeout(Some(REST_TIMEOUT)),
        };
        w.map_err(io("set write timeout"))?;
        let body = (0..size - HEADER_LEN).map(|i| (i % 251) as u8).collect();
        Ok(Self {
            kind,
            body,
            out: Vec::with_capacity(size + 64),
            inp: vec![0; size + 128],
            serde_ns: 0,
            timeout: None,
        })
    }

    fn set_timeout(&mut self, t: Duration) -> Result<()> {
        let t = t.max(Duration::from_micros(1));
        if self.timeout == Some(t) {
            return Ok(());
        }
        let r = match &self.kind {
            Kind::Stream(s) => s.set_read_timeout(Some(t)),
            Kind::UnixDgram(s) => s.set_read_timeout(Some(t)),
            Kind::Udp(s) => s.set_read_timeout(Some(t)),
        };
        r.map_err(io("set read timeout"))?;
        self.timeout = Some(t);
        Ok(())
    }

    /// Read one frame into `inp`; `Ok(None)` if nothing arrived within the current timeout.
    fn read_frame(&mut self) -> Result<Option<usize>> {
        match &mut self.kind {
            Kind::Stream(s) => {
                let mut got = 0;
                let mut want = 4;
                let mut first = None::<Instant>;
                while got < want {
                    match s.read(&mut self.inp[got..want]) {
                        Ok(0) => return Err(BenchError::Protocol("peer closed the stream".into())),
                        Ok(n) => {
                            got += n;
                            first.get_or_insert_with(Instant::now);
                            if want == 4 && got >= 4 {
                                want = 4 + wire::frame_len(&self.inp);
                                if want > self.inp.len() {
                                    return Err(BenchError::Protocol(format!("frame of {want} B")));
                                }
                            }
                        }
                        Err(e) if e.kind() == ErrorKind::Interrupted => {}
                        Err(e) if timed_out(&e) => match first {
                            None => return Ok(None),
                            Some(t) if t.elapsed() > REST_TIMEOUT => {
                                return Err(BenchError::Timeout("rest of a stream frame".into()))
                            }
                            Some(_) => {}
                        },
                        Err(e) => return Err(BenchError::io("read stream", e)),
                    }
                }
                Ok(Some(want))
            }
            Kind::UnixDgram(s) => {
                let n = match s.recv(&mut self.inp) {
                    Ok(n) => n,
                    Err(e) if timed_out(&e) => return Ok(None),
                    Err(e) => return Err(BenchError::io("recv datagram", e)),
                };
                if n < 4 {
                    return Err(BenchError::Protocol(format!("datagram of {n} B")));
                }
                let want = 4 + wire::frame_len(&self.inp);
                if want > self.inp.len() {
                    return Err(BenchError::Protocol(format!("frame of {want} B")));
                }
                let mut got = n;
                let start = Instant::now();
                while got < want {
                    match s.recv(&mut self.inp[got..want]) {
                        Ok(n) => got += n,
                        Err(e) if timed_out(&e) && start.elapsed() < REST_TIMEOUT => {}
                        Err(e) => return Err(BenchError::io("recv datagram chunk", e)),
                    }
                }
                Ok(Some(want))
            }
            Kind::Udp(s) => {
                let n = match s.recv(&mut self.inp) {
                    Ok(n) => n,
                    Err(e) if timed_out(&e) => return Ok(None),
                    Err(e) => return Err(BenchError::io("recv udp", e)),
                };
                if n < 4 || 4 + wire::frame_len(&self.inp) != n {
                    return Err(BenchError::Protocol(format!(
                        "truncated udp datagram of {n} B"
                    )));
                }
                Ok(Some(n))
            }
        }
    }
}

impl Link for SockLink {
    fn send(&mut self, h: &Header) -> Result<()> {
        let t = amsim_ipc::clock::now_ns();
        let n = wire::encode_frame(h, &self.body, &mut self.out)?;
        self.serde_ns += amsim_ipc::clock::now_ns() - t;
        let frame = &self.out[..n];
        match &mut self.kind {
            Kind::Stream(s) => s.write_all(frame).map_err(io("write stream")),
            Kind::UnixDgram(s) => {
                for c in frame.chunks(DGRAM_CHUNK) {
                    s.send(c).map_err(io("send datagram"))?;
                }
                Ok(())
            }
            Kind::Udp(s) => {
                let sent = s.send(frame).map_err(io("send udp"))?;
                if sent != n {
                    return Err(BenchError::Protocol(format!("udp sent {sent} of {n} B")));
                }
                Ok(())
            }
        }
    }

    fn recv(&mut self, timeout: Duration) -> Result<Option<Received>> {
        self.set_timeout(timeout)?;
        let Some(n) = self.read_frame()? else {
            return Ok(None);
        };
        let recv_ns = amsim_ipc::clock::now_ns();
        let (header, last) = wire::decode(&self.inp[4..n])?;
        self.serde_ns += amsim_ipc::clock::now_ns() - recv_ns;
        Ok(Some(Received {
            header,
            recv_ns,
            last,
        }))
    }

    fn take_serde_ns(&mut self) -> u64 {
        std::mem::take(&mut self.serde_ns)
    }

    fn lossless(&self) -> bool {
        true
    }
}
