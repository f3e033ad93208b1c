//! PNG plots of one or more closed-loop runs, after the paper's Figures 6–9.
//!
//! [`write_all`] writes, into one directory:
//!
//! | file                 | content (paper figure)                                                 |
//! |----------------------|------------------------------------------------------------------------|
//! | `positions.png`      | x in position mode, x's drift in force mode (own panel), y, z against  |
//! |                      | t with the references (Fig. 6a–c)                                      |
//! | `positions_zoom.png` | the same, ±0.2 m around the reference (x only while in position mode)  |
//! | `yz_plane.png`       | the y–z trajectory, full and zoomed ±0.1 m around (y_d, z_d) (Fig. 6d) |
//! | `attitudes.png`      | φ, θ, ψ with the desired φ_d, θ_d dashed (Fig. 7)                      |
//! | `force.png`          | F against F_d over the run and in force mode alone, thrust U1 (Fig. 8) |
//! | `force_zoom.png`     | F against F_d and the error F − F_d, force mode only                   |
//! | `disturbance.png`    | D_z/m against its ESO estimate, L_φ against its estimate (Fig. 9)      |
//! | `contact_force.png`  | with a contact surface only: per controller the sensor's F_meas, the   |
//! |                      | estimate F = m g tan θ and F_d; F − F_contact; and the true force at   |
//! |                      | full scale with its impact peaks (Fig. 14)                             |
//!
//! Axes fitted to the data are robust: when a few samples (GFTSM's 800 N approach spike)
//! would stretch an axis more than four times beyond the central 99 % of the points, the axis
//! covers those (and the reference lines), and every value beyond an axis — fitted or fixed —
//! is marked at the border by a triangle in its line's colour with the value written beside it,
//! with a legend entry saying so. Reference lines are drawn under the runs.
//!
//! Each run is drawn in a fixed colour per control law, taken from a palette by the law's position
//! in `ControllerKind::ALL` (CNGFTSM red, GFTSM blue, CNSM green, CPID orange, IBC purple; other
//! labels take further colours), the first run on top.
//! Time series are decimated per bucket of rows keeping the first, last, minimum and maximum
//! sample (so peaks and chattering envelopes survive), which keeps a full set of plots for five
//! 50 s runs fast; `amsim simulate` hands the rows of [`crate::plot_decimate::Decimator`]
//! (decimated while the run is produced) instead of the whole run. Non-finite values are skipped (the line is broken there); runs may have
//! different lengths (a diverged run stops early) and a single run is fine.
//!
//! Text uses the embedded DejaVu Sans font (no system fonts are needed), registered once as
//! plotters' `"sans-serif"` family.

use amsim_controller::{ControllerKind, Sample};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};

/// One run to plot: a legend label and its logged rows.
#[derive(Debug, Clone, Copy)]
pub struct Run<'a> {
    /// Legend label, e.g. `"CNGFTSM"` (see [`amsim_controller::ControllerKind::label`]).
    pub label: &'a str,
    /// The logged samples, in time order.
    pub rows: &'a [Sample],
}

/// A plot that could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The output directory could not be created.
    #[error("cannot create the plot directory {}: {source}", path.display())]
    CreateDir {
        /// The directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The embedded font could not be registered with plotters.
    #[error("cannot draw {}: the embedded DejaVu Sans font could not be loaded", path.display())]
    Font {
        /// The file that was to be drawn.
        path: PathBuf,
    },
    /// Drawing or encoding the image failed.
    #[error("cannot draw {}: {message}", path.display())]
    Draw {
        /// The file that failed.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

/// Width of every image, px.
pub const WIDTH: u32 = 1600;
/// Height of every image, px.
pub const HEIGHT: u32 = 1000;

/// Write all plots of `runs` into `dir` (created if missing); return the written files.
///
/// `reference` is the position set-point `[x_d, y_d, z_d]` in m. x_d is drawn only while the
/// run is in position mode, i.e. until the last sample before the desired force F_d first
/// becomes non-zero (the whole run if it never does).
pub fn write_all(
    dir: &Path,
    runs: &[Run<'_>],
    reference: [f64; 3],
) -> Result<Vec<PathBuf>, PlotError> {
    std::fs::create_dir_all(dir).map_err(|source| PlotError::CreateDir {
        path: dir.to_path_buf(),
        source,
    })?;
    write_each(dir, runs, reference)
        .into_iter()
        .map(|(_, r)| r)
        .collect()
}

/// Write every plot of `runs` into the existing `dir`, in parallel (one thread per core, each
/// drawing figure after figure into one bitmap); each file with its outcome (a failed one
/// leaves nothing under its name).
///
/// One bitmap per thread instead of one per figure: each is 4.8 MB of fresh pages, and the
/// page faults of eight of them were ≈ 19 % of the CPU of `amsim simulate --no-csv`
/// (docs/performance.md).
pub fn write_each(
    dir: &Path,
    runs: &[Run<'_>],
    reference: [f64; 3],
) -> Vec<(PathBuf, Result<PathBuf, PlotError>)> {
    let threads = std::thread::available_parallelism()
        .map_or(1, usize::from)
        .min(FIGURES.len())
        .max(1);
    let next = AtomicUsize::new(0);
    type Done = Option<(PathBuf, Result<PathBuf, PlotError>)>;
    let done: Vec<Mutex<Done>> = FIGURES.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                let mut rgb = Vec::new();
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(build) = FIGURES.get(i) else {
                        break;
                    };
                    // Each figure is described and drawn on the thread that draws it; one
                    // whose description or drawing panics fails alone.
                    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                        build(runs, reference).map(|fig| {
                            let path = dir.join(fig.file);
                            (path, render(dir, &fig, &mut rgb))
                        })
                    }))
                    .unwrap_or_else(|_| {
                        rgb = Vec::new();
                        Some((
                            dir.to_path_buf(),
                            Err(PlotError::Draw {
                                path: dir.to_path_buf(),
                                message: format!(
                                    "figure {} of {}: drawing panicked",
                                    i + 1,
                                    FIGURES.len()
                                ),
                            }),
                        ))
                    });
                    *done[i].lock().unwrap_or_else(|p| p.into_inner()) = r;
                }
            });
        }
    });
    done.into_iter()
        .filter_map(|r| r.into_inner().unwrap_or_else(|p| p.into_inner()))
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Figure descriptions

/// Describes one figure of the runs (with the reference set-point), or none if it does not
/// apply (the contact-force figure without a wall).
type Describe = fn(&[Run<'_>], [f64; 3]) -> Option<Figure>;

/// Every figure [`write_all`] writes, in order.
const FIGURES: [Describe; 8] = [
    |r, p| Some(positions(r, p)),
    |r, p| Some(positions_zoom(r, p)),
    |r, p| Some(yz_plane(r, p)),
    |r, _| Some(attitudes(r)),
    |r, _| Some(force(r)),
    |r, _| Some(force_zoom(r)),
    |r, _| Some(disturbance(r)),
    |r, _| contact_force(r),
];

/// Every figure [`write_all`] writes, described.
#[cfg(test)]
fn figures(runs: &[Run<'_>], reference: [f64; 3]) -> Vec<Figure> {
    FIGURES.iter().filter_map(|f| f(runs, reference)).collect()
}

/// A polyline in data coordinates.
type Pts = Vec<(f64, f64)>;
/// A logged quantity.
type Field = fn(&Sample) -> f64;

/// How a line is stroked.
#[derive(Debug, Clone, Copy)]
struct Style {
    color: RGBColor,
    width: u32,
    dashed: bool,
}

/// What a legend entry shows.
#[derive(Debug, Clone, Copy)]
enum Glyph {
    Line(Style),
    Cross(RGBColor),
    /// A value beyond the axis, marked at the border (triangle, value written beside it).
    Clipped,
}

/// A line made of disjoint segments (broken at non-finite values).
struct Line {
    segments: Vec<Pts>,
    style: Style,
}

/// One chart of a figure.
struct Panel {
    caption: String,
    x_desc: &'static str,
    y_desc: &'static str,
    /// Drawn in order (later on top).
    lines: Vec<Line>,
    /// Reference points, drawn as crosses on top.
    markers: Vec<((f64, f64), RGBColor)>,
    /// Fixed ranges; `None` fits the data.
    x_range: Option<(f64, f64)>,
    y_range: Option<(f64, f64)>,
}

/// One PNG.
struct Figure {
    file: &'static str,
    title: String,
    /// (rows, columns) of panels.
    grid: (usize, usize),
    panels: Vec<Panel>,
    legend: Vec<(String, Glyph)>,
}

const REF_STYLE: Style = Style {
    color: BLACK,
    width: 2,
    dashed: true,
};

/// Run colours: one per control law in [`ControllerKind::ALL`] order (CNGFTSM red, GFTSM blue,
/// CNSM green, CPID orange, IBC purple), then further colours for other runs.
const PALETTE: [RGBColor; 10] = [
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
];

/// The colour of the run labelled `label`, the `index`-th run drawn: its law's palette entry,
/// or (not a law's label) the `index`-th of the colours after the laws' (cyclically).
pub(crate) fn color_for(label: &str, index: usize) -> RGBColor {
    let laws = ControllerKind::ALL.len();
    let others = PALETTE.len().saturating_sub(laws).max(1);
    let slot = ControllerKind::ALL
        .iter()
        .position(|k| k.label().eq_ignore_ascii_case(label))
        .unwrap_or(laws + index % others);
    PALETTE[slot % PALETTE.len()]
}

fn run_style(runs: &[Run<'_>], i: usize) -> Style {
    Style {
        color: color_for(runs[i].label, i),
        width: 2,
        dashed: false,
    }
}

/// Legend entries naming each run.
fn run_legend(runs: &[Run<'_>]) -> Vec<(String, Glyph)> {
    (0..runs.len())
        .map(|i| (runs[i].label.to_string(), Glyph::Line(run_style(runs, i))))
        .collect()
}

/// One line per run of `f` against t, the first run drawn last (on top).
fn run_lines(runs: &[Run<'_>], f: Field) -> Vec<Line> {
    (0..runs.len())
        .rev()
        .map(|i| Line {
            segments: time_series(runs[i].rows, f),
            style: run_style(runs, i),
        })
        .collect()
}

/// The run with the most rows (for quantities common to all runs, e.g. F_d).
fn longest<'a>(runs: &[Run<'a>]) -> Option<&'a [Sample]> {
    runs.iter().map(|r| r.rows).max_by_key(|rows| rows.len())
}

/// Finite time span of all runs.
fn time_span(runs: &[Run<'_>]) -> Option<(f64, f64)> {
    let mut span: Option<(f64, f64)> = None;
    for s in runs.iter().flat_map(|r| r.rows.iter()) {
        if s.t.is_finite() {
            span = Some(match span {
                None => (s.t, s.t),
                Some((a, b)) => (a.min(s.t), b.max(s.t)),
            });
        }
    }
    span
}

/// End of position mode: the last sample before F_d first becomes non-zero.
fn position_mode_end(rows: &[Sample]) -> Option<f64> {
    let i = rows
        .iter()
        .position(|s| s.F_d.is_finite() && s.F_d != 0.0)?;
    Some(rows[i.saturating_sub(1)].t)
}

/// A horizontal reference line.
fn hline(value: f64, from: f64, to: f64) -> Line {
    Line {
        segments: if value.is_finite() && from.is_finite() && to.is_finite() {
            vec![vec![(from, value), (to, value)]]
        } else {
            Vec::new()
        },
        style: REF_STYLE,
    }
}

fn panel(caption: &str, y_desc: &'static str, lines: Vec<Line>) -> Panel {
    Panel {
        caption: caption.to_string(),
        x_desc: "t [s]",
        y_desc,
        lines,
        markers: Vec::new(),
        x_range: None,
        y_range: None,
    }
}

fn positions(runs: &[Run<'_>], [x_d, y_d, z_d]: [f64; 3]) -> Figure {
    let (t0, t1) = time_span(runs).unwrap_or((0.0, 1.0));
    let x_end = longest(runs).and_then(position_mode_end).unwrap_or(t1);
    let mut panels = Vec::new();
    // The reference first, so that a run on it (CNGFTSM) is drawn over it, not hidden.
    let with_ref = |r: f64, from: f64, to: f64, f: Field| {
        let mut lines = vec![hline(r, from, to)];
        lines.extend(run_lines(runs, f));
        lines
    };
    let force_mode = x_end < t1;
    let mut a = panel(
        if force_mode {
            "(a) x in position mode, against x_d (dashed)"
        } else {
            "(a) x against x_d (dashed)"
        },
        "x [m]",
        with_ref(x_d, t0, x_end, |s| s.x),
    );
    a.x_range = Some((t0, x_end.max(t0 + 1e-9)));
    panels.push(a);
    if force_mode {
        // In force mode x is not regulated: the wind pushes the arm along the wall.
        let mut p = panel(
            "(b) x drift in force mode (not regulated: the tool slides along the wall)",
            "x [m]",
            run_lines(runs, |s| s.x),
        );
        p.x_range = Some((x_end, t1));
        panels.push(p);
    }
    let letters = if force_mode { ["c", "d"] } else { ["b", "c"] };
    for (letter, (name, y_desc, f, r)) in letters.iter().zip([
        ("y", "y [m]", (|s: &Sample| s.y) as Field, y_d),
        ("z", "z [m]", |s: &Sample| s.z, z_d),
    ]) {
        let mut p = panel(
            &format!("({letter}) {name}"),
            y_desc,
            with_ref(r, t0, t1, f),
        );
        p.x_range = Some((t0, t1));
        panels.push(p);
    }
    let mut legend = run_legend(runs);
    legend.push(("reference".into(), Glyph::Line(REF_STYLE)));
    Figure {
        file: "positions.png",
        title: "Position tracking (cf. paper Fig. 6a–c)".into(),
        grid: (panels.len(), 1),
        panels,
        legend,
    }
}

/// Half-width of the zoomed position windows, m.
const ZOOM: f64 = 0.2;

fn positions_zoom(runs: &[Run<'_>], [x_d, y_d, z_d]: [f64; 3]) -> Figure {
    let (t0, t1) = time_span(runs).unwrap_or((0.0, 1.0));
    let x_end = longest(runs).and_then(position_mode_end).unwrap_or(t1);
    let mut panels = Vec::new();
    if x_end > t0 {
        let mut lines = run_lines(runs, |s| s.x);
        lines.push(hline(x_d, t0, x_end));
        let mut p = panel("(a) x, position mode only", "x [m]", lines);
        p.x_range = Some((t0, x_end));
        p.y_range = zoom_range(x_d);
        panels.push(p);
    }
    let letters = if panels.is_empty() {
        ["a", "b"]
    } else {
        ["b", "c"]
    };
    for (letter, (name, y_desc, f, r)) in letters.iter().zip([
        ("y", "y [m]", (|s: &Sample| s.y) as Field, y_d),
        ("z", "z [m]", |s: &Sample| s.z, z_d),
    ]) {
        let mut lines = run_lines(runs, f);
        lines.push(hline(r, t0, t1));
        let mut p = panel(&format!("({letter}) {name}"), y_desc, lines);
        p.x_range = Some((t0, t1));
        p.y_range = zoom_range(r);
        panels.push(p);
    }
    let mut legend = run_legend(runs);
    legend.push(("reference".into(), Glyph::Line(REF_STYLE)));
    Figure {
        file: "positions_zoom.png",
        title: format!("Position tracking, zoomed to ±{ZOOM} m around the reference"),
        grid: (panels.len(), 1),
        panels,
        legend,
    }
}

fn zoom_range(center: f64) -> Option<(f64, f64)> {
    center.is_finite().then_some((center - ZOOM, center + ZOOM))
}

/// Half-width of the zoomed y–z window, m.
const YZ_ZOOM: f64 = 0.1;

fn yz_plane(runs: &[Run<'_>], [_, y_d, z_d]: [f64; 3]) -> Figure {
    let lines = || -> Vec<Line> {
        (0..runs.len())
            .rev()
            .map(|i| Line {
                segments: parametric(runs[i].rows, |s| s.y, |s| s.z),
                style: run_style(runs, i),
            })
            .collect()
    };
    let markers = if y_d.is_finite() && z_d.is_finite() {
        vec![((y_d, z_d), BLACK)]
    } else {
        Vec::new()
    };
    let full = Panel {
        caption: "(d) trajectory in the y–z plane".into(),
        x_desc: "y [m]",
        y_desc: "z [m]",
        lines: lines(),
        markers: markers.clone(),
        x_range: None,
        y_range: None,
    };
    let zoom = Panel {
        caption: format!("zoomed to ±{YZ_ZOOM} m around (y_d, z_d)"),
        x_desc: "y [m]",
        y_desc: "z [m]",
        lines: lines(),
        markers,
        x_range: y_d.is_finite().then_some((y_d - YZ_ZOOM, y_d + YZ_ZOOM)),
        y_range: z_d.is_finite().then_some((z_d - YZ_ZOOM, z_d + YZ_ZOOM)),
    };
    let mut legend = run_legend(runs);
    legend.push(("reference (y_d, z_d)".into(), Glyph::Cross(BLACK)));
    Figure {
        file: "yz_plane.png",
        title: "Trajectory in the y–z plane (cf. paper Fig. 6d)".into(),
        grid: (1, 2),
        panels: vec![full, zoom],
        legend,
    }
}

fn attitudes(runs: &[Run<'_>]) -> Figure {
    let span = time_span(runs);
    let mut panels = Vec::new();
    for (caption, y_desc, f, desired) in [
        (
            "(a) roll φ and desired φ_d (dashed)",
            "φ [rad]",
            (|s: &Sample| s.phi) as Field,
            Some((|s: &Sample| s.phi_d) as Field),
        ),
        (
            "(b) pitch θ and desired θ_d (dashed)",
            "θ [rad]",
            |s: &Sample| s.theta,
            Some(|s: &Sample| s.theta_d),
        ),
        ("(c) yaw ψ (desired 0)", "ψ [rad]", |s: &Sample| s.psi, None),
    ] {
        let mut lines = Vec::new();
        for i in (0..runs.len()).rev() {
            let style = run_style(runs, i);
            lines.push(Line {
                segments: time_series(runs[i].rows, f),
                style,
            });
            if let Some(d) = desired {
                lines.push(Line {
                    segments: time_series(runs[i].rows, d),
                    style: Style {
                        width: 1,
                        dashed: true,
                        ..style
                    },
                });
            }
        }
        let mut p = panel(caption, y_desc, lines);
        p.x_range = span;
        panels.push(p);
    }
    let mut legend = run_legend(runs);
    legend.push((
        "desired φ_d, θ_d\n(dashed, colour\nof the controller)".into(),
        Glyph::Line(Style {
            color: RGBColor(90, 90, 90),
            width: 1,
            dashed: true,
        }),
    ));
    Figure {
        file: "attitudes.png",
        title: "Attitude (cf. paper Fig. 7)".into(),
        grid: (3, 1),
        panels,
        legend,
    }
}

fn force(runs: &[Run<'_>]) -> Figure {
    let span = time_span(runs);
    let (t0, t1) = span.unwrap_or((0.0, 1.0));
    let fd_line = |from: f64| -> Vec<Line> {
        longest(runs)
            .map(|rows| {
                let start = rows.partition_point(|s| s.t < from);
                vec![Line {
                    segments: time_series(&rows[start..], |s| s.F_d),
                    style: REF_STYLE,
                }]
            })
            .unwrap_or_default()
    };
    let mut lines = fd_line(t0);
    lines.extend(run_lines(runs, |s| s.F));
    let mut a = panel("(a) contact force F = m g tan θ, whole run", "F [N]", lines);
    a.x_range = span;
    let mut panels = vec![a];
    let start = longest(runs)
        .and_then(position_mode_end)
        .filter(|&t| t < t1);
    if let Some(start) = start {
        // Force mode alone: the regulation to F_d at its own scale.
        let mut lines = fd_line(start);
        lines.extend(run_lines(runs, |s| s.F));
        let mut b = panel("(b) F in force mode, against F_d (dashed)", "F [N]", lines);
        b.x_range = Some((start, t1));
        panels.push(b);
    }
    let letter = if start.is_some() { "c" } else { "b" };
    let mut c = panel(
        &format!("({letter}) total thrust U1"),
        "U1 [N]",
        run_lines(runs, |s| s.U1),
    );
    c.x_range = span;
    panels.push(c);
    let mut legend = run_legend(runs);
    legend.push(("desired F_d".into(), Glyph::Line(REF_STYLE)));
    Figure {
        file: "force.png",
        title: "Contact force and thrust (cf. paper Fig. 8)".into(),
        grid: (panels.len(), 1),
        panels,
        legend,
    }
}

/// Least half-width of the window of the force error, N.
const FORCE_ERROR_ZOOM: f64 = 0.5;
const BAND_STYLE: Style = Style {
    color: RGBColor(120, 120, 120),
    width: 1,
    dashed: true,
};

fn force_zoom(runs: &[Run<'_>]) -> Figure {
    let (t0, t1) = time_span(runs).unwrap_or((0.0, 1.0));
    let start = longest(runs)
        .and_then(position_mode_end)
        .filter(|&t| t < t1)
        .unwrap_or(t0);
    let mut lines = run_lines(runs, |s| s.F);
    let mut fd_range: Option<(f64, f64)> = None;
    if let Some(rows) = longest(runs) {
        for s in rows.iter().filter(|s| s.t >= start && s.F_d.is_finite()) {
            fd_range = Some(fd_range.map_or((s.F_d, s.F_d), |(a, b)| (a.min(s.F_d), b.max(s.F_d))));
        }
        lines.push(Line {
            segments: time_series(rows, |s| s.F_d),
            style: REF_STYLE,
        });
    }
    let mut a = panel(
        "(a) contact force F and desired F_d, force mode",
        "F [N]",
        lines,
    );
    a.x_range = Some((start, t1));
    a.y_range = fd_range.map(|(lo, hi)| (lo - 1.0, hi + 1.0));
    let mut error = run_lines(runs, |s| s.F - s.F_d);
    error.push(hline(0.0, start, t1));
    // The paper's criterion: |F − F_d| within 5 % of the desired force.
    let band = 0.05 * fd_range.map_or(0.0, |(lo, hi)| lo.abs().max(hi.abs()));
    let half = FORCE_ERROR_ZOOM.max(2.0 * band);
    if band > 0.0 {
        for v in [-band, band] {
            let mut l = hline(v, start, t1);
            l.style = BAND_STYLE;
            error.push(l);
        }
    }
    let mut b = panel(
        &format!("(b) force error F − F_d, zoomed to ±{half} N (grey: ±5 % of max F_d)"),
        "F − F_d [N]",
        error,
    );
    b.x_range = Some((start, t1));
    b.y_range = Some((-half, half));
    let mut legend = run_legend(runs);
    legend.push(("desired F_d".into(), Glyph::Line(REF_STYLE)));
    if band > 0.0 {
        legend.push(("±5 % of max F_d".into(), Glyph::Line(BAND_STYLE)));
    }
    Figure {
        file: "force_zoom.png",
        title: "Contact force in force mode, zoomed".into(),
        grid: (2, 1),
        panels: vec![a, b],
        legend,
    }
}

const ESTIMATE_STYLE: Style = Style {
    color: RGBColor(40, 40, 40),
    width: 2,
    dashed: false,
};

/// Figure 14 of the paper for every run against a real surface: the board sensor's F_meas,
/// the estimate m g tan θ and F_d, from 1 s before force mode to 1 s after it; and the
/// estimate's error against the true force. `None` if no run touched a surface.
fn contact_force(runs: &[Run<'_>]) -> Option<Figure> {
    let touched = |r: &Run<'_>| r.rows.iter().any(|s| s.F_contact > 0.0 || s.F_meas != 0.0);
    if !runs.iter().any(touched) {
        return None;
    }
    let rows = longest(runs)?;
    let (t0, t1) = time_span(runs)?;
    let start = position_mode_end(rows).map_or(t0, |t| (t - 1.0).max(t0));
    let end = rows
        .iter()
        .rev()
        .find(|s| s.F_d.is_finite() && s.F_d != 0.0)
        .map_or(t1, |s| (s.t + 1.0).min(t1));
    let fd_max = rows
        .iter()
        .filter(|s| s.F_d.is_finite())
        .fold(0.0f64, |m, s| m.max(s.F_d.abs()));
    let y_range = Some((-1.0, fd_max * 1.6 + 1.0));
    let mut panels: Vec<Panel> = (0..runs.len())
        .map(|i| {
            let run = &runs[i];
            let mut meas_style = run_style(runs, i);
            meas_style.width = 1;
            let lines = vec![
                Line {
                    segments: time_series(run.rows, |s| s.F_meas),
                    style: meas_style,
                },
                Line {
                    segments: time_series(run.rows, |s| s.F),
                    style: ESTIMATE_STYLE,
                },
                Line {
                    segments: time_series(run.rows, |s| s.F_d),
                    style: REF_STYLE,
                },
            ];
            let mut p = panel(
                &format!("{}: F_meas, F = m g tan θ, F_d", run.label),
                "F [N]",
                lines,
            );
            p.x_range = Some((start, end));
            p.y_range = y_range;
            p
        })
        .collect();
    let mut err = run_lines(runs, |s| s.F - s.F_contact);
    err.push(hline(0.0, start, end));
    let mut e = panel(
        "estimate error F − F_contact (m g tan θ against the true force)",
        "F − F_contact [N]",
        err,
    );
    e.x_range = Some((start, end));
    e.y_range = Some((-2.0, 2.0));
    panels.push(e);
    // The impact peaks the sensor panels clip, at full scale.
    let mut peaks = panel(
        "true contact force F_contact, full scale (impact peaks)",
        "F_contact [N]",
        run_lines(runs, |s| s.F_contact),
    );
    peaks.x_range = Some((start, end));
    peaks.y_range = Some(padded((
        0.0,
        runs.iter()
            .flat_map(|r| r.rows.iter())
            .filter(|s| s.t >= start && s.t <= end && s.F_contact.is_finite())
            .fold(fd_max, |m, s| m.max(s.F_contact)),
    )));
    panels.push(peaks);
    let rows_n = panels.len().div_ceil(2);
    let mut legend = run_legend(runs);
    legend.push(("F = m g tan θ".into(), Glyph::Line(ESTIMATE_STYLE)));
    legend.push(("desired F_d".into(), Glyph::Line(REF_STYLE)));
    Some(Figure {
        file: "contact_force.png",
        title:
            "Measured vs estimated contact force (cf. paper Fig. 14); thin coloured: sensor F_meas"
                .into(),
        grid: (rows_n, 2),
        panels,
        legend,
    })
}

fn disturbance(runs: &[Run<'_>]) -> Figure {
    let span = time_span(runs);
    let mut panels = Vec::new();
    for (caption, y_desc, truth, estimate) in [
        (
            "(a) disturbance D_z/m (true, dashed) and its ESO estimate",
            "D_z/m [m/s²]",
            (|s: &Sample| s.Dz_m) as Field,
            (|s: &Sample| s.Dhat_z_m) as Field,
        ),
        (
            "(b) lumped roll disturbance L_φ (true, dashed) and its ESO estimate",
            "L_φ [rad/s²]",
            |s: &Sample| s.L_phi,
            |s: &Sample| s.Lhat_phi,
        ),
    ] {
        let mut lines = run_lines(runs, estimate);
        // The true value depends on the run's state (gyroscopic terms), so draw each run's;
        // identical ones simply overlap.
        for r in runs.iter().rev() {
            lines.push(Line {
                segments: time_series(r.rows, truth),
                style: REF_STYLE,
            });
        }
        let mut p = panel(caption, y_desc, lines);
        p.x_range = span;
        panels.push(p);
    }
    let mut legend: Vec<(String, Glyph)> = run_legend(runs)
        .into_iter()
        .map(|(l, g)| (format!("{l} estimate"), g))
        .collect();
    legend.push(("true".into(), Glyph::Line(REF_STYLE)));
    Figure {
        file: "disturbance.png",
        title: "Extended-state-observer estimates (cf. paper Fig. 9)".into(),
        grid: (2, 1),
        panels,
        legend,
    }
}

// ---------------------------------------------------------------------------------------------
// Decimation and clipping

/// Time-series buckets per run (more than the plot's pixel columns, so nothing visible is lost).
const BUCKETS: usize = 2000;
/// Points kept of a parametric curve.
const PARAMETRIC_POINTS: usize = 5000;

/// `f` against t, split at non-finite values, decimated per bucket to its first, minimum,
/// maximum and last sample (in time order).
fn time_series(rows: &[Sample], f: Field) -> Vec<Pts> {
    let bucket = rows.len().div_ceil(BUCKETS).max(1);
    rows.split(|s| !(s.t.is_finite() && f(s).is_finite()))
        .filter(|seg| !seg.is_empty())
        .map(|seg| {
            let mut pts = Vec::with_capacity(4 * seg.len().div_ceil(bucket));
            for chunk in seg.chunks(bucket) {
                let (mut lo, mut hi) = (0, 0);
                for (i, s) in chunk.iter().enumerate() {
                    let v = f(s);
                    if v < f(&chunk[lo]) {
                        lo = i;
                    }
                    if v > f(&chunk[hi]) {
                        hi = i;
                    }
                }
                let mut idx = [0, lo, hi, chunk.len() - 1];
                idx.sort_unstable();
                for (k, &i) in idx.iter().enumerate() {
                    if k == 0 || i != idx[k - 1] {
                        pts.push((chunk[i].t, f(&chunk[i])));
                    }
                }
            }
            pts
        })
        .collect()
}

/// `fy` against `fx`, split at non-finite values, every k-th sample (plus each segment's last).
fn parametric(rows: &[Sample], fx: Field, fy: Field) -> Vec<Pts> {
    let step = rows.len().div_ceil(PARAMETRIC_POINTS).max(1);
    rows.split(|s| !(fx(s).is_finite() && fy(s).is_finite()))
        .filter(|seg| !seg.is_empty())
        .map(|seg| {
            let mut pts: Pts = seg.iter().step_by(step).map(|s| (fx(s), fy(s))).collect();
            if (seg.len() - 1) % step != 0 {
                let s = &seg[seg.len() - 1];
                pts.push((fx(s), fy(s)));
            }
            pts
        })
        .collect()
}

/// A point in data coordinates.
type Pt = (f64, f64);

/// Clip the segment p0–p1 to the box (Liang–Barsky); also say whether its end was cut off.
fn clip_segment(
    p0: Pt,
    p1: Pt,
    (xmin, xmax): (f64, f64),
    (ymin, ymax): (f64, f64),
) -> Option<(Pt, Pt, bool)> {
    let (dx, dy) = (p1.0 - p0.0, p1.1 - p0.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (p, q) in [
        (-dx, p0.0 - xmin),
        (dx, xmax - p0.0),
        (-dy, p0.1 - ymin),
        (dy, ymax - p0.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                if r > t1 {
                    return None;
                }
                t0 = t0.max(r);
            } else {
                if r < t0 {
                    return None;
                }
                t1 = t1.min(r);
            }
        }
    }
    let at = |t: f64| (p0.0 + t * dx, p0.1 + t * dy);
    let a = if t0 > 0.0 { at(t0) } else { p0 };
    let b = if t1 < 1.0 { at(t1) } else { p1 };
    Some((a, b, t1 < 1.0))
}

/// Append the parts of `pts` inside the box to `out` (plotters would otherwise squash points
/// outside the chart onto its border).
fn clip_polyline(pts: &[(f64, f64)], xr: (f64, f64), yr: (f64, f64), out: &mut Vec<Pts>) {
    let inside = |p: (f64, f64)| p.0 >= xr.0 && p.0 <= xr.1 && p.1 >= yr.0 && p.1 <= yr.1;
    if let [p] = pts {
        if inside(*p) {
            out.push(vec![*p]);
        }
        return;
    }
    let mut cur: Pts = Vec::new();
    for w in pts.windows(2) {
        match clip_segment(w[0], w[1], xr, yr) {
            Some((a, b, cut_end)) => {
                if cur.is_empty() {
                    cur.push(a);
                }
                cur.push(b);
                if cut_end {
                    out.push(std::mem::take(&mut cur));
                }
            }
            None => {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
            }
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
}

/// Range of one coordinate over the panel's lines and markers.
fn data_range(p: &Panel, coord: fn(&(f64, f64)) -> f64) -> Option<(f64, f64)> {
    let mut range: Option<(f64, f64)> = None;
    let points = p
        .lines
        .iter()
        .flat_map(|l| l.segments.iter().flatten())
        .chain(p.markers.iter().map(|(pt, _)| pt));
    for pt in points {
        let v = coord(pt);
        range = Some(match range {
            None => (v, v),
            Some((a, b)) => (a.min(v), b.max(v)),
        });
    }
    range
}

/// Add a margin of 5 % (and give a degenerate range a width).
fn padded((a, b): (f64, f64)) -> (f64, f64) {
    let w = b - a;
    if !(w.is_finite() && w > 1e-9 * a.abs().max(b.abs()).max(1.0)) {
        let h = (0.05 * a.abs()).max(1e-3);
        return (a - h, b + h);
    }
    (a - 0.05 * w, b + 0.05 * w)
}

/// Largest axis magnitude drawn. A diverging run reaches 1e300 before it becomes non-finite;
/// plotters' tick computation does not terminate on such ranges, so axes stop here (the lines
/// are clipped to the axes).
const AXIS_LIMIT: f64 = 1e12;

/// A usable axis range (finite, increasing, within ±[`AXIS_LIMIT`]).
fn sane(r: Option<(f64, f64)>) -> (f64, f64) {
    let limit = |(a, b): (f64, f64)| {
        (
            a.clamp(-AXIS_LIMIT, AXIS_LIMIT),
            b.clamp(-AXIS_LIMIT, AXIS_LIMIT),
        )
    };
    match r {
        Some((a, b)) if a.is_finite() && b.is_finite() && b > a => {
            let (a, b) = limit((a, b));
            if b > a {
                (a, b)
            } else {
                padded((a, b))
            }
        }
        Some((a, b)) if a.is_finite() && b.is_finite() => {
            limit(padded(limit((a.min(b), a.max(b)))))
        }
        _ => (0.0, 1.0),
    }
}

// ---------------------------------------------------------------------------------------------
// Rendering

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// Width of the legend column at the right of every figure, px.
const LEGEND_WIDTH: u32 = 230;
const FONT: &str = "sans-serif";

/// Register DejaVu Sans as plotters' sans-serif family (once per process).
pub(crate) fn ensure_font() -> bool {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    *REGISTERED.get_or_init(|| {
        let normal =
            plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
        let bold = plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold());
        normal.is_ok() && bold.is_ok()
    })
}

/// Draw `fig` into `rgb` (resized as needed) and write it into `dir`.
fn render(dir: &Path, fig: &Figure, rgb: &mut Vec<u8>) -> Result<PathBuf, PlotError> {
    let path = dir.join(fig.file);
    if !ensure_font() {
        return Err(PlotError::Font { path });
    }
    // Drawn under a temporary name and renamed when complete: a failure (a full disk) leaves
    // no partial PNG under the final name.
    if let Err(e) = crate::atomic::write_via(&path, |tmp| draw_figure(tmp, fig, rgb)) {
        return Err(PlotError::Draw {
            path,
            message: e.to_string(),
        });
    }
    Ok(path)
}

fn draw_figure(path: &Path, fig: &Figure, rgb: &mut Vec<u8>) -> DrawResult {
    // `draw_on` paints every pixel (its first step fills the area white): the previous
    // figure's pixels need no clearing.
    rgb.resize(WIDTH as usize * HEIGHT as usize * 3, 0);
    {
        let root = BitMapBackend::with_buffer(rgb, (WIDTH, HEIGHT)).into_drawing_area();
        draw_on(&root, fig)?;
        root.present()?;
    }
    crate::png_file::write(path, rgb, (WIDTH, HEIGHT))?;
    Ok(())
}

/// Draw `fig` onto a `WIDTH` × `HEIGHT` area.
fn draw_on(root: &Area<'_>, fig: &Figure) -> DrawResult {
    root.fill(&WHITE)?;
    let body = root
        .margin(12, 4, 4, 4)
        .titled(&fig.title, (FONT, 30).into_font().style(FontStyle::Bold))?;
    let (charts, legend) = body.split_horizontally(WIDTH - LEGEND_WIDTH);
    let mut any_clipped = false;
    for (p, area) in fig.panels.iter().zip(charts.split_evenly(fig.grid).iter()) {
        let xr = sane(p.x_range.or_else(|| data_range(p, |q| q.0).map(padded)));
        any_clipped |= !clipped_peaks(p, xr, y_range_of(p, xr)).is_empty();
        draw_panel(area, p)?;
    }
    let mut entries = fig.legend.clone();
    if any_clipped {
        entries.push((
            "beyond the axis:\nvalue at the border\n(line's colour)".into(),
            Glyph::Clipped,
        ));
    }
    draw_legend(&legend, &entries)?;
    Ok(())
}

fn shape(s: Style) -> ShapeStyle {
    ShapeStyle {
        color: s.color.to_rgba(),
        filled: false,
        stroke_width: s.width,
    }
}

/// The y range a panel is drawn with: its fixed one, or the data's — robust: when a few
/// samples (a spike, an approach transient) stretch the range more than [`SPIKE_STRETCH`]
/// times beyond where 99 % of the points lie, the axis covers those and the reference lines,
/// and the clipped extremes are marked ([`clipped_peaks`]).
fn y_range_of(p: &Panel, xr: (f64, f64)) -> (f64, f64) {
    if let Some(r) = p.y_range {
        return sane(Some(r));
    }
    let mut ys: Vec<f64> = p
        .lines
        .iter()
        .filter(|l| !is_reference(l))
        .flat_map(|l| l.segments.iter().flatten())
        .filter(|q| q.0 >= xr.0 && q.0 <= xr.1 && q.1.is_finite())
        .map(|q| q.1)
        .collect();
    let refs = p
        .lines
        .iter()
        .filter(|l| is_reference(l))
        .flat_map(|l| l.segments.iter().flatten())
        .map(|q| q.1)
        .chain(p.markers.iter().map(|(q, _)| q.1))
        .filter(|v| v.is_finite());
    if ys.len() < 20 {
        ys.extend(refs);
        return sane(
            ys.iter()
                .fold(None, |r: Option<(f64, f64)>, &v| {
                    Some(r.map_or((v, v), |(a, b)| (a.min(v), b.max(v))))
                })
                .map(padded),
        );
    }
    // The values at the two quantile ranks and the extremes, as a full sort would place them
    // (selection instead of sorting: the same values, in linear time).
    let rank = |f: f64| ((ys.len() - 1) as f64 * f).round() as usize;
    let (r_lo, r_hi) = (rank(0.005), rank(0.995));
    let min = ys
        .iter()
        .copied()
        .min_by(f64::total_cmp)
        .expect("20 values or more");
    let max = ys
        .iter()
        .copied()
        .max_by(f64::total_cmp)
        .expect("20 values or more");
    let (_, &mut hi, _) = ys.select_nth_unstable_by(r_hi, f64::total_cmp);
    let (_, &mut lo, _) = ys[..=r_hi].select_nth_unstable_by(r_lo, f64::total_cmp);
    let core = (hi - lo).max(1e-9 * hi.abs().max(lo.abs()).max(1.0));
    let (mut a, mut b) = if max - min > SPIKE_STRETCH * core {
        (lo, hi)
    } else {
        (min, max)
    };
    for v in refs {
        a = a.min(v);
        b = b.max(v);
    }
    sane(Some(padded((a, b))))
}

/// How far (in multiples of the central 99 %) the extremes may stretch a fitted axis.
const SPIKE_STRETCH: f64 = 4.0;

/// A reference line (dashed black): always inside the axis, never clipped as a peak.
fn is_reference(l: &Line) -> bool {
    l.style.dashed && l.style.color == BLACK
}

/// Per line, its largest value above the axis and its smallest below (within the x range):
/// (t, value, above?, colour).
fn clipped_peaks(p: &Panel, xr: (f64, f64), yr: (f64, f64)) -> Vec<(f64, f64, bool, RGBColor)> {
    let mut out = Vec::new();
    for l in p.lines.iter().filter(|l| !is_reference(l)) {
        let pts = l
            .segments
            .iter()
            .flatten()
            .filter(|q| q.0 >= xr.0 && q.0 <= xr.1 && q.1.is_finite());
        let (mut top, mut bottom): (Option<Pt>, Option<Pt>) = (None, None);
        for &q in pts {
            if q.1 > yr.1 && top.is_none_or(|t| q.1 > t.1) {
                top = Some(q);
            }
            if q.1 < yr.0 && bottom.is_none_or(|b| q.1 < b.1) {
                bottom = Some(q);
            }
        }
        out.extend(top.map(|q| (q.0, q.1, true, l.style.color)));
        out.extend(bottom.map(|q| (q.0, q.1, false, l.style.color)));
    }
    out
}

/// A value for a peak label: three significant digits.
fn peak_label(v: f64) -> String {
    let m = v.abs();
    if m >= 1e5 || (m < 1e-2 && m > 0.0) {
        format!("{v:.2e}")
    } else if m >= 100.0 {
        format!("{v:.0}")
    } else if m >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

fn draw_panel(area: &Area<'_>, p: &Panel) -> DrawResult {
    let xr = sane(p.x_range.or_else(|| data_range(p, |q| q.0).map(padded)));
    let yr = y_range_of(p, xr);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.caption, (FONT, 20))
        .margin(6)
        .margin_right(24)
        .x_label_area_size(44)
        .y_label_area_size(84)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    chart
        .configure_mesh()
        .x_desc(p.x_desc)
        .y_desc(p.y_desc)
        .x_labels(12)
        .y_labels(7)
        .x_label_formatter(&|v| tick_label(*v, xr))
        .y_label_formatter(&|v| tick_label(*v, yr))
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .bold_line_style(RGBColor(210, 210, 210))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()?;
    let mut clipped = Vec::new();
    for line in &p.lines {
        clipped.clear();
        for seg in &line.segments {
            clip_polyline(seg, xr, yr, &mut clipped);
        }
        let style = shape(line.style);
        for seg in clipped.drain(..).filter(|s| s.len() > 1) {
            if line.style.dashed {
                chart.draw_series(DashedLineSeries::new(seg, 9, 6, style))?;
            } else {
                chart.draw_series(LineSeries::new(seg, style))?;
            }
        }
    }
    chart.draw_series(p.markers.iter().filter_map(|&(pt, c)| {
        let inside = pt.0 >= xr.0 && pt.0 <= xr.1 && pt.1 >= yr.0 && pt.1 <= yr.1;
        inside.then(|| Cross::new(pt, 9, c.stroke_width(3)))
    }))?;
    // Values beyond the axis: a triangle at the border and the value beside it.
    let text = TextStyle::from((FONT, 14).into_font());
    for (t, v, above, c) in clipped_peaks(p, xr, yr) {
        let y = if above { yr.1 } else { yr.0 };
        let (tip, base) = if above { (-1, 1) } else { (1, -1) };
        chart.draw_series(std::iter::once(
            EmptyElement::at((t, y))
                + Polygon::new(
                    vec![(0, 10 * tip), (-6, 2 * base), (6, 2 * base)],
                    c.filled(),
                )
                + Text::new(
                    peak_label(v),
                    (8, if above { 2 } else { -16 }),
                    text.clone(),
                ),
        ))?;
    }
    Ok(())
}

/// A tick label with as many decimals as the axis range needs (and no "-0").
fn tick_label(v: f64, (lo, hi): (f64, f64)) -> String {
    let magnitude = lo.abs().max(hi.abs());
    let text = if magnitude >= 1e6 {
        format!("{v:.2e}")
    } else {
        let decimals =
            (-amsim_plant::maths::log10((hi - lo) / 10.0).floor()).clamp(0.0, 12.0) as usize;
        format!("{v:.decimals$}")
    };
    if text
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        text.trim_start_matches('-').to_string()
    } else {
        text
    }
}

fn draw_legend(area: &Area<'_>, entries: &[(String, Glyph)]) -> DrawResult {
    let text = TextStyle::from((FONT, 18).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    let (x0, x1, tx) = (8, 52, 62);
    let mut y = 70;
    for (label, glyph) in entries {
        match *glyph {
            Glyph::Line(s) if s.dashed => {
                area.draw(&DashedPathElement::new([(x0, y), (x1, y)], 9, 6, shape(s)))?;
            }
            Glyph::Line(s) => area.draw(&PathElement::new([(x0, y), (x1, y)], shape(s)))?,
            Glyph::Cross(c) => area.draw(&Cross::new(((x0 + x1) / 2, y), 9, c.stroke_width(3)))?,
            Glyph::Clipped => {
                let x = (x0 + x1) / 2;
                area.draw(&Polygon::new(
                    vec![(x, y - 9), (x - 6, y + 3), (x + 6, y + 3)],
                    RGBColor(90, 90, 90).filled(),
                ))?
            }
        }
        for (k, part) in label.split('\n').enumerate() {
            area.draw(&Text::new(part.to_string(), (tx, y + 22 * k as i32), &text))?;
        }
        y += 22 * label.split('\n').count() as i32 + 14;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use amsim_controller::{simulate, Scenario};

    fn short_runs() -> Vec<(ControllerKind, Vec<Sample>)> {
        let mut sc = Scenario::paper();
        sc.simulation.duration = 2.0;
        [ControllerKind::ALL[0], ControllerKind::ALL[1]]
            .into_iter()
            .map(|k| (k, simulate(&sc, k).rows))
            .collect()
    }

    #[test]
    fn axis_ranges_stay_finite_and_bounded_for_runaway_values() {
        assert_eq!(sane(Some((-1e300, 1e300))), (-AXIS_LIMIT, AXIS_LIMIT));
        let (a, b) = sane(Some((1e300, 1e300)));
        assert!(a < b && b <= AXIS_LIMIT && a.is_finite());
        assert_eq!(sane(Some((0.0, 2.0))), (0.0, 2.0));
        assert_eq!(sane(None), (0.0, 1.0));
    }

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("amsim-plots-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    fn assert_png(path: &Path) {
        let bytes = std::fs::read(path).unwrap();
        assert!(
            bytes.starts_with(&[0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a]),
            "{} is not a PNG",
            path.display()
        );
        assert!(
            bytes.len() > 20_000,
            "{} is only {} bytes",
            path.display(),
            bytes.len()
        );
    }

    #[test]
    fn writes_all_plots_for_two_runs() {
        let data = short_runs();
        let runs: Vec<Run<'_>> = data
            .iter()
            .map(|(k, rows)| Run {
                label: k.label(),
                rows,
            })
            .collect();
        let dir = temp_dir("two");
        let files = write_all(&dir, &runs, [0.0, 1.0, 1.0]).unwrap();
        let names: Vec<_> = files
            .iter()
            .map(|p| p.file_name().unwrap().to_str().unwrap().to_string())
            .collect();
        for want in [
            "positions.png",
            "yz_plane.png",
            "attitudes.png",
            "force.png",
            "disturbance.png",
        ] {
            assert!(
                names.iter().any(|n| n == want),
                "{want} missing in {names:?}"
            );
        }
        for f in &files {
            assert!(f.starts_with(&dir));
            assert_png(f);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Draw every figure into memory (no PNG encoding, which is slow in debug builds).
    fn draw_in_memory(runs: &[Run<'_>], reference: [f64; 3]) {
        assert!(ensure_font());
        let mut buf = vec![0u8; (WIDTH * HEIGHT * 3) as usize];
        for fig in figures(runs, reference) {
            let root = BitMapBackend::with_buffer(&mut buf, (WIDTH, HEIGHT)).into_drawing_area();
            draw_on(&root, &fig).unwrap_or_else(|e| panic!("{}: {e}", fig.file));
            root.present().unwrap();
        }
        // Something other than the white background was drawn.
        assert!(buf.iter().any(|&b| b < 128));
    }

    #[test]
    fn each_law_keeps_its_colour_and_other_runs_take_further_ones() {
        let laws: Vec<RGBColor> = ControllerKind::ALL
            .iter()
            .enumerate()
            .map(|(i, k)| {
                let c = color_for(k.label(), 7 - i);
                assert_eq!(c, color_for(&k.name().to_ascii_lowercase(), i), "{k}");
                c
            })
            .collect();
        for (i, c) in laws.iter().enumerate() {
            assert!(!laws[..i].contains(c), "two laws share a colour");
        }
        for i in 0..3 * PALETTE.len() {
            let c = color_for("in-process", i);
            assert!(!laws.contains(&c), "run {i} looks like a law");
        }
    }

    #[test]
    fn a_figure_drawn_over_another_is_the_one_drawn_on_a_fresh_bitmap() {
        // The drawing threads reuse one bitmap from figure to figure without clearing it: a
        // figure must paint every pixel.
        let data = short_runs();
        let runs: Vec<Run<'_>> = data
            .iter()
            .map(|(k, rows)| Run {
                label: k.label(),
                rows,
            })
            .collect();
        assert!(ensure_font());
        let draw = |buf: &mut [u8], fig: &Figure| {
            let root = BitMapBackend::with_buffer(buf, (WIDTH, HEIGHT)).into_drawing_area();
            draw_on(&root, fig).unwrap();
            root.present().unwrap();
        };
        let figs = figures(&runs, [0.0, 1.0, 1.0]);
        let mut reused = vec![0u8; (WIDTH * HEIGHT * 3) as usize];
        // Leftovers unlike anything a figure draws.
        for (i, b) in reused.iter_mut().enumerate() {
            *b = (i * 37 % 251) as u8;
        }
        for fig in figs.iter().rev() {
            draw(&mut reused, fig);
            let mut fresh = vec![0u8; (WIDTH * HEIGHT * 3) as usize];
            draw(&mut fresh, fig);
            assert!(
                reused == fresh,
                "{}: pixels of the bitmap before show",
                fig.file
            );
        }
    }

    #[test]
    fn edge_cases_draw() {
        let data = short_runs();
        // A single run, and the font "registered" again.
        assert!(ensure_font());
        draw_in_memory(
            &[Run {
                label: data[0].0.label(),
                rows: &data[0].1,
            }],
            [0.0, 1.0, 1.0],
        );
        // An unknown label, a one-row run, a run that is all NaN and no runs at all.
        let all_nan = vec![Sample::from_values(&[f64::NAN; crate_columns()]); 3];
        draw_in_memory(
            &[
                Run {
                    label: "other",
                    rows: &data[1].1[..1],
                },
                Run {
                    label: "nan",
                    rows: &all_nan,
                },
            ],
            [f64::NAN, f64::NAN, f64::NAN],
        );
        draw_in_memory(&[], [0.0, 1.0, 1.0]);
        // Huge values (a run blowing up) still give a usable axis.
        let mut blown = data[1].1.clone();
        for (i, s) in blown.iter_mut().enumerate() {
            s.x = 1e300 * i as f64;
            s.F = -1e200;
        }
        draw_in_memory(
            &[Run {
                label: data[1].0.label(),
                rows: &blown,
            }],
            [0.0, 1.0, 1.0],
        );
    }

    const fn crate_columns() -> usize {
        amsim_controller::sample::NUM_COLUMNS
    }

    #[test]
    fn non_finite_values_and_unequal_lengths_are_fine() {
        let data = short_runs();
        let mut broken = data[0].1.clone();
        for (i, s) in broken.iter_mut().enumerate() {
            if i % 7 == 0 {
                s.y = f64::NAN;
                s.F = f64::INFINITY;
            }
            if i % 11 == 0 {
                s.t = f64::NAN;
            }
        }
        broken[100].phi = f64::NEG_INFINITY;
        let short = &data[1].1[..data[1].1.len() / 3];
        let all_nan = vec![
            Sample {
                t: f64::NAN,
                ..Sample::default()
            };
            5
        ];
        let runs = [
            Run {
                label: data[0].0.label(),
                rows: &broken,
            },
            Run {
                label: data[1].0.label(),
                rows: short,
            },
            Run {
                label: "empty",
                rows: &[],
            },
            Run {
                label: "nan",
                rows: &all_nan,
            },
        ];
        let dir = temp_dir("nan");
        let files = write_all(&dir, &runs, [0.0, 1.0, f64::NAN]).unwrap();
        for f in &files {
            assert_png(f);
        }
        assert_eq!(files.len(), 7);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn decimation_keeps_extremes_and_breaks_at_nan() {
        let rows: Vec<Sample> = (0..10_001)
            .map(|i| Sample {
                t: i as f64 * 1e-3,
                x: if i == 5_003 {
                    7.0
                } else if i == 8_000 {
                    f64::NAN
                } else {
                    amsim_plant::maths::sin(i as f64 * 1e-3)
                },
                ..Sample::default()
            })
            .collect();
        let segs = time_series(&rows, |s| s.x);
        assert_eq!(segs.len(), 2);
        let n: usize = segs.iter().map(Vec::len).sum();
        assert!(n < 4 * BUCKETS + 8, "{n}");
        assert!(segs[0]
            .iter()
            .any(|&(t, v)| v == 7.0 && (t - 5.003).abs() < 1e-12));
        assert_eq!(segs[0][0], (0.0, 0.0));
        assert_eq!(segs[1].last().unwrap().0, 10.0);
    }

    #[test]
    fn tick_labels() {
        assert_eq!(tick_label(5.0, (0.0, 50.0)), "5");
        assert_eq!(tick_label(0.5, (-1.5, 1.5)), "0.5");
        assert_eq!(tick_label(-0.0001, (-0.5, 0.5)), "0.0");
        assert_eq!(tick_label(5e-5, (-2e-4, 2e-4)), "0.00005");
        assert_eq!(tick_label(2e7, (0.0, 1e8)), "2.00e7");
    }

    #[test]
    fn clipping_cuts_at_the_border() {
        let mut out = Vec::new();
        clip_polyline(
            &[(0.0, 0.0), (1.0, 2.0), (2.0, 0.0), (3.0, 0.5)],
            (0.0, 3.0),
            (-1.0, 1.0),
            &mut out,
        );
        assert_eq!(out.len(), 2);
        assert_eq!(out[0], vec![(0.0, 0.0), (0.5, 1.0)]);
        assert_eq!(out[1], vec![(1.5, 1.0), (2.0, 0.0), (3.0, 0.5)]);
    }
}
