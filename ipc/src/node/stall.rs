//! This node's own stalls: wall time during which its process did not run although it should
//! have (SIGSTOP, a starved or paused machine). The watchdog does not count them as the
//! upstream's silence — when the whole machine stalls, every node is late by the same wall
//! time and none of them is to blame — and they are reported on the status blackboard, from
//! which the orchestrator recognises a machine stall (docs/ipc-protocol.md, "Watchdog").
//!
//! Two kinds are measured, both from the monotonic clock only: a wait that returned more than
//! [`STALL_MIN_NS`] after its timeout (waits are cut into [`WAIT_CHUNK`]s so that lateness
//! is measured within a chunk), and a sample whose handling took more than [`STALL_MIN_NS`]
//! and [`BUSY_FACTOR`] times the node's usual handling time.

use std::time::Duration;

/// A lateness (or handling time) at least this long is a stall, ns.
pub const STALL_MIN_NS: u64 = 20_000_000;
/// The longest single wait on the inbox (a longer wait is cut into chunks).
pub const WAIT_CHUNK: Duration = Duration::from_millis(10);
/// A sample's handling time above this multiple of the usual one (and above [`STALL_MIN_NS`])
/// is a stall, not work.
pub const BUSY_FACTOR: u64 = 8;

/// Measures this node's stalls (see the module documentation).
#[derive(Debug, Clone, Copy, Default)]
pub struct StallMeter {
    /// Stall time since the last input, ns (subtracted from the watchdog's silence).
    pub since_input_ns: u64,
    /// Stalls so far.
    pub count: u64,
    /// The longest stall, ns.
    pub longest_ns: u64,
    /// When the longest stall ended, monotonic ns.
    pub longest_end_ns: u64,
    /// When the last input was handed to the role, monotonic ns (`None`: not handling one).
    handed_ns: Option<u64>,
    /// Moving average of the handling time of a sample, ns.
    usual_busy_ns: u64,
}

impl StallMeter {
    /// An input arrived at `now` and is handed to the role: the silence starts again.
    #[inline]
    pub fn input(&mut self, now: u64) {
        self.since_input_ns = 0;
        self.handed_ns = Some(now);
    }

    /// The role handed control back at `now` (it waits for its next input).
    #[inline]
    pub fn back(&mut self, now: u64) {
        let Some(handed) = self.handed_ns.take() else {
            return;
        };
        let busy = now.saturating_sub(handed);
        if busy >= STALL_MIN_NS && busy > self.usual_busy_ns.saturating_mul(BUSY_FACTOR) {
            self.record(handed.saturating_add(self.usual_busy_ns), now);
        } else {
            self.usual_busy_ns = (self.usual_busy_ns * 7 + busy) / 8;
        }
    }

    /// A wait that asked for `asked` ns, begun at `before`, returned at `after`.
    #[inline]
    pub fn waited(&mut self, before: u64, asked: u64, after: u64) {
        let due = before.saturating_add(asked);
        if after.saturating_sub(due) >= STALL_MIN_NS {
            self.record(due, after);
        }
    }

    fn record(&mut self, start: u64, end: u64) {
        let len = end.saturating_sub(start);
        self.count += 1;
        self.since_input_ns += len;
        if len > self.longest_ns {
            self.longest_ns = len;
            self.longest_end_ns = end;
        }
    }
}

/// The stall that every node of a run went through at once: the overlap of each node's
/// longest stall `(length, end)` in ns, if they all overlap by at least [`STALL_MIN_NS`].
pub fn common_stall(longest: &[(u64, u64)]) -> Option<u64> {
    if longest.is_empty() || longest.iter().any(|&(len, _)| len == 0) {
        return None;
    }
    // A stall that ends before it began (a garbled status board) has no overlap.
    let start = longest
        .iter()
        .map(|&(len, end)| end.checked_sub(len))
        .collect::<Option<Vec<u64>>>()?
        .into_iter()
        .max()?;
    let end = longest.iter().map(|&(_, end)| end).min()?;
    let overlap = end.checked_sub(start)?;
    (overlap >= STALL_MIN_NS).then_some(overlap)
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    #[test]
    fn a_late_wait_and_a_long_handling_time_are_stalls_and_ordinary_ones_are_not() {
        let mut m = StallMeter::default();
        // Ordinary: waits that return on time or early, samples handled in 50 µs.
        for k in 0..100u64 {
            let t = k * MS;
            m.waited(t, 10 * MS, t + 10 * MS + MS);
            m.input(t + 11 * MS);
            m.back(t + 11 * MS + 50_000);
        }
        assert_eq!(m.count, 0);
        // A wait of 10 ms that came back 2 s late.
        let t = 1_000 * MS;
        m.input(t);
        m.back(t + 10_000);
        m.waited(t + MS, 10 * MS, t + 2_011 * MS);
        assert_eq!(
            (m.count, m.longest_ns, m.longest_end_ns),
            (1, 2_000 * MS, t + 2_011 * MS)
        );
        assert_eq!(m.since_input_ns, 2_000 * MS);
        // A sample handled in 3 s (the process was stopped while computing).
        m.input(t + 3_000 * MS);
        assert_eq!(m.since_input_ns, 0);
        m.back(t + 6_000 * MS);
        assert_eq!(m.count, 2);
        assert!(m.longest_ns > 2_999 * MS, "{}", m.longest_ns);
    }

    #[test]
    fn a_common_stall_is_the_overlap_of_every_nodes_longest_stall() {
        let s = 1_000 * MS;
        // Three nodes stopped from about 1 s to 3 s.
        let longest = [
            (2_000 * MS, s + 2_000 * MS),
            (1_990 * MS, s + 2_001 * MS),
            (1_995 * MS, s + 2_000 * MS),
        ];
        assert_eq!(common_stall(&longest), Some(1_989 * MS));
        // One node never stalled: no machine stall.
        assert_eq!(common_stall(&[(2_000 * MS, 3_000 * MS), (0, 0)]), None);
        // Stalls at different times: none.
        assert_eq!(
            common_stall(&[(100 * MS, 1_000 * MS), (100 * MS, 2_000 * MS)]),
            None
        );
        // A garbled board (a stall longer than the clock reading at its end): none, no panic.
        assert_eq!(common_stall(&[(u64::MAX, 5), (100 * MS, 2_000 * MS)]), None);
    }

    #[test]
    fn garbage_from_damaged_boards_is_no_common_stall_and_no_panic() {
        // A stall longer than its end time (corrupted shared memory) must not overflow.
        assert_eq!(common_stall(&[(u64::MAX, 5), (10, 20)]), None);
        assert_eq!(common_stall(&[(u64::MAX, u64::MAX), (1, 2)]), None);
    }
}
