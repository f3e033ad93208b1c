//! PNG plots of `amsim bench ipc` (the results of crate `amsim-ipcbench`):
//! `latency_vs_size.png` (one-hop p50 solid and p99 dashed against payload size, the two
//! processes on different cores, log–log, one colour per transport) and `cdf_b2b.png` /
//! `cdf_paced.png` (the distribution of the base case of every transport and of the chain,
//! log latency axis).
//!
//! Text uses the embedded DejaVu Sans font, registered once as plotters' `"sans-serif"`
//! family, as the closed-loop plots do (no system fonts needed).

use amsim_ipcbench::plan::BASE_SIZE;
use amsim_ipcbench::report::hops;
use amsim_ipcbench::stats::cdf;
use amsim_ipcbench::{CaseResult, Pacing, Placement, Scenario, Transport};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const FONT: &str = "sans-serif";
const SIZE: (u32, u32) = (1400, 900);

fn ensure_font() -> bool {
    static OK: OnceLock<bool> = OnceLock::new();
    *OK.get_or_init(|| {
        let r = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
        let b = plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold());
        r.is_ok() && b.is_ok()
    })
}

fn colour(s: Scenario) -> RGBColor {
    const C: [RGBColor; 8] = [
        RGBColor(214, 39, 40),
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(31, 119, 180),
        RGBColor(44, 160, 44),
        RGBColor(23, 190, 207),
        RGBColor(0, 0, 0),
    ];
    match s {
        Scenario::PingPong(t) => C[Transport::ALL.iter().position(|&x| x == t).unwrap_or(0)],
        Scenario::Chain => C[7],
    }
}

/// A benchmark plot could not be drawn.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw {}: {message}", path.display())]
pub struct BenchPlotError {
    /// The file.
    pub path: PathBuf,
    /// What went wrong (plotters' drawing errors are not `Send`, so they arrive as text).
    pub message: String,
}

fn err(path: &Path) -> impl Fn(String) -> BenchPlotError + '_ {
    move |message| BenchPlotError {
        path: path.to_path_buf(),
        message,
    }
}

/// Write all plots of `results` into `dir`; returns the files written.
pub fn write_all(dir: &Path, results: &[CaseResult]) -> Result<Vec<PathBuf>, BenchPlotError> {
    let mut out = Vec::new();
    let p = dir.join("latency_vs_size.png");
    size_plot(&p, results).map_err(err(&p))?;
    out.push(p);
    for (name, pacing) in [
        ("cdf_b2b.png", Pacing::BackToBack),
        ("cdf_paced.png", Pacing::MS),
    ] {
        let p = dir.join(name);
        cdf_plot(&p, results, pacing).map_err(err(&p))?;
        out.push(p);
    }
    Ok(out)
}

fn size_plot(path: &Path, results: &[CaseResult]) -> Result<(), String> {
    if !ensure_font() {
        return Err("embedded font could not be loaded".into());
    }
    // (transport, [(size, p50 µs, p99 µs)])
    type Series = (Transport, Vec<(f64, f64, f64)>);
    let mut series: Vec<Series> = Vec::new();
    for t in Transport::ALL {
        let mut pts: Vec<(f64, f64, f64)> = results
            .iter()
            .filter(|r| {
                r.case.scenario == Scenario::PingPong(t)
                    && r.case.pacing == Pacing::BackToBack
                    && r.case.placement == Placement::CrossCore
            })
            .filter_map(|r| {
                r.measured().map(|s| {
                    (
                        r.case.size as f64,
                        s.p50() as f64 / 2e3,
                        s.p99() as f64 / 2e3,
                    )
                })
            })
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        if !pts.is_empty() {
            series.push((t, pts));
        }
    }
    let all = series.iter().flat_map(|(_, p)| p.iter());
    let (ylo, yhi) = all.fold((f64::MAX, f64::MIN), |(lo, hi), p| {
        (lo.min(p.1), hi.max(p.2))
    });
    let (ylo, yhi) = if ylo > yhi {
        (0.1, 10.0)
    } else {
        (ylo / 2.0, yhi * 2.0)
    };
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut ch = ChartBuilder::on(&root)
        .caption(
            "One-hop latency (RTT/2) vs payload size, cross-core — p50 solid, p99 dashed",
            (FONT, 28),
        )
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d((48f64..6e6f64).log_scale(), (ylo..yhi).log_scale())
        .map_err(|e| e.to_string())?;
    ch.configure_mesh()
        .x_desc("payload size, bytes")
        .y_desc("latency, µs")
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .draw()
        .map_err(|e| e.to_string())?;
    for (t, pts) in &series {
        let c = colour(Scenario::PingPong(*t));
        ch.draw_series(LineSeries::new(
            pts.iter().map(|p| (p.0, p.1)),
            c.stroke_width(3),
        ))
        .map_err(|e| e.to_string())?
        .label(t.name())
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 25, y)], c.stroke_width(3)));
        ch.draw_series(std::iter::once(DashedPathElement::new(
            pts.iter().map(|p| (p.0, p.2)).collect::<Vec<_>>(),
            8,
            6,
            c.stroke_width(2),
        )))
        .map_err(|e| e.to_string())?;
        ch.draw_series(pts.iter().map(|p| Circle::new((p.0, p.1), 4, c.filled())))
            .map_err(|e| e.to_string())?;
    }
    ch.configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FONT, 18))
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

fn cdf_plot(path: &Path, results: &[CaseResult], pacing: Pacing) -> Result<(), String> {
    if !ensure_font() {
        return Err("embedded font could not be loaded".into());
    }
    let picked: Vec<&CaseResult> = results
        .iter()
        .filter(|r| {
            r.case.pacing == pacing
                && r.case.placement == Placement::Unpinned
                && (r.case.size == BASE_SIZE || r.case.scenario == Scenario::Chain)
                && r.measured().is_some()
        })
        .collect();
    let curves: Vec<(Scenario, Vec<(f64, f64)>)> = picked
        .iter()
        .filter_map(|r| {
            let d = hops(r.case.scenario) * 1e3;
            r.rtt.as_ref().map(|h| {
                (
                    r.case.scenario,
                    cdf(h).into_iter().map(|(x, q)| (x / d, q)).collect(),
                )
            })
        })
        .collect();
    let (lo, hi) = curves
        .iter()
        .flat_map(|(_, c)| c.iter())
        .fold((f64::MAX, f64::MIN), |(lo, hi), p| {
            (lo.min(p.0), hi.max(p.0))
        });
    let (lo, hi) = if lo > hi {
        (0.1, 10.0)
    } else {
        (lo / 1.5, hi * 1.5)
    };
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let title = match pacing {
        Pacing::BackToBack => {
            "CDF of one-hop latency, back-to-back, 256 B (chain: loop/3)".to_string()
        }
        Pacing::Paced { period_us } => {
            format!("CDF of one-hop latency, one message per {period_us} µs, 256 B (chain: loop/3)")
        }
    };
    let mut ch = ChartBuilder::on(&root)
        .caption(title, (FONT, 28))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(80)
        .build_cartesian_2d((lo..hi).log_scale(), 0f64..1.0f64)
        .map_err(|e| e.to_string())?;
    ch.configure_mesh()
        .x_desc("latency, µs")
        .y_desc("fraction of messages ≤ latency")
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .draw()
        .map_err(|e| e.to_string())?;
    for (s, c) in &curves {
        let col = colour(*s);
        ch.draw_series(LineSeries::new(c.iter().copied(), col.stroke_width(3)))
            .map_err(|e| e.to_string())?
            .label(s.name())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 25, y)], col.stroke_width(3)));
    }
    ch.configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FONT, 18))
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}
