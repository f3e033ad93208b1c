//! The sweep's plots: `success.png` (success rate per controller, bars) and
//! `errors_vs_factors.png` (position and force error of every run against the drawn mass and
//! wind factors, one colour per controller, log scale; diverged runs are drawn at the top
//! edge as crosses).

use super::report::Summary;
use super::TrialResult;
use crate::plots::{color_for, ensure_font, PlotError};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

const FONT: &str = "sans-serif";

fn draw_err(path: &Path) -> impl Fn(String) -> PlotError + '_ {
    move |message| PlotError::Draw {
        path: path.to_path_buf(),
        message,
    }
}

/// Write both plots into `dir`; returns the files written.
pub fn write_all(
    dir: &Path,
    results: &[TrialResult],
    summaries: &[Summary],
) -> Result<Vec<PathBuf>, PlotError> {
    let success = dir.join("success.png");
    let scatter = dir.join("errors_vs_factors.png");
    if !ensure_font() {
        return Err(PlotError::Font { path: success });
    }
    // Each drawn under a temporary name and renamed when complete (crate::atomic).
    crate::atomic::write_via(&success, |tmp| {
        success_bars(tmp, summaries).map_err(std::io::Error::other)
    })
    .map_err(|e| draw_err(&success)(e.to_string()))?;
    crate::atomic::write_via(&scatter, |tmp| {
        error_scatter(tmp, results, summaries).map_err(std::io::Error::other)
    })
    .map_err(|e| draw_err(&scatter)(e.to_string()))?;
    Ok(vec![success, scatter])
}

fn success_bars(path: &Path, summaries: &[Summary]) -> Result<(), String> {
    let root = BitMapBackend::new(path, (1000, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let n = summaries.len().max(1);
    let mut chart = ChartBuilder::on(&root)
        .caption("Sweep: success rate per controller", (FONT, 28))
        .margin(20)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((0..n - 1).into_segmented(), 0.0..105.0)
        .map_err(|e| e.to_string())?;
    let labels: Vec<&str> = summaries.iter().map(|s| s.kind.label()).collect();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&|v| match v {
            SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => {
                labels.get(*i).copied().unwrap_or("").to_string()
            }
            SegmentValue::Last => String::new(),
        })
        .y_desc("success rate [%]")
        .label_style((FONT, 18))
        .draw()
        .map_err(|e| e.to_string())?;
    for (i, s) in summaries.iter().enumerate() {
        let c = color_for(s.kind.label(), i);
        let rate = 100.0 * s.success_rate();
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [
                    (SegmentValue::Exact(i), 0.0),
                    (SegmentValue::Exact(i + 1), rate),
                ],
                c.filled(),
            )))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{rate:.0} %"),
                (SegmentValue::CenterOf(i), rate.min(95.0) + 3.0),
                (FONT, 18),
            )))
            .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Finite values' range on a log axis (a decade of padding), with a fallback.
fn log_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    if lo.is_finite() && hi > 0.0 {
        (lo / 2.0, hi * 4.0)
    } else {
        (1e-4, 1.0)
    }
}

fn error_scatter(
    path: &Path,
    results: &[TrialResult],
    summaries: &[Summary],
) -> Result<(), String> {
    let root = BitMapBackend::new(path, (1600, 1000)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let panels = root.split_evenly((2, 2));
    type Pick = fn(&TrialResult) -> f64;
    let specs: [(&str, &str, &str, Pick, Pick); 4] = [
        (
            "position error vs mass factor",
            "mass factor",
            "max y-z error 21 s-end [m]",
            |r| r.trial.mass,
            |r| r.stats.position_error,
        ),
        (
            "position error vs wind factor",
            "wind factor",
            "max y-z error 21 s-end [m]",
            |r| r.trial.disturbance,
            |r| r.stats.position_error,
        ),
        (
            "force error vs mass factor",
            "mass factor",
            "max |F - Fd| 21 s-end [N]",
            |r| r.trial.mass,
            |r| r.stats.force_error,
        ),
        (
            "force error vs wind factor",
            "wind factor",
            "max |F - Fd| 21 s-end [N]",
            |r| r.trial.disturbance,
            |r| r.stats.force_error,
        ),
    ];
    for (area, (caption, xdesc, ydesc, fx, fy)) in panels.iter().zip(specs) {
        let (xlo, xhi) = results
            .iter()
            .map(fx)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        let (xlo, xhi) = if xlo.is_finite() && xhi > xlo {
            (xlo - 0.02, xhi + 0.02)
        } else {
            (xlo - 0.1, xlo + 0.1)
        };
        let (ylo, yhi) = log_range(results.iter().map(fy));
        let mut chart = ChartBuilder::on(area)
            .caption(caption, (FONT, 22))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(80)
            .build_cartesian_2d(xlo..xhi, (ylo..yhi).log_scale())
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(xdesc)
            .y_desc(ydesc)
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .label_style((FONT, 15))
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, s) in summaries.iter().enumerate() {
            let c = color_for(s.kind.label(), i);
            let mine = results.iter().filter(|r| r.kind == s.kind);
            chart
                .draw_series(
                    mine.clone()
                        .filter(|r| fy(r).is_finite())
                        .map(|r| Circle::new((fx(r), fy(r).max(ylo)), 3, c.filled())),
                )
                .map_err(|e| e.to_string())?
                .label(s.kind.label())
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.filled()));
            chart
                .draw_series(
                    mine.filter(|r| !fy(r).is_finite())
                        .map(|r| Cross::new((fx(r), yhi / 1.2), 5, c.stroke_width(2))),
                )
                .map_err(|e| e.to_string())?;
        }
        if results.iter().any(|r| !fy(r).is_finite()) {
            // The crosses' legend entry (their colour is the controller's).
            chart
                .draw_series(std::iter::empty::<Cross<(f64, f64), i32>>())
                .map_err(|e| e.to_string())?
                .label("diverged (drawn at the top)")
                .legend(|(x, y)| Cross::new((x + 10, y), 5, BLACK.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font((FONT, 15))
            .draw()
            .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}
