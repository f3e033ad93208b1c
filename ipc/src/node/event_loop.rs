//! The one node event loop. A role implements [`Node`] — open its ports, take an input if one
//! is there, handle one sample — and [`serve`] does the rest, the same for every role: the
//! handshake, the blocking wait on the node's one listener, the watchdog on the upstream's
//! silence, the optional per-sample deadline, the progress on the status blackboard and the
//! stop (docs/ipc-protocol.md).

use super::context::Context;
use super::stall::WAIT_CHUNK;
use crate::clock::now_ns;
use crate::error::{IpcError, Result};
use crate::role::Role;
use std::path::Path;
use std::time::Duration;

/// After the last sample, how long a node waits for the orchestrator's stop before it ends on
/// its own (its watchdog no longer applies: nothing more is expected).
pub const FINAL_WAIT: Duration = Duration::from_secs(30);

/// What a node wants after it has handled a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Wait for the next input.
    Next {
        /// Samples completed (published on the status blackboard; the orchestrator reads it
        /// to say at which sample a node failed).
        done: u64,
        /// A monotonic time (ns) after which [`Node::on_deadline`] is called if no input
        /// has arrived (realtime plant); `None`: wait until the watchdog fires.
        due_ns: Option<u64>,
    },
    /// The node's part of the run is over (the plant logged its last row, or diverged).
    Finished,
}

impl Flow {
    /// Wait for the next input, without a deadline, `done` samples completed.
    pub fn next(done: u64) -> Self {
        Self::Next { done, due_ns: None }
    }
}

/// What [`Context::next_input`] delivers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Event<T> {
    /// An input arrived.
    Input(T),
    /// The deadline passed first.
    Deadline,
}

/// One node role: everything that differs between roles. The loop around it is [`serve`].
pub trait Node: Sized {
    /// The role this node plays.
    const ROLE: Role;
    /// What it waits for, for the watchdog's message ("measurement from the plant").
    const WAITING_FOR: &'static str;
    /// One input (a message, or messages matched by sample index).
    type Input;

    /// Open the role's ports and build its state; runs before the node reports ready, so no
    /// sample can be published before every subscriber exists.
    fn open(ctx: &Context) -> Result<Self>;

    /// After go, before the first input (the plant publishes sample 0 here).
    fn start(&mut self) -> Result<Flow> {
        Ok(Flow::next(0))
    }

    /// The next input if one has arrived; never blocks (drains the role's subscribers).
    fn poll(&mut self) -> Result<Option<Self::Input>>;

    /// Handle one input: the role's per-sample work.
    fn on_input(&mut self, input: Self::Input) -> Result<Flow>;

    /// The deadline of the last [`Flow::Next`] passed without an input (`done` samples
    /// completed). Default: keep waiting, without a deadline.
    fn on_deadline(&mut self, done: u64) -> Result<Flow> {
        Ok(Flow::next(done))
    }

    /// Told to stop (orchestrator or signal) with `done` samples completed. Default: a normal
    /// end (the observer and controller are stopped when the plant is done).
    fn on_stop(&mut self, done: u64) -> Result<()> {
        let _ = done;
        Ok(())
    }

    /// The loop ended with `result` (called once, whenever [`Node::open`] succeeded): flush,
    /// write reports; returns the node's final result.
    fn finish(self, result: Result<()>) -> Result<()> {
        result
    }
}

impl Context {
    /// Block until `poll` yields an input, the deadline `due_ns` (monotonic ns) passes, or the
    /// node is told to stop (`Ok(None)`). Fails with [`IpcError::Watchdog`] when no input has
    /// arrived for the watchdog time (checked while waiting without a deadline, and when a
    /// deadline passes); the node's own stalls ([`super::stall`]) do not count as silence.
    pub fn next_input<T>(
        &mut self,
        waiting_for: &'static str,
        due_ns: Option<u64>,
        mut poll: impl FnMut() -> Result<Option<T>>,
    ) -> Result<Option<Event<T>>> {
        let watchdog = self.watchdog();
        self.stall.back(now_ns());
        loop {
            if let Some(input) = poll()? {
                let now = now_ns();
                self.last_input_ns = now;
                self.stall.input(now);
                return Ok(Some(Event::Input(input)));
            }
            if self.should_stop() {
                return Ok(None);
            }
            let silent = Duration::from_nanos(
                now_ns()
                    .saturating_sub(self.last_input_ns)
                    .saturating_sub(self.stall.since_input_ns),
            );
            if due_ns.is_none() && self.done() > self.scenario.intervals() {
                // Every sample is done: nothing more is expected, so silence is no failure
                // (the plant may take long to flush and exit on a loaded machine). Wait for
                // the orchestrator's stop, bounded.
                if silent >= FINAL_WAIT {
                    return Ok(None);
                }
                self.inbox
                    .wait((FINAL_WAIT - silent).min(Duration::from_millis(100)))?;
                continue;
            }
            let fired = || IpcError::Watchdog {
                role: self.role,
                waiting_for,
                timeout_ms: watchdog.as_millis() as u64,
                after: self.done(),
            };
            let wait = match due_ns {
                None if silent >= watchdog => return Err(fired()),
                None => watchdog - silent,
                Some(due) => {
                    let now = now_ns();
                    if now >= due && silent >= watchdog {
                        return Err(fired());
                    }
                    if now >= due {
                        return Ok(Some(Event::Deadline));
                    }
                    Duration::from_nanos(due - now)
                }
            };
            let wait = wait.min(WAIT_CHUNK);
            let before = now_ns();
            self.inbox.wait(wait)?;
            self.stall.waited(before, wait.as_nanos() as u64, now_ns());
        }
    }
}

/// Run the node `N` of the run described at `spec_path`: join the run, open the role, do the
/// handshake, then loop — wait for an input, hand it to the role — until the role is finished,
/// the node is told to stop, or its watchdog fires. The final phase (`Done` / `Failed`) is
/// published in every case.
pub fn serve<N: Node>(spec_path: &Path) -> Result<()> {
    let mut ctx = Context::open(N::ROLE, spec_path)?;
    let result = N::open(&ctx).and_then(|mut node| {
        let r = drive(&mut ctx, &mut node);
        node.finish(r)
    });
    ctx.finish(&result);
    result
}

fn drive<N: Node>(ctx: &mut Context, node: &mut N) -> Result<()> {
    if ctx.handshake()?.is_none() {
        return node.on_stop(0);
    }
    let mut flow = node.start()?;
    loop {
        let Flow::Next { done, due_ns } = flow else {
            return Ok(());
        };
        ctx.set_done(done);
        flow = match ctx.next_input(N::WAITING_FOR, due_ns, || node.poll())? {
            Some(Event::Input(input)) => node.on_input(input)?,
            Some(Event::Deadline) => node.on_deadline(done)?,
            None => return node.on_stop(done),
        };
    }
}
