//! iceoryx2 request-response link: one `[u8]`/`[u8]` service (`bench/rr`); the benchmark side
//! is the client, the echo side the server. iceoryx2 request-response has no wake-up of its
//! own, so both sides busy-poll (see [`crate::link::poll`]). Like pub/sub, only the header
//! and the last byte of a loaned chunk are written (see [`crate::iox_pubsub`]).

use crate::error::{BenchError, Result};
use crate::iox_pubsub::{node, service_name, Side, Svc};
use crate::link::{poll, Link};
use crate::wire::{Header, Received, HEADER_LEN};
use iceoryx2::active_request::ActiveRequest;
use iceoryx2::node::Node;
use iceoryx2::pending_response::PendingResponse;
use iceoryx2::port::client::Client;
use iceoryx2::port::server::Server;
use iceoryx2::service::port_factory::request_response;
use std::mem::MaybeUninit;
use std::time::Duration;

type Factory = request_response::PortFactory<Svc, [u8], (), [u8], ()>;
type Pending = PendingResponse<Svc, [u8], (), [u8], ()>;
type Active = ActiveRequest<Svc, [u8], (), [u8], ()>;

fn service(node: &Node<Svc>) -> Result<Factory> {
    node.service_builder(&service_name("bench/rr")?)
        .request_response::<[u8], [u8]>()
        .max_active_requests_per_client(4)
        .max_response_buffer_size(2)
        .max_servers(1)
        .max_clients(1)
        .open_or_create()
        .map_err(|e| BenchError::ice("request-response service", e))
}

#[inline]
fn fill(p: &mut [MaybeUninit<u8>], h: &Header) {
    let mut raw = [0u8; HEADER_LEN];
    h.write(&mut raw);
    for (d, s) in p[..HEADER_LEN].iter_mut().zip(raw) {
        d.write(s);
    }
    let last = p.len() - 1;
    p[last].write(h.seq as u8);
}

#[inline]
fn received(b: &[u8]) -> Result<Received> {
    let recv_ns = amsim_ipc::clock::now_ns();
    Ok(Received {
        header: Header::read(b)?,
        recv_ns,
        last: b[b.len() - 1],
    })
}

struct ClientLink {
    pending: Option<Pending>,
    client: Client<Svc, [u8], (), [u8], ()>,
    size: usize,
}

impl Link for ClientLink {
    fn send(&mut self, h: &Header) -> Result<()> {
        self.pending = None;
        let mut req = self
            .client
            .loan_slice_uninit(self.size)
            .map_err(|e| BenchError::ice("loan request", e))?;
        fill(req.payload_mut(), h);
        // SAFETY: header and last byte written; see the pub/sub link for the body.
        let req = unsafe { req.assume_init() };
        self.pending = Some(req.send().map_err(|e| BenchError::ice("send request", e))?);
        Ok(())
    }

    fn recv(&mut self, timeout: Duration) -> Result<Option<Received>> {
        let Some(p) = &self.pending else {
            return Err(BenchError::Protocol("receive without a request".into()));
        };
        let r = poll(timeout, || match p.receive() {
            Ok(Some(resp)) => received(resp.payload()).map(Some),
            Ok(None) => Ok(None),
            Err(e) => Err(BenchError::ice("receive response", e)),
        })?;
        if r.is_some() {
            self.pending = None;
        }
        Ok(r)
    }
}

struct ServerLink {
    active: Option<Active>,
    server: Server<Svc, [u8], (), [u8], ()>,
    size: usize,
}

impl Link for ServerLink {
    fn send(&mut self, h: &Header) -> Result<()> {
        let Some(active) = self.active.take() else {
            return Err(BenchError::Protocol("response without a request".into()));
        };
        let mut resp = active
            .loan_slice_uninit(self.size)
            .map_err(|e| BenchError::ice("loan response", e))?;
        fill(resp.payload_mut(), h);
        // SAFETY: header and last byte written; see the pub/sub link for the body.
        let resp = unsafe { resp.assume_init() };
        resp.send().map_err(|e| BenchError::ice("send response", e))
    }

    fn recv(&mut self, timeout: Duration) -> Result<Option<Received>> {
        let server = &self.server;
        let got = poll(timeout, || match server.receive() {
            Ok(Some(req)) => {
                let r = received(req.payload())?;
                Ok(Some((r, req)))
            }
            Ok(None) => Ok(None),
            Err(e) => Err(BenchError::ice("receive request", e)),
        })?;
        Ok(got.map(|(r, req)| {
            self.active = Some(req);
            r
        }))
    }
}

/// Open the request-response link for `side` with messages of `size` bytes and run `f` on it.
pub fn with_link<R>(
    side: Side,
    size: usize,
    config: &iceoryx2::config::Config,
    f: impl FnOnce(&mut dyn Link) -> Result<R>,
) -> Result<R> {
    let node = node(
        if side == Side::Ping {
            "bench-client"
        } else {
            "bench-server"
        },
        config,
    )?;
    let svc = service(&node)?;
    let r = match side {
        Side::Ping => {
            let client = svc
                .client_builder()
                .initial_max_slice_len(size)
                .create()
                .map_err(|e| BenchError::ice("client", e))?;
            f(&mut ClientLink {
                pending: None,
                client,
                size,
            })
        }
        Side::Echo => {
            let server = svc
                .server_builder()
                .initial_max_slice_len(size)
                .create()
                .map_err(|e| BenchError::ice("server", e))?;
            f(&mut ServerLink {
                active: None,
                server,
                size,
            })
        }
    };
    drop(svc);
    drop(node);
    r
}
