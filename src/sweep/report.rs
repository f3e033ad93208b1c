//! A sweep's outputs: `sweep.csv` (one row per trial × controller), the per-controller summary
//! (success rate, p50/p90/max of the force and position errors) as a printed table and as
//! `summary.csv`.

use super::stats::percentiles;
use super::{SweepConfig, TrialResult};
use amsim_controller::ControllerKind;
use std::fmt::Write as _;
use std::path::Path;

/// Header of `sweep.csv`.
pub const SWEEP_COLUMNS: [&str; 17] = [
    "trial",
    "controller",
    "disturbance_factor",
    "mass_factor",
    "inertia_factor",
    "noise_seed",
    "attitude_noise_bound",
    "position_noise_sigma",
    "diverged",
    "diverged_at",
    "success",
    "rho_approach",
    "rho_tracking",
    "rho_stable",
    "position_error",
    "force_error",
    "force_in_band",
];

/// Header of `summary.csv`.
pub const SUMMARY_COLUMNS: [&str; 13] = [
    "controller",
    "trials",
    "successes",
    "success_rate",
    "position_ok",
    "force_ok",
    "diverged",
    "force_error_p50",
    "force_error_p90",
    "force_error_max",
    "position_error_p50",
    "position_error_p90",
    "position_error_max",
];

/// One controller's summary over all trials.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// The controller.
    pub kind: ControllerKind,
    /// Trials flown.
    pub trials: usize,
    /// Trials that met every requirement.
    pub successes: usize,
    /// Trials that met the position requirement (no divergence, ρ ≤ 0.1 in every window).
    pub position_ok: usize,
    /// Trials whose force stayed in the ±5 % band through the late stable window.
    pub force_ok: usize,
    /// Trials that diverged.
    pub diverged: usize,
    /// p50, p90, max of the force error (max |F − F_d|, late stable window), N; diverged runs
    /// count as +∞.
    pub force_error: [f64; 3],
    /// p50, p90, max of the position error (max y–z error, late stable window), m.
    pub position_error: [f64; 3],
}

impl Summary {
    /// Successes / trials.
    pub fn success_rate(&self) -> f64 {
        if self.trials == 0 {
            0.0
        } else {
            self.successes as f64 / self.trials as f64
        }
    }
}

/// Summaries per controller, in the order of `kinds`.
pub fn summarize(results: &[TrialResult], kinds: &[ControllerKind]) -> Vec<Summary> {
    kinds
        .iter()
        .map(|&kind| {
            let mine: Vec<&TrialResult> = results.iter().filter(|r| r.kind == kind).collect();
            let pct = |f: fn(&TrialResult) -> f64| {
                let v: Vec<f64> = mine.iter().map(|r| f(r)).collect();
                percentiles(&v, [0.5, 0.9, 1.0]).unwrap_or([f64::NAN; 3])
            };
            Summary {
                kind,
                trials: mine.len(),
                successes: mine.iter().filter(|r| r.stats.success()).count(),
                position_ok: mine.iter().filter(|r| r.stats.position_ok()).count(),
                force_ok: mine.iter().filter(|r| r.stats.force_in_band).count(),
                diverged: mine
                    .iter()
                    .filter(|r| r.stats.diverged_at.is_some())
                    .count(),
                force_error: pct(|r| r.stats.force_error),
                position_error: pct(|r| r.stats.position_error),
            }
        })
        .collect()
}

/// An `f64` as the CSVs write it: Rust's shortest round-trip form (parsing it back gives the
/// same bits), `inf`, `-inf` or `nan`; written in place (no allocation per cell).
struct Num(f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = self.0;
        if v.is_finite() {
            write!(f, "{v}")
        } else if v.is_nan() {
            f.write_str("nan")
        } else if v > 0.0 {
            f.write_str("inf")
        } else {
            f.write_str("-inf")
        }
    }
}

fn num(v: f64) -> Num {
    Num(v)
}

/// An optional number: empty when `None`.
struct OptNum(Option<f64>);

impl std::fmt::Display for OptNum {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0 {
            Some(v) => Num(v).fmt(f),
            None => Ok(()),
        }
    }
}

/// The `sweep.csv` text.
pub fn sweep_csv(results: &[TrialResult], cfg: &SweepConfig) -> String {
    let mut s = SWEEP_COLUMNS.join(",");
    s.push('\n');
    for r in results {
        let t = &r.trial;
        let st = &r.stats;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            t.index,
            r.kind.name(),
            num(t.disturbance),
            num(t.mass),
            num(t.inertia),
            t.noise_seed,
            num(cfg.attitude_bound),
            num(cfg.position_sigma),
            st.diverged_at.is_some(),
            OptNum(st.diverged_at),
            st.success(),
            num(st.rho_approach),
            num(st.rho_tracking),
            num(st.rho_stable),
            num(st.position_error),
            num(st.force_error),
            st.force_in_band,
        );
    }
    s
}

/// The `summary.csv` text.
pub fn summary_csv(summaries: &[Summary]) -> String {
    let mut s = SUMMARY_COLUMNS.join(",");
    s.push('\n');
    for m in summaries {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{}",
            m.kind.name(),
            m.trials,
            m.successes,
            num(m.success_rate()),
            m.position_ok,
            m.force_ok,
            m.diverged,
            num(m.force_error[0]),
            num(m.force_error[1]),
            num(m.force_error[2]),
            num(m.position_error[0]),
            num(m.position_error[1]),
            num(m.position_error[2]),
        );
    }
    s
}

fn cell(v: f64, unit_scale: f64, digits: usize) -> String {
    if v.is_finite() {
        format!("{:.*}", digits, v * unit_scale)
    } else {
        "diverged".into()
    }
}

/// The printed summary table.
pub fn table(summaries: &[Summary], cfg: &SweepConfig) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Monte-Carlo sweep: {} trials, seed {}, wind x[{}], mass x[{}], inertia x[{}], attitude noise ±{} rad, position noise σ {} m",
        cfg.trials, cfg.seed, cfg.disturbance, cfg.mass, cfg.inertia, cfg.attitude_bound, cfg.position_sigma
    );
    let _ = writeln!(
        s,
        "success = no divergence, rho <= 0.1 in 3-10 s, 10-20 s and 21 s-end, |F-Fd| <= 5 % of Fd from 21 s; errors over 21 s-end"
    );
    let header = format!(
        "{:<10}{:>9}{:>8}{:>9}{:>10}{:>16}{:>16}{:>16}{:>15}{:>15}{:>15}",
        "controller",
        "success",
        "rho ok",
        "F ok",
        "diverged",
        "|F-Fd| p50 [N]",
        "p90 [N]",
        "max [N]",
        "pos p50 [mm]",
        "p90 [mm]",
        "max [mm]"
    );
    let _ = writeln!(s, "{header}");
    let _ = writeln!(s, "{}", "-".repeat(header.chars().count()));
    for m in summaries {
        let _ = writeln!(
            s,
            "{:<10}{:>8.0}%{:>7.0}%{:>8.0}%{:>10}{:>16}{:>16}{:>16}{:>15}{:>15}{:>15}",
            m.kind.label(),
            100.0 * m.success_rate(),
            100.0 * m.position_ok as f64 / m.trials.max(1) as f64,
            100.0 * m.force_ok as f64 / m.trials.max(1) as f64,
            m.diverged,
            cell(m.force_error[0], 1.0, 4),
            cell(m.force_error[1], 1.0, 4),
            cell(m.force_error[2], 1.0, 4),
            cell(m.position_error[0], 1e3, 2),
            cell(m.position_error[1], 1e3, 2),
            cell(m.position_error[2], 1e3, 2),
        );
    }
    s
}

/// Write `text` to `dir/name` atomically (complete or not at all: [`crate::atomic`]).
pub fn write(dir: &Path, name: &str, text: &str) -> std::io::Result<()> {
    crate::atomic::write(&dir.join(name), text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::super::stats::RunStats;
    use super::super::Trial;
    use super::*;

    fn result(i: usize, kind: ControllerKind, f: f64, ok: bool) -> TrialResult {
        TrialResult {
            trial: Trial {
                index: i,
                disturbance: 1.0,
                mass: 1.0,
                inertia: 1.0,
                noise_seed: 9,
            },
            kind,
            stats: RunStats {
                diverged_at: (!ok).then_some(3.0),
                rho_approach: 0.01,
                rho_tracking: 0.01,
                rho_stable: 0.01,
                position_error: if ok { 0.002 } else { f64::INFINITY },
                force_error: f,
                force_in_band: ok,
            },
        }
    }

    #[test]
    fn summary_counts_successes_and_takes_percentiles_per_controller() {
        let [a, b] = [ControllerKind::ALL[0], ControllerKind::ALL[4]];
        let mut rs: Vec<TrialResult> = (0..10)
            .map(|i| result(i, a, 0.01 * (i + 1) as f64, true))
            .collect();
        rs.push(result(0, b, f64::INFINITY, false));
        rs.push(result(1, b, 0.5, true));
        let s = summarize(&rs, &[a, b]);
        assert_eq!((s[0].trials, s[0].successes, s[0].diverged), (10, 10, 0));
        assert_eq!(s[0].force_error[0], 0.05);
        assert_eq!(s[0].force_error[1], 0.09);
        assert_eq!(s[0].force_error[2], 0.1);
        assert_eq!((s[1].successes, s[1].diverged), (1, 1));
        assert_eq!(s[1].success_rate(), 0.5);
        assert!(s[1].force_error[2].is_infinite());
        let csv = summary_csv(&s);
        assert_eq!(csv.lines().count(), 3);
        assert!(csv
            .lines()
            .nth(2)
            .unwrap()
            .starts_with(&format!("{},2,1,0.5,1,1,1,", b.name())));
        let sweep = sweep_csv(&rs, &SweepConfig::default());
        assert_eq!(sweep.lines().count(), 13);
        assert!(sweep
            .lines()
            .all(|l| l.split(',').count() == SWEEP_COLUMNS.len()));
        assert!(table(&s, &SweepConfig::default()).contains("diverged"));
    }
}
