//! The streaming metrics (`MetricsStream`, behind `metrics::compute`) equal, bit for bit, the
//! whole-run definitions they replaced: the brute-force functions below are the code of
//! `controller/src/metrics.rs` before the change (every window filtered from the stored rows,
//! the estimation delay searched by summing every lag over the whole window). Checked on the
//! paper run and the wall run of every controller, and on a run cut short by divergence.

use amsim_controller::maths;
use amsim_controller::metrics::{
    self, Figure10, ForceMetrics, Metrics, MetricsConfig, ObserverMetrics, PerStage, SettleTimes,
};
use amsim_controller::{simulate, ControllerKind, Sample, Scenario};

struct Windows {
    approach: (f64, f64),
    tracking: (f64, f64),
    stable: (f64, f64),
    stable_late: (f64, f64),
}

fn in_window(t: f64, w: (f64, f64)) -> bool {
    t >= w.0 && t < w.1
}

/// Whether any row lies in `w` (a window the run reached).
fn reached(rows: &[Sample], w: (f64, f64)) -> bool {
    rows.iter().any(|r| in_window(r.t, w))
}

/// The maximum of `f` over the rows in `w`; `None` if no row is in `w`.
fn max_over<F: Fn(&Sample) -> f64>(rows: &[Sample], w: (f64, f64), f: F) -> Option<f64> {
    reached(rows, w).then(|| {
        rows.iter()
            .filter(|r| in_window(r.t, w))
            .map(f)
            .fold(0.0, f64::max)
    })
}

/// Half the peak-to-peak of `f` over the rows in `w`; `None` if no row is in `w`.
fn half_peak_to_peak<F: Fn(&Sample) -> f64>(rows: &[Sample], w: (f64, f64), f: F) -> Option<f64> {
    let (lo, hi) = rows
        .iter()
        .filter(|r| in_window(r.t, w))
        .map(f)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !reached(rows, w) {
        None
    } else if lo.is_finite() && hi.is_finite() {
        Some(0.5 * (hi - lo))
    } else {
        Some(0.0)
    }
}

/// The mean of three window values; `None` unless all three windows were reached.
fn mean3(a: Option<f64>, b: Option<f64>, c: Option<f64>) -> Option<f64> {
    Some((a? + b? + c?) / 3.0)
}

/// A per-channel value over a window, `None` if the window was never reached.
fn per_channel(
    rows: &[Sample],
    w: (f64, f64),
    f: impl Fn(usize) -> f64 + Copy,
) -> Option<[f64; 3]> {
    reached(rows, w).then(|| [0, 1, 2].map(f))
}

/// Whether `err` is outside `band` (NaN counts as outside).
fn out_of_band(err: f64, band: f64) -> bool {
    err.is_nan() || err > band
}

/// First time after which `err ≤ band` holds for every sample with t < `end`.
fn settle_time<F: Fn(&Sample) -> f64>(rows: &[Sample], end: f64, band: f64, err: F) -> Option<f64> {
    let within: Vec<&Sample> = rows.iter().filter(|r| r.t < end).collect();
    first_after_last(&within, |r| out_of_band(err(r), band))
}

/// The time of the first row after the last row where `bad` holds (the first row if it never
/// holds; `None` if it holds at the last row).
fn first_after_last(rows: &[&Sample], bad: impl Fn(&Sample) -> bool) -> Option<f64> {
    match rows.iter().rposition(|r| bad(r)) {
        None => rows.first().map(|r| r.t),
        Some(i) => rows.get(i + 1).map(|r| r.t),
    }
}

/// Delay τ in [0, max] (whole samples) minimising the RMS of est(t) − truth(t − τ) over `w`.
fn best_delay(
    rows: &[Sample],
    w: (f64, f64),
    h: f64,
    max: f64,
    est: impl Fn(&Sample) -> f64,
    truth: impl Fn(&Sample) -> f64,
) -> f64 {
    let Some(first) = rows.iter().position(|r| in_window(r.t, w)) else {
        return 0.0;
    };
    let last = rows
        .iter()
        .rposition(|r| in_window(r.t, w))
        .unwrap_or(first);
    let max_shift = ((max / h).round() as usize).min(first);
    let e: Vec<f64> = rows[first..=last].iter().map(est).collect();
    let tr: Vec<f64> = rows[first - max_shift..=last].iter().map(truth).collect();
    let mut best = (f64::INFINITY, 0usize);
    for shift in 0..=max_shift {
        // truth(t_i − shift·h) for i in the window is tr[i − first + max_shift − shift].
        let t = &tr[max_shift - shift..max_shift - shift + e.len()];
        let sse: f64 = e.iter().zip(t).map(|(a, b)| (a - b) * (a - b)).sum();
        if sse < best.0 {
            best = (sse, shift);
        }
    }
    best.1 as f64 * h
}

/// Compute every metric of `rows` (one run) with the references `ref_pos` = (x_d, y_d, z_d).
fn brute_force(rows: &[Sample], cfg: &MetricsConfig, ref_pos: [f64; 3], h: f64) -> Metrics {
    let end = rows.last().map_or(0.0, |r| r.t) + h;
    let win = Windows {
        approach: (cfg.approach_start, cfg.tracking_start),
        tracking: (cfg.tracking_start, cfg.stable_start),
        stable: (cfg.stable_start, end),
        stable_late: (cfg.stable_late_start, end),
    };
    let [xd, yd, zd] = ref_pos;
    let ex = |r: &Sample| (r.x - xd).abs();
    let ey = |r: &Sample| (r.y - yd).abs();
    let ez = |r: &Sample| (r.z - zd).abs();
    let e3 = |r: &Sample| {
        (maths::powi(r.x - xd, 2) + maths::powi(r.y - yd, 2) + maths::powi(r.z - zd, 2)).sqrt()
    };
    let eyz = |r: &Sample| (maths::powi(r.y - yd, 2) + maths::powi(r.z - zd, 2)).sqrt();
    let settle = cfg
        .settle_bands
        .iter()
        .map(|&band| SettleTimes {
            band,
            x: settle_time(rows, cfg.tracking_start, band, ex),
            y: settle_time(rows, cfg.tracking_start, band, ey),
            z: settle_time(rows, cfg.tracking_start, band, ez),
            xyz: settle_time(rows, cfg.tracking_start, band, e3),
        })
        .collect::<Vec<_>>();
    let l = cfg.arm_length;
    let rho_max = PerStage {
        approach: max_over(rows, win.approach, e3).map(|v| v / l),
        tracking: max_over(rows, win.tracking, eyz).map(|v| v / l),
        stable: max_over(rows, win.stable, eyz).map(|v| v / l),
        stable_late: max_over(rows, win.stable_late, eyz).map(|v| v / l),
    };

    let ferr = |r: &Sample| (r.F - r.F_d).abs();
    let force_rows: Vec<&Sample> = rows.iter().filter(|r| r.t >= cfg.tracking_start).collect();
    let force_settle = first_after_last(&force_rows, |r| {
        out_of_band(ferr(r), cfg.force_tolerance * r.F_d.abs())
    });
    let force = ForceMetrics {
        settle_time: force_settle,
        max_error_tracking: max_over(rows, win.tracking, ferr),
        max_error_stable: max_over(rows, win.stable, ferr),
        max_error_stable_late: max_over(rows, win.stable_late, ferr),
    };

    let y = |r: &Sample| r.y;
    let aa = max_over(rows, win.approach, ey);
    let at = max_over(rows, win.tracking, ey);
    let figure10_y = Figure10 {
        convergence: settle.first().and_then(|s| s.y),
        anti_interference: mean3(aa, at, max_over(rows, win.stable, ey)),
        anti_interference_late: mean3(aa, at, max_over(rows, win.stable_late, ey)),
        stability: mean3(
            half_peak_to_peak(rows, win.approach, y),
            half_peak_to_peak(rows, win.tracking, y),
            half_peak_to_peak(rows, win.stable, y),
        ),
        stability_late: mean3(
            half_peak_to_peak(rows, win.approach, y),
            half_peak_to_peak(rows, win.tracking, y),
            half_peak_to_peak(rows, win.stable_late, y),
        ),
    };

    type Pick = fn(&Sample) -> f64;
    let d_pairs: [(Pick, Pick); 3] = [
        (|r| r.Dhat_x_m, |r| r.Dx_m),
        (|r| r.Dhat_y_m, |r| r.Dy_m),
        (|r| r.Dhat_z_m, |r| r.Dz_m),
    ];
    let l_pairs: [(Pick, Pick); 3] = [
        (|r| r.Lhat_phi, |r| r.L_phi),
        (|r| r.Lhat_theta, |r| r.L_theta),
        (|r| r.Lhat_psi, |r| r.L_psi),
    ];
    let max_err = |pairs: &[(Pick, Pick); 3], w| {
        per_channel(rows, w, |i| {
            let (e, t) = pairs[i];
            max_over(rows, w, |r| (e(r) - t(r)).abs()).unwrap_or(0.0)
        })
    };
    let delay = |pairs: &[(Pick, Pick); 3]| {
        per_channel(rows, win.stable_late, |i| {
            let (e, t) = pairs[i];
            best_delay(rows, win.stable_late, h, cfg.max_delay, e, t)
        })
    };
    let observer = ObserverMetrics {
        max_error_d_stable: max_err(&d_pairs, win.stable),
        max_error_d_stable_late: max_err(&d_pairs, win.stable_late),
        max_error_l_stable: max_err(&l_pairs, win.stable),
        max_error_l_stable_late: max_err(&l_pairs, win.stable_late),
        delay_d: delay(&d_pairs),
        delay_l: delay(&l_pairs),
    };

    Metrics {
        settle,
        rho_max,
        force,
        figure10_y,
        observer,
        contact: amsim_controller::contact_metrics::compute(rows, cfg.contact_window),
    }
}

/// Compare the two on one scenario and law (Debug prints every f64 in its shortest
/// round-trip form, so equal text is equal bits, NaN and −0 included).
fn assert_same(sc: &Scenario, kind: ControllerKind) {
    let log = simulate(sc, kind);
    let ref_pos = sc.reference.at(0.0).pos;
    let want = brute_force(&log.rows, &sc.metrics, ref_pos, sc.simulation.h);
    let got = metrics::compute(&log.rows, &sc.metrics, ref_pos, sc.simulation.h);
    assert_eq!(format!("{got:?}"), format!("{want:?}"), "{}", kind.label());
    // The delays are real fits, not the empty-window default.
    assert!(
        got.observer.delay_d.unwrap().iter().any(|&d| d > 0.0),
        "{got:?}"
    );
}

#[test]
fn streaming_metrics_equal_the_brute_force_ones_on_the_paper_runs() {
    for kind in ControllerKind::ALL {
        assert_same(&Scenario::paper(), kind);
    }
}

#[test]
fn streaming_metrics_equal_the_brute_force_ones_on_the_wall_runs() {
    for kind in ControllerKind::ALL {
        assert_same(&Scenario::wall(), kind);
    }
}

#[test]
fn streaming_metrics_equal_the_brute_force_ones_on_short_and_diverged_runs() {
    // Windows never reached, a late window starting before max_delay worth of rows, and a run
    // that stops early.
    let short = |ov: &[&str]| {
        let ov: Vec<String> = ov.iter().map(|s| s.to_string()).collect();
        Scenario::parse(amsim_controller::scenario::PAPER_TOML, "paper", &ov).unwrap()
    };
    for sc in [
        short(&["simulation.duration=15"]),
        short(&["simulation.duration=30", "metrics.stable_late_start=0.2"]),
        short(&["simulation.duration=5", "plant.ix=1e-300"]),
    ] {
        let log = simulate(&sc, ControllerKind::PAPER);
        let ref_pos = sc.reference.at(0.0).pos;
        let want = brute_force(&log.rows, &sc.metrics, ref_pos, sc.simulation.h);
        let got = metrics::compute(&log.rows, &sc.metrics, ref_pos, sc.simulation.h);
        assert_eq!(format!("{got:?}"), format!("{want:?}"));
    }
}

/// An estimate that lags its truth by 137 samples plus noise-free sine: both find it.
#[test]
fn both_find_a_known_lag() {
    let h = 0.001;
    let rows: Vec<Sample> = (0..30_000)
        .map(|k| {
            let t = k as f64 * h;
            Sample {
                t,
                Dz_m: maths::sin(t),
                Dhat_z_m: maths::sin(t - 0.137),
                ..Default::default()
            }
        })
        .collect();
    let cfg = MetricsConfig::default();
    let got = metrics::compute(&rows, &cfg, [0.0; 3], h);
    let want = brute_force(&rows, &cfg, [0.0; 3], h);
    assert_eq!(
        got.observer.delay_d.unwrap()[2].to_bits(),
        want.observer.delay_d.unwrap()[2].to_bits()
    );
    assert!((got.observer.delay_d.unwrap()[2] - 0.137).abs() < 1.5e-3);
}
