//! Reading a `sweep.csv` back into [`TrialResult`]s (for the merge of shards).
//!
//! Every number in `sweep.csv` is Rust's shortest round-trip rendering of an `f64` (`inf` for
//! +∞), so parsing it gives the same bits the run had. [`parse_sweep_csv`] proves it for each
//! file: it renders the parsed rows again with [`report::sweep_csv`] and requires the exact
//! text it read, so whatever the merge computes from the rows is what the run would have.

use super::report::{self, SWEEP_COLUMNS};
use super::stats::RunStats;
use super::{SweepConfig, Trial, TrialResult};
use amsim_controller::ControllerKind;

/// Parse the `sweep.csv` text `text` of the sweep `cfg` (`what` names the file in errors).
///
/// Checks, beyond the syntax: the header; the drawn factors and noise seed of each row are
/// those of trial `i` of `cfg` (same seed and ranges, same generator); the noise columns are
/// `cfg`'s; and the text is exactly what [`report::sweep_csv`] writes for the parsed rows.
pub fn parse_sweep_csv(
    text: &str,
    cfg: &SweepConfig,
    what: &str,
) -> Result<Vec<TrialResult>, String> {
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default();
    if header != SWEEP_COLUMNS.join(",") {
        return Err(format!(
            "{what} line 1: the header is not that of a sweep.csv of this amsim version \
             (expected `{}`)",
            SWEEP_COLUMNS.join(",")
        ));
    }
    let mut out = Vec::new();
    for (n, line) in lines.enumerate() {
        let at = format!("{what} line {}", n + 2);
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != SWEEP_COLUMNS.len() {
            return Err(format!(
                "{at}: {} cells, expected {}",
                cells.len(),
                SWEEP_COLUMNS.len()
            ));
        }
        let cell = |name: &str| {
            let i = SWEEP_COLUMNS.iter().position(|c| *c == name).unwrap_or(0);
            cells[i]
        };
        let float = |name: &str| {
            cell(name)
                .parse::<f64>()
                .map_err(|_| format!("{at}: {name} = `{}` is not a number", cell(name)))
        };
        let boolean = |name: &str| match cell(name) {
            "true" => Ok(true),
            "false" => Ok(false),
            v => Err(format!("{at}: {name} = `{v}` is not true/false")),
        };
        let index: usize = cell("trial")
            .parse()
            .map_err(|_| format!("{at}: trial = `{}` is not an index", cell("trial")))?;
        if index >= cfg.trials {
            return Err(format!(
                "{at}: trial {index} is beyond the sweep's {} trials",
                cfg.trials
            ));
        }
        let kind = ControllerKind::from_name(cell("controller"))
            .ok_or_else(|| format!("{at}: unknown controller `{}`", cell("controller")))?;
        let trial = Trial {
            index,
            disturbance: float("disturbance_factor")?,
            mass: float("mass_factor")?,
            inertia: float("inertia_factor")?,
            noise_seed: cell("noise_seed").parse().map_err(|_| {
                format!("{at}: noise_seed = `{}` is not a seed", cell("noise_seed"))
            })?,
        };
        if trial != cfg.trial(index) {
            return Err(format!(
                "{at}: the drawn factors or noise seed of trial {index} are not those of the \
                 sweep's seed {} and ranges (another sweep, or an edited file)",
                cfg.seed
            ));
        }
        let diverged_at = match cell("diverged_at") {
            "" => None,
            _ => Some(float("diverged_at")?),
        };
        let stats = RunStats {
            diverged_at,
            rho_approach: float("rho_approach")?,
            rho_tracking: float("rho_tracking")?,
            rho_stable: float("rho_stable")?,
            position_error: float("position_error")?,
            force_error: float("force_error")?,
            force_in_band: boolean("force_in_band")?,
        };
        // Declared columns must agree with what they are derived from.
        let _ = (boolean("diverged")?, boolean("success")?);
        out.push(TrialResult { trial, kind, stats });
    }
    let again = report::sweep_csv(&out, cfg);
    if again != text {
        let bad = again
            .lines()
            .zip(text.lines())
            .position(|(a, b)| a != b)
            .map_or_else(
                || "its line endings or last line".to_string(),
                |i| format!("line {}", i + 1),
            );
        return Err(format!(
            "{what}: {bad} is not what this amsim writes for the values it holds (derived \
             columns such as success or diverged, the noise columns of another sweep, or the \
             number format differ)"
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn results(cfg: &SweepConfig) -> Vec<TrialResult> {
        let mut v = Vec::new();
        for i in [3usize, 4] {
            for (kind, diverged) in [
                (ControllerKind::Cngftsm, false),
                (ControllerKind::Ibc, true),
            ] {
                v.push(TrialResult {
                    trial: cfg.trial(i),
                    kind,
                    stats: RunStats {
                        diverged_at: diverged.then_some(0.1 + i as f64 / 3.0),
                        rho_approach: 1.0 / 3.0,
                        rho_tracking: 0.1 + 0.2,
                        rho_stable: 5e-324,
                        position_error: if diverged { f64::INFINITY } else { 1e-3 / 7.0 },
                        force_error: if diverged { f64::INFINITY } else { 0.25 },
                        force_in_band: !diverged,
                    },
                });
            }
        }
        v
    }

    #[test]
    fn a_written_sweep_csv_parses_back_to_the_same_bits() {
        let cfg = SweepConfig::default();
        let rs = results(&cfg);
        let text = report::sweep_csv(&rs, &cfg);
        let back = parse_sweep_csv(&text, &cfg, "x.csv").unwrap();
        assert_eq!(back.len(), rs.len());
        for (a, b) in back.iter().zip(&rs) {
            assert_eq!(a.trial, b.trial);
            assert_eq!(a.kind, b.kind);
            assert_eq!(
                format!("{:?}", a.stats),
                format!("{:?}", b.stats),
                "bit-exact stats"
            );
            assert_eq!(
                a.stats.rho_approach.to_bits(),
                b.stats.rho_approach.to_bits()
            );
        }
    }

    #[test]
    fn foreign_or_edited_rows_are_rejected_with_the_line() {
        let cfg = SweepConfig::default();
        let text = report::sweep_csv(&results(&cfg), &cfg);
        let other = SweepConfig {
            seed: 2,
            ..cfg.clone()
        };
        let e = parse_sweep_csv(&text, &other, "s/sweep.csv").unwrap_err();
        assert!(
            e.starts_with("s/sweep.csv line 2:") && e.contains("seed 2"),
            "{e}"
        );
        // A success flag that contradicts the metrics.
        let edited = text.replacen(",false,0.3333333333333333", ",true,0.3333333333333333", 1);
        assert_ne!(edited, text);
        let e = parse_sweep_csv(&edited, &cfg, "s/sweep.csv").unwrap_err();
        assert!(e.contains("line 2 is not what"), "{e}");
        let e = parse_sweep_csv("a,b\n", &cfg, "s/sweep.csv").unwrap_err();
        assert!(e.contains("line 1") && e.contains("header"), "{e}");
        let short: String = text
            .lines()
            .take(2)
            .map(|l| format!("{l}\n"))
            .collect::<String>()
            + "1,2\n";
        let e = parse_sweep_csv(&short, &cfg, "s/sweep.csv").unwrap_err();
        assert!(e.contains("line 3: 2 cells"), "{e}");
        let noise = SweepConfig {
            position_sigma: 0.01,
            ..cfg.clone()
        };
        assert!(parse_sweep_csv(&text, &noise, "s").is_err());
    }
}
