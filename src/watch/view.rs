//! What `amsim watch` shows: the text lines of a watched run (shared by the terminal view and
//! the plain output for pipes) and the ratatui terminal view — the lines, a progress gauge,
//! and charts of y, z and F against their set-points over the last seconds.

use super::model::{self, Model, Trace};
use amsim_ipc::payload::{Phase, ProgressMsg, StatusMsg};
use amsim_ipc::Role;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::Line;
use ratatui::widgets::{Axis, Block, Chart, Dataset, Gauge, GraphType, Paragraph};
use ratatui::Frame;

/// Everything one screen shows.
pub struct Status<'a> {
    /// The domain name.
    pub domain: &'a str,
    /// `lockstep` or `realtime`.
    pub mode: &'a str,
    /// The accumulated telemetry.
    pub model: &'a Model,
    /// The orchestrator's phase (control blackboard).
    pub run_phase: Phase,
    /// The nodes' statuses, in [`Role::ALL`] order.
    pub nodes: [StatusMsg; 3],
    /// The plant's progress board.
    pub progress: ProgressMsg,
    /// Why the watch ended, once it has.
    pub ended: Option<&'a str>,
    /// Colour (off with `NO_COLOR`).
    pub colour: bool,
}

/// A phase's name for people.
pub fn phase_name(p: Phase) -> &'static str {
    match p {
        Phase::Starting => "starting",
        Phase::Ready => "ready",
        Phase::Running => "running",
        Phase::Stopping => "stopping",
        Phase::Done => "done",
        Phase::Failed => "failed",
    }
}

/// A value with 4 decimals, or 3 significant digits below 0.01 (errors shrink to µm).
fn num(v: f64, unit: &str) -> String {
    if !v.is_finite() {
        format!("{v} {unit}")
    } else if v == 0.0 || v.abs() >= 0.01 {
        format!("{v:.4} {unit}")
    } else {
        format!("{v:.2e} {unit}")
    }
}

fn worst(w: Option<model::Worst>, unit: &str) -> String {
    w.map_or("-".into(), |w| {
        format!("{} at t = {:.3} s", num(w.value, unit), w.t)
    })
}

/// The text of the screen, one string per line (the terminal view adds a gauge and charts).
pub fn lines(s: &Status) -> Vec<String> {
    let m = s.model;
    let now = m.now;
    let mut out = vec![format!(
        "run {} (domain {}, {}): t = {} s, sample {} / {} ({:.1} %), stage {}",
        phase_name(s.run_phase),
        s.domain,
        s.mode,
        now.map_or("-".into(), |n| format!("{:.3}", n.t)),
        m.next_k(),
        m.planned,
        100.0 * m.fraction(),
        m.stage()
    )];
    out.push(format!(
        "position error: now {}, worst {}",
        now.map_or("-".into(), |n| num(n.pos_err, "m")),
        worst(m.worst_pos, "m")
    ));
    out.push(format!(
        "force error |F - F_d|: now {}, worst {}",
        now.and_then(|n| n.force_err)
            .map_or("- (position mode)".into(), |e| num(e, "N")),
        worst(m.worst_force, "N")
    ));
    let p = &s.progress;
    let board = p.layout != 0;
    out.push(if board {
        format!(
            "deadline misses: {} ({} late commands); rows this watch missed: {}",
            p.deadline_misses, p.late_commands, m.rows_missed
        )
    } else {
        format!(
            "deadline misses: - (the plant publishes no progress); rows this watch missed: {}",
            m.rows_missed
        )
    });
    out.push(match model::latency_us(p) {
        Some([p50, p99, p999, max]) => format!(
            "sensor-to-actuator latency: p50 {p50:.1} µs, p99 {p99:.1} µs, p99.9 {p999:.1} µs, \
             max {max:.1} µs ({} samples)",
            p.latency_count
        ),
        None => "sensor-to-actuator latency: -".into(),
    });
    for r in Role::ALL {
        let n = &s.nodes[r.index()];
        out.push(if n.pid == 0 {
            format!("node {r}: -")
        } else {
            let cpu = if n.cpu >= 0 {
                format!(", cpu {}", n.cpu)
            } else {
                String::new()
            };
            let stalls = if n.stalls > 0 {
                format!(
                    ", {} stalls (longest {:.1} ms)",
                    n.stalls,
                    n.stall_longest_ns as f64 * 1e-6
                )
            } else {
                String::new()
            };
            format!(
                "node {r}: {}, {} samples done, pid {}{cpu}{stalls}",
                phase_name(Phase::from_u32(n.phase)),
                n.done,
                n.pid
            )
        });
    }
    if let Some(why) = s.ended {
        out.push(format!("run ended: {why}"));
    }
    out
}

/// Draw the terminal view.
pub fn draw(f: &mut Frame, s: &Status) {
    let text = lines(s);
    let rows = text.len() as u16;
    let [head, gauge, charts, help] = Layout::vertical([
        Constraint::Length(rows + 2),
        Constraint::Length(1),
        Constraint::Min(6),
        Constraint::Length(1),
    ])
    .areas(f.area());
    let style = |c: Color| {
        if s.colour {
            Style::default().fg(c)
        } else {
            Style::default()
        }
    };
    let title = format!(" amsim watch: domain {} ", s.domain);
    f.render_widget(
        Paragraph::new(text.into_iter().map(Line::from).collect::<Vec<_>>())
            .block(Block::bordered().title(title)),
        head,
    );
    let m = s.model;
    f.render_widget(
        Gauge::default()
            .ratio(m.fraction())
            .gauge_style(style(Color::Cyan))
            .label(format!("{} / {} samples", m.next_k(), m.planned)),
        gauge,
    );
    let [cy, cz, cf] = Layout::horizontal([Constraint::Ratio(1, 3); 3]).areas(charts);
    chart(
        f,
        cy,
        "y (m) vs y_d",
        &m.trace_y,
        style(Color::Yellow),
        style(Color::Green),
    );
    chart(
        f,
        cz,
        "z (m) vs z_d",
        &m.trace_z,
        style(Color::Yellow),
        style(Color::Green),
    );
    chart(
        f,
        cf,
        "F (N) vs F_d",
        &m.trace_f,
        style(Color::Yellow),
        style(Color::Green),
    );
    f.render_widget(
        Paragraph::new(if s.ended.is_some() {
            "the run ended"
        } else {
            "q or Ctrl-C: quit (the run goes on)"
        }),
        help,
    );
}

fn chart(f: &mut Frame, area: Rect, title: &str, trace: &Trace, value: Style, set: Style) {
    let values: Vec<(f64, f64)> = trace.iter().map(|&(t, v, _)| (t, v)).collect();
    let sets: Vec<(f64, f64)> = trace.iter().map(|&(t, _, r)| (t, r)).collect();
    let t0 = trace.front().map_or(0.0, |p| p.0);
    let t1 = trace.back().map_or(1.0, |p| p.0).max(t0 + 1e-3);
    let [lo, hi] = model::value_bounds(trace);
    let data = vec![
        Dataset::default()
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(set)
            .data(&sets),
        Dataset::default()
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(value)
            .data(&values),
    ];
    let chart = Chart::new(data)
        .block(Block::bordered().title(title.to_string()))
        .x_axis(
            Axis::default()
                .bounds([t0, t1])
                .labels([format!("{t0:.1}"), format!("{t1:.1} s")]),
        )
        .y_axis(
            Axis::default()
                .bounds([lo, hi])
                .labels([label(lo, hi - lo), label(hi, hi - lo)]),
        );
    f.render_widget(chart, area);
}

/// An axis label with enough decimals to tell the ends of a range `span` wide apart.
fn label(v: f64, span: f64) -> String {
    let digits = if span > 0.0 && span.is_finite() {
        (2.0 - amsim_plant::maths::log10(span).floor()).clamp(0.0, 6.0) as usize
    } else {
        2
    };
    format!("{v:.digits$}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use amsim_controller::sample::{column_index, NUM_COLUMNS};
    use amsim_controller::Scenario;

    #[test]
    fn axis_labels_tell_the_ends_of_narrow_and_wide_ranges_apart() {
        assert_eq!(
            (label(0.995, 0.01), label(1.005, 0.01)),
            ("0.9950".into(), "1.0050".into())
        );
        assert_eq!(label(-31.61, 34.5), "-31.6");
        assert_eq!(label(2.0, 0.0), "2.00");
    }

    #[test]
    fn the_text_names_the_counter_errors_misses_latency_and_nodes() {
        let sc = Scenario::paper();
        let mut m = Model::new(sc.reference.clone(), sc.intervals() + 1, sc.simulation.h);
        let mut row = [0.0; NUM_COLUMNS];
        row[column_index("t").unwrap()] = 0.5;
        row[column_index("y").unwrap()] = 1.25;
        row[column_index("z").unwrap()] = 1.0;
        m.push(500, &row);
        let mut nodes = [StatusMsg::default(); 3];
        nodes[0] = StatusMsg {
            layout: 1,
            phase: Phase::Running as u32,
            done: 501,
            pid: 42,
            cpu: 1,
            ..StatusMsg::default()
        };
        let progress = ProgressMsg {
            layout: 1,
            done: 501,
            deadline_misses: 3,
            late_commands: 1,
            latency_count: 498,
            latency_p50_ns: 40_000,
            latency_p99_ns: 95_000,
            latency_p999_ns: 99_000,
            latency_max_ns: 120_000,
            ..ProgressMsg::default()
        };
        let s = Status {
            domain: "demo",
            mode: "realtime",
            model: &m,
            run_phase: Phase::Running,
            nodes,
            progress,
            ended: Some("all 50001 samples"),
            colour: false,
        };
        let text = lines(&s).join("\n");
        for want in [
            "run running (domain demo, realtime): t = 0.500 s, sample 501 / 50001",
            "stage position",
            "position error: now 0.2500 m, worst 0.2500 m at t = 0.500 s",
            "force error |F - F_d|: now - (position mode), worst -",
            "deadline misses: 3 (1 late commands)",
            "p50 40.0 µs, p99 95.0 µs, p99.9 99.0 µs, max 120.0 µs",
            "node plant: running, 501 samples done, pid 42, cpu 1\nnode observer: -\nnode controller: -",
            "run ended: all 50001 samples",
        ] {
            assert!(text.contains(want), "missing {want:?} in\n{text}");
        }
    }
}
