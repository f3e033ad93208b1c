//! The one interface every transport implements for the ping and the echo side, and the
//! busy-poll helper.

use crate::wire::{Header, Received};
use std::time::{Duration, Instant};

/// One end of a two-process connection carrying benchmark messages of a fixed size.
pub trait Link {
    /// Send a message with header `h` (and the case's payload size).
    fn send(&mut self, h: &Header) -> crate::error::Result<()>;
    /// Wait up to `timeout` for the next message; `None` if none came.
    fn recv(&mut self, timeout: Duration) -> crate::error::Result<Option<Received>>;
    /// Time spent serializing and deserializing since the last call, ns (0 for iceoryx2).
    fn take_serde_ns(&mut self) -> u64 {
        0
    }
    /// Whether a message sent now surely reaches the peer (a connected socket). Then the
    /// handshake sends one hello and waits; otherwise it repeats hellos until one comes back.
    fn lossless(&self) -> bool {
        false
    }
}

/// Empty polls between two `sched_yield`s of a busy-poll loop.
pub const POLLS_PER_YIELD: u32 = 64;

/// Poll `f` until it yields a value or `timeout` passes. Spins with `spin_loop` hints and calls
/// `sched_yield` every [`POLLS_PER_YIELD`] empty polls, so that two pollers pinned to one core
/// hand the CPU over instead of each burning a whole time slice.
#[inline]
pub fn poll<T>(
    timeout: Duration,
    mut f: impl FnMut() -> crate::error::Result<Option<T>>,
) -> crate::error::Result<Option<T>> {
    let mut start: Option<Instant> = None;
    let mut n: u32 = 0;
    loop {
        if let Some(v) = f()? {
            return Ok(Some(v));
        }
        n = n.wrapping_add(1);
        if n % POLLS_PER_YIELD == 0 {
            std::thread::yield_now();
            let s = *start.get_or_insert_with(Instant::now);
            if s.elapsed() >= timeout {
                return Ok(None);
            }
        } else {
            std::hint::spin_loop();
        }
    }
}
