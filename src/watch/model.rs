//! What `amsim watch` knows about a live run, apart from any terminal: the latest telemetry
//! row, the position and force errors now and worst so far, the rows seen and missed, and short
//! traces of y, z and F against their set-points for the charts.
//!
//! Errors follow MODEL.md §8: in position mode the 3-D distance ‖r_ref − r‖; in force mode
//! the y–z distance (x is force-controlled) and |F − F_d|. The set-points are the scenario's
//! references (`domain.json` carries the run's scenario) evaluated at the row's time, since a
//! telemetry row holds F_d but not the position set-points.

use amsim_controller::reference::ReferenceConfig;
use amsim_controller::sample::{column_index, NUM_COLUMNS};
use std::collections::VecDeque;

/// Seconds of simulated time the charts show.
pub const TRACE_SECONDS: f64 = 10.0;
/// Chart points per second of simulated time (rows in between are skipped for the charts
/// only; errors and worst values see every row).
pub const TRACE_RATE: f64 = 50.0;

/// Column indices the watch reads (resolved once by name, MODEL.md §9).
#[derive(Debug, Clone, Copy)]
struct Columns {
    t: usize,
    x: usize,
    y: usize,
    z: usize,
    f: usize,
    f_d: usize,
}

impl Columns {
    fn resolve() -> Self {
        let c = |name: &str| column_index(name).expect("a column of MODEL.md §9");
        Self {
            t: c("t"),
            x: c("x"),
            y: c("y"),
            z: c("z"),
            f: c("F"),
            f_d: c("F_d"),
        }
    }
}

/// The latest row, reduced to what the view shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Now {
    /// Sample index.
    pub k: u64,
    /// Time, s.
    pub t: f64,
    /// Position `[x, y, z]`, m.
    pub pos: [f64; 3],
    /// Position set-point `[x_d, y_d, z_d]`, m.
    pub pos_d: [f64; 3],
    /// Contact force F, N.
    pub force: f64,
    /// Desired force F_d, N.
    pub force_d: f64,
    /// Whether the x channel is in force mode.
    pub force_mode: bool,
    /// Position error (3-D in position mode, y–z in force mode), m.
    pub pos_err: f64,
    /// |F − F_d| in force mode, N (`None` in position mode).
    pub force_err: Option<f64>,
}

/// A worst value and when it happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Worst {
    /// The value.
    pub value: f64,
    /// Its time, s.
    pub t: f64,
}

impl Worst {
    fn update(slot: &mut Option<Worst>, value: f64, t: f64) {
        // A non-finite error (a diverging run) is the worst of all.
        let worse = match slot {
            None => true,
            Some(w) => value > w.value || (value.is_nan() && !w.value.is_nan()),
        };
        if worse {
            *slot = Some(Worst { value, t });
        }
    }
}

/// One chart's points: (t, value, set-point).
pub type Trace = VecDeque<(f64, f64, f64)>;

/// The accumulated state of a watched run.
#[derive(Debug, Clone)]
pub struct Model {
    cols: Columns,
    reference: ReferenceConfig,
    /// Samples of a complete run (N + 1).
    pub planned: u64,
    /// Sample period h, s.
    pub h: f64,
    /// Rows received.
    pub rows_seen: u64,
    /// Rows never received (gaps in k: a realtime run drops the oldest rows for a slow reader).
    pub rows_missed: u64,
    /// Rows of another layout version or column count (ignored).
    pub rows_refused: u64,
    /// The latest row.
    pub now: Option<Now>,
    /// Worst position error so far.
    pub worst_pos: Option<Worst>,
    /// Worst |F − F_d| so far (force mode only).
    pub worst_force: Option<Worst>,
    /// y against y_d.
    pub trace_y: Trace,
    /// z against z_d.
    pub trace_z: Trace,
    /// F against F_d.
    pub trace_f: Trace,
    stride: u64,
}

impl Model {
    /// An empty model of a run with `planned` samples of period `h` and these references.
    pub fn new(reference: ReferenceConfig, planned: u64, h: f64) -> Self {
        let stride = if h > 0.0 {
            ((1.0 / (TRACE_RATE * h)).round() as u64).max(1)
        } else {
            1
        };
        Self {
            cols: Columns::resolve(),
            reference,
            planned,
            h,
            rows_seen: 0,
            rows_missed: 0,
            rows_refused: 0,
            now: None,
            worst_pos: None,
            worst_force: None,
            trace_y: Trace::new(),
            trace_z: Trace::new(),
            trace_f: Trace::new(),
            stride,
        }
    }

    /// The next sample index expected.
    pub fn next_k(&self) -> u64 {
        self.now.map_or(0, |n| n.k + 1)
    }

    /// Take one telemetry row (sample `k`). Rows older than the latest (the service's history
    /// replayed to a late subscriber) are ignored; a jump forward counts the skipped rows as
    /// missed. Returns whether the row was used.
    pub fn push(&mut self, k: u64, row: &[f64; NUM_COLUMNS]) -> bool {
        if self.now.is_some() && k < self.next_k() {
            return false;
        }
        if self.now.is_some() {
            self.rows_missed += k - self.next_k();
        }
        self.rows_seen += 1;
        let c = self.cols;
        let t = row[c.t];
        let r = self.reference.at(t);
        let pos = [row[c.x], row[c.y], row[c.z]];
        let e = [pos[0] - r.pos[0], pos[1] - r.pos[1], pos[2] - r.pos[2]];
        let pos_err = if r.force_mode {
            (e[1] * e[1] + e[2] * e[2]).sqrt()
        } else {
            (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt()
        };
        let (force, force_d) = (row[c.f], row[c.f_d]);
        let force_err = r.force_mode.then(|| (force - force_d).abs());
        Worst::update(&mut self.worst_pos, pos_err, t);
        if let Some(fe) = force_err {
            Worst::update(&mut self.worst_force, fe, t);
        }
        self.now = Some(Now {
            k,
            t,
            pos,
            pos_d: r.pos,
            force,
            force_d,
            force_mode: r.force_mode,
            pos_err,
            force_err,
        });
        if k % self.stride == 0 {
            push_trace(&mut self.trace_y, (t, pos[1], r.pos[1]));
            push_trace(&mut self.trace_z, (t, pos[2], r.pos[2]));
            push_trace(&mut self.trace_f, (t, force, force_d));
        }
        true
    }

    /// Fraction of the run done, 0 to 1.
    pub fn fraction(&self) -> f64 {
        if self.planned == 0 {
            return 0.0;
        }
        (self.next_k() as f64 / self.planned as f64).clamp(0.0, 1.0)
    }

    /// Whether the last planned row has been seen.
    pub fn complete(&self) -> bool {
        self.planned > 0 && self.next_k() >= self.planned
    }

    /// The stage the references are in: `position` or `force`, with the phase number of a
    /// phased reference (`phase 2/5, force`).
    pub fn stage(&self) -> String {
        let Some(now) = self.now else {
            return "-".into();
        };
        let mode = if now.force_mode { "force" } else { "position" };
        let phases = &self.reference.phases;
        if phases.is_empty() {
            return mode.into();
        }
        let i = phases.iter().rposition(|p| p.start <= now.t).unwrap_or(0);
        format!("phase {}/{}, {mode}", i + 1, phases.len())
    }
}

fn push_trace(trace: &mut Trace, p: (f64, f64, f64)) {
    trace.push_back(p);
    while trace
        .front()
        .is_some_and(|&(t0, _, _)| p.0 - t0 > TRACE_SECONDS)
    {
        trace.pop_front();
    }
}

/// The bounds of a trace's values and set-points, widened so that a flat line is visible.
pub fn value_bounds(trace: &Trace) -> [f64; 2] {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &(_, v, r) in trace {
        for x in [v, r] {
            if x.is_finite() {
                lo = lo.min(x);
                hi = hi.max(x);
            }
        }
    }
    if lo > hi {
        return [-1.0, 1.0];
    }
    let pad = ((hi - lo) * 0.1)
        .max(1e-3 * hi.abs().max(lo.abs()))
        .max(1e-6);
    [lo - pad, hi + pad]
}

/// Latency percentiles in µs from the plant's progress board: `[p50, p99, p99.9, max]`, `None`
/// before any latency was recorded.
pub fn latency_us(p: &amsim_ipc::payload::ProgressMsg) -> Option<[f64; 4]> {
    (p.latency_count > 0).then(|| {
        [
            p.latency_p50_ns,
            p.latency_p99_ns,
            p.latency_p999_ns,
            p.latency_max_ns,
        ]
        .map(|ns| ns as f64 / 1000.0)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use amsim_controller::Scenario;

    fn row(t: f64, x: f64, y: f64, z: f64, f: f64, f_d: f64) -> [f64; NUM_COLUMNS] {
        let mut r = [0.0; NUM_COLUMNS];
        let c = Columns::resolve();
        r[c.t] = t;
        r[c.x] = x;
        r[c.y] = y;
        r[c.z] = z;
        r[c.f] = f;
        r[c.f_d] = f_d;
        r
    }

    /// The paper: set-point (0, 1, 1), force mode from 10 s.
    fn paper() -> Model {
        let sc = Scenario::paper();
        Model::new(sc.reference.clone(), sc.intervals() + 1, sc.simulation.h)
    }

    #[test]
    fn errors_are_3d_in_position_mode_and_yz_plus_force_in_force_mode() {
        let mut m = paper();
        // At 1 s: off by (0.3, 0.4, 0) from (0, 1, 1): 3-D error 0.5 m, no force error.
        assert!(m.push(1000, &row(1.0, 0.3, 1.4, 1.0, 0.0, 0.0)));
        let n = m.now.unwrap();
        assert!((n.pos_err - 0.5).abs() < 1e-12, "{n:?}");
        assert_eq!(n.force_err, None);
        assert_eq!(m.stage(), "position");
        // At 12 s (force mode): x is not a position error any more; y–z off by (0.03, 0.04).
        assert!(m.push(12000, &row(12.0, 9.0, 1.03, 1.04, 0.9, 1.0)));
        let n = m.now.unwrap();
        assert!((n.pos_err - 0.05).abs() < 1e-12, "{n:?}");
        assert!((n.force_err.unwrap() - 0.1).abs() < 1e-12);
        assert_eq!(m.stage(), "force");
    }

    #[test]
    fn worst_values_are_kept_with_their_time_and_gaps_count_as_missed() {
        let mut m = paper();
        let ys = [1.1, 1.5, 1.2, 0.9, 1.0];
        for (k, y) in ys.iter().enumerate() {
            m.push(k as u64, &row(k as f64 * 1e-3, 0.0, *y, 1.0, 0.0, 0.0));
        }
        let w = m.worst_pos.unwrap();
        assert!((w.value - 0.5).abs() < 1e-12 && w.t == 1e-3, "{w:?}");
        assert_eq!((m.rows_seen, m.rows_missed), (5, 0));
        // A replayed older row is ignored; a jump from 4 to 10 misses 5..=9.
        assert!(!m.push(2, &row(2e-3, 0.0, 9.0, 1.0, 0.0, 0.0)));
        assert!(m.push(10, &row(10e-3, 0.0, 1.0, 1.0, 0.0, 0.0)));
        assert_eq!((m.rows_seen, m.rows_missed), (6, 5));
        assert_eq!(
            m.worst_pos.unwrap().value,
            w.value,
            "the ignored row did not count"
        );
        // A non-finite error is the worst one.
        m.push(11, &row(11e-3, 0.0, f64::NAN, 1.0, 0.0, 0.0));
        assert!(m.worst_pos.unwrap().value.is_nan());
        m.push(12, &row(12e-3, 0.0, 100.0, 1.0, 0.0, 0.0));
        assert!(m.worst_pos.unwrap().value.is_nan(), "NaN stays the worst");
    }

    #[test]
    fn the_force_worst_only_counts_force_mode_and_completion_follows_the_last_row() {
        let sc = Scenario::parse(
            amsim_controller::scenario::PAPER_TOML,
            "paper",
            &[
                "simulation.duration=0.01".into(),
                "reference.force_start=0.005".into(),
            ],
        )
        .unwrap();
        let mut m = Model::new(sc.reference.clone(), sc.intervals() + 1, sc.simulation.h);
        assert_eq!(m.planned, 11);
        for k in 0..=10u64 {
            let t = k as f64 * 1e-3;
            // Before 5 ms a large "force error" that must not count: not in force mode.
            let f = if k < 5 { 100.0 } else { 0.1 * k as f64 };
            m.push(k, &row(t, 0.0, 1.0, 1.0, f, 0.0));
        }
        let w = m.worst_force.unwrap();
        assert!(
            (w.value - 1.0).abs() < 1e-12 && (w.t - 0.01).abs() < 1e-12,
            "{w:?}"
        );
        assert!(m.complete());
        assert_eq!(m.fraction(), 1.0);
    }

    #[test]
    fn traces_keep_the_last_seconds_at_the_chart_rate() {
        let mut m = paper();
        // 30 s at 1 kHz: the charts keep 10 s at 50 points/s (every 20th row).
        for k in 0..30_000u64 {
            let t = k as f64 * 1e-3;
            m.push(k, &row(t, 0.0, 1.0 + t, 1.0, 0.0, 0.0));
        }
        let n = m.trace_y.len();
        assert!((500..=502).contains(&n), "{n}");
        let (t0, _, _) = *m.trace_y.front().unwrap();
        let (t1, y1, yd) = *m.trace_y.back().unwrap();
        assert!(t1 - t0 <= TRACE_SECONDS && t1 - t0 > TRACE_SECONDS - 0.05);
        assert!((y1 - (1.0 + t1)).abs() < 1e-12 && yd == 1.0);
        let [lo, hi] = value_bounds(&m.trace_y);
        assert!(lo < 1.0 && hi > 1.0 + t1, "{lo} {hi}");
        assert_eq!(value_bounds(&Trace::new()), [-1.0, 1.0]);
    }

    #[test]
    fn latency_percentiles_come_from_the_progress_board_in_microseconds() {
        let mut p = amsim_ipc::payload::ProgressMsg::default();
        assert_eq!(latency_us(&p), None);
        p.latency_count = 10;
        p.latency_p50_ns = 41_500;
        p.latency_p99_ns = 90_000;
        p.latency_p999_ns = 120_000;
        p.latency_max_ns = 1_000_000;
        assert_eq!(latency_us(&p), Some([41.5, 90.0, 120.0, 1000.0]));
    }
}
