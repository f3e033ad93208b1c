//! The comparison table printed by `amsim compare` (in the spirit of the paper's Figure 10,
//! plus the metrics of MODEL.md §8).

use amsim_controller::metrics::Metrics;
use std::fmt::Write;

/// One controller's line in the table.
pub struct Row<'a> {
    /// Controller label (e.g. `CNGFTSM`).
    pub label: &'a str,
    /// Its metrics.
    pub metrics: &'a Metrics,
    /// Divergence message, if the run stopped early.
    pub diverged: Option<String>,
}

fn opt_s(v: Option<f64>) -> String {
    v.map_or_else(|| "none".to_string(), |t| format!("{t:.3}"))
}

/// A window metric with `decimals` digits, or "—" for a window the run never reached.
fn opt_w(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "—".to_string(), |x| format!("{x:.decimals$}"))
}

fn grid(cells: &[Vec<String>]) -> String {
    let mut out = String::new();
    let n = cells[0].len();
    let widths: Vec<usize> = (0..n)
        .map(|j| {
            cells
                .iter()
                .map(|row| row[j].chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    for (i, row) in cells.iter().enumerate() {
        let line: Vec<String> = row
            .iter()
            .zip(&widths)
            .enumerate()
            .map(|(j, (c, w))| {
                if j == 0 {
                    format!("{c:<w$}")
                } else {
                    format!("{c:>w$}")
                }
            })
            .collect();
        let _ = writeln!(out, "{}", line.join("  ").trim_end());
        if i == 0 {
            let total: usize = widths.iter().sum::<usize>() + 2 * (n - 1);
            let _ = writeln!(out, "{}", "-".repeat(total));
        }
    }
    out
}

/// Render the two tables as plain text: Figure 10's indices on y, then the requirements
/// (position accuracy ρ, force accuracy, observer accuracy), then the contact table of a run
/// against a surface. `paper_stages` says whether the scenario has the paper's fixed
/// set-points and stages; without them (a phased scenario such as `wall`) the first two tables
/// would measure against the wrong references, so a note replaces them (`metrics.json` keeps
/// every number).
pub fn render(rows: &[Row<'_>], paper_stages: bool) -> String {
    let mut fig10 = vec![[
        "controller",
        "convergence [s]",
        "anti-interference [m]",
        "stability [m]",
        "(21-50 s) anti-int. [m]",
        "stability [m]",
    ]
    .map(String::from)
    .to_vec()];
    let mut req = vec![[
        "controller",
        "rho 3-10s",
        "rho 10-20s",
        "rho 21-50s",
        "F ±5% from [s]",
        "|F-Fd| 20-50s [N]",
        "ESO z err [m/s²]",
        "delay [s]",
    ]
    .map(String::from)
    .to_vec()];
    for r in rows {
        let m = r.metrics;
        let f = &m.figure10_y;
        fig10.push(vec![
            r.label.to_string(),
            opt_s(f.convergence),
            opt_w(f.anti_interference, 5),
            opt_w(f.stability, 5),
            opt_w(f.anti_interference_late, 5),
            opt_w(f.stability_late, 5),
        ]);
        req.push(vec![
            r.label.to_string(),
            opt_w(m.rho_max.approach, 4),
            opt_w(m.rho_max.tracking, 4),
            opt_w(m.rho_max.stable_late, 4),
            opt_s(m.force.settle_time),
            opt_w(m.force.max_error_stable, 4),
            opt_w(m.observer.max_error_d_stable_late.map(|e| e[2]), 4),
            opt_w(m.observer.delay_d.map(|d| d[2]), 3),
        ]);
    }
    let mut out = String::new();
    if paper_stages {
        let _ = writeln!(
            out,
            "Figure 10 indices on y (lower is better; convergence = settle time into ±2 cm):"
        );
        out += &grid(&fig10);
        let _ = writeln!(out, "\nRequirements: rho = position error / L (≤ 0.1), force within ±5 % of F_d, ESO error (21-50 s):");
        out += &grid(&req);
    } else {
        let _ = writeln!(
            out,
            "The scenario's references are phased ([[reference.phases]]): the paper's Figure 10 \
             indices and requirements (fixed set-points, stages 3-10-20-50 s) do not apply and \
             are not shown (metrics.json has them)."
        );
    }
    out += &contact_table(rows);
    for r in rows {
        if let Some(d) = &r.diverged {
            let _ = writeln!(out, "{}: {d}", r.label);
        }
    }
    out
}

/// The contact table (runs against a real surface only, MODEL.md §11.6): the measured, true and
/// estimated force against F_d in the regulation window. Empty if no run had a surface.
fn contact_table(rows: &[Row<'_>]) -> String {
    let Some(window) = rows
        .iter()
        .find_map(|r| r.metrics.contact.as_ref().map(|c| c.window))
    else {
        return String::new();
    };
    let mut t = vec![[
        "controller",
        "touch [s]",
        "peak F_contact [N]",
        "max|F_meas-Fd| [N]",
        "(%)",
        "max|F_contact-Fd| [N]",
        "max|F-Fd| [N]",
        "mean F-F_contact [N]",
        "±5% on F_meas",
    ]
    .map(String::from)
    .to_vec()];
    for r in rows {
        let Some(c) = &r.metrics.contact else {
            continue;
        };
        t.push(vec![
            r.label.to_string(),
            opt_s(c.first_touch),
            format!("{:.3}", c.peak_contact),
            format!("{:.4}", c.max_error_measured),
            format!("{:.2}", 100.0 * c.max_relative_error_measured),
            format!("{:.4}", c.max_error_true),
            format!("{:.4}", c.max_error_estimate),
            format!("{:+.4}", c.estimate_bias),
            if c.max_relative_error_measured <= 0.05 && c.samples_without_contact == 0 {
                "held".to_string()
            } else {
                "NOT held".to_string()
            },
        ]);
    }
    let mut out = String::new();
    let _ = writeln!(
        out,
        "\nContact ({}-{} s): sensor F_meas, true F_contact and the estimate F = m g tan θ against F_d:",
        window[0], window[1]
    );
    out += &grid(&t);
    out
}
