//! The paper's qualitative results on the default scenario, checked against analytic
//! expectations derived from MODEL.md (not against numbers amsim itself produced).

use amsim_controller::metrics::{compute, Metrics};
use amsim_controller::{simulate, ControllerKind, RunLog, Sample, Scenario};
use amsim_plant::maths;

fn run(kind: ControllerKind) -> (RunLog, Metrics) {
    let sc = Scenario::paper();
    let log = simulate(&sc, kind);
    assert!(
        log.divergence.is_none(),
        "{kind} diverged: {:?}",
        log.divergence
    );
    assert_eq!(log.rows.len(), 50_001);
    let m = compute(&log.rows, &sc.metrics, [0.0, 1.0, 1.0], sc.simulation.h);
    (log, m)
}

fn at(rows: &[Sample], t: f64) -> &Sample {
    &rows[(t / 0.001).round() as usize]
}

/// CNGFTSM keeps ρ ≤ 0.1 through the approach stage once settled (window 3–10 s), and keeps
/// the contact force within ±5 % of F_d from early in the ramp (F_d rises from 0 at 10 s) to
/// the end of the run.
#[test]
fn cngftsm_meets_the_position_and_force_requirements() {
    let (_, m) = run(ControllerKind::Cngftsm);
    let reached = "the 50 s run reaches every window";
    let rho = m.rho_max;
    let (approach, tracking, stable_late) = (
        rho.approach.expect(reached),
        rho.tracking.expect(reached),
        rho.stable_late.expect(reached),
    );
    assert!(approach <= 0.1, "rho in approach: {approach}");
    assert!(tracking <= 0.1, "rho in tracking: {tracking}");
    assert!(stable_late <= 0.1, "rho 21-50 s: {stable_late}");
    let settle = m.force.settle_time.expect("force settles");
    assert!(settle < 11.0, "force within ±5 % only from {settle} s");
}

/// GFTSM has no observer: at rest on the sliding surface the reaching law balances the
/// disturbance, (γ + λ/ε) s = D/m (linear saturation region, |s| < ε), and the surface
/// s = α e + (1/β)|e|^(p/q) sgn e then fixes the steady error e*. Solve it by Newton and compare
/// with the simulated offsets at the end of the approach stage (D/m = 6 on every channel).
#[test]
fn gftsm_steady_offset_is_what_the_saturated_reaching_law_predicts() {
    let sc = Scenario::paper();
    let g = sc.cngftsm.position;
    let s_star = 6.0 / (g.gamma + g.lambda / g.epsilon);
    assert!(s_star.abs() < g.epsilon, "inside the boundary layer");
    let a = f64::from(g.p) / f64::from(g.q);
    let mut e: f64 = s_star / g.alpha;
    for _ in 0..50 {
        let f = g.alpha * e + maths::powf(e, a) / g.beta - s_star;
        let df = g.alpha + a * maths::powf(e, a - 1.0) / g.beta;
        e -= f / df;
    }
    let (log, _) = run(ControllerKind::Gftsm);
    let r = at(&log.rows, 9.5);
    for (name, err) in [("x", r.x - 0.0), ("y", r.y - 1.0), ("z", r.z - 1.0)] {
        assert!(
            (err - e).abs() < 2e-3 * e,
            "{name}: simulated {err}, predicted {e}"
        );
    }
    // The composite law with the ESO removes the offset.
    let (cn, _) = run(ControllerKind::Cngftsm);
    let r = at(&cn.rows, 9.5);
    assert!((r.y - 1.0).abs() < 1e-6 && (r.z - 1.0).abs() < 1e-6);
}

/// The position-ESO error for a disturbance D/m has the transfer function
/// E(s)/D(s) = −s(s − η1)/(s² − η1 s − η2). In the stable stage D/m = −6 − 2 sin t, so the
/// steady error is a sinusoid of amplitude 2·|G(j)| = 0.10025 m/s² — just above the paper's
/// 0.1 m/s² bound. The simulated maximum over 21–50 s must match that analytic amplitude
/// within 1 % (ZOH discretisation at h = 1 ms and the decaying transient of the 20 s jump).
#[test]
fn eso_error_in_the_stable_stage_matches_the_analytic_bound() {
    let sc = Scenario::paper();
    let (eta1, eta2) = (sc.observer.eta1, sc.observer.eta2);
    // G(jω) at ω = 1: numerator −jω(jω − η1), denominator (jω)² − η1 jω − η2.
    let (w, amp) = (1.0_f64, 2.0);
    let num = w * (w * w + eta1 * eta1).sqrt(); // |jω (jω − η1)| = ω·|jω − η1|
    let den = (maths::powi(-w * w - eta2, 2) + maths::powi(eta1 * w, 2)).sqrt();
    let analytic = amp * num / den;
    assert!((analytic - 0.10025).abs() < 1e-4, "{analytic}");
    let (_, m) = run(ControllerKind::Cngftsm);
    let measured = m.observer.max_error_d_stable_late.expect("reached")[2];
    assert!(
        measured <= analytic * 1.01 && measured >= analytic * 0.98,
        "ESO z error {measured} vs analytic {analytic}"
    );
    // And its delay is well within the paper's 0.2 s.
    let delay = m.observer.delay_d.expect("reached")[2];
    assert!(delay < 0.2, "{delay}");
}

/// Figure 10 ranks CNGFTSM first on convergence, anti-interference and stability of y.
#[test]
fn cngftsm_ranks_first_on_the_figure_10_indices() {
    let cn = &run(ControllerKind::Cngftsm).1.figure10_y;
    let others: Vec<(ControllerKind, Metrics)> = ControllerKind::ALL
        .into_iter()
        .filter(|&k| k != ControllerKind::Cngftsm)
        .map(|k| (k, run(k).1))
        .collect();
    assert_eq!(others.len(), ControllerKind::ALL.len() - 1);
    for (k, m) in &others {
        let f = &m.figure10_y;
        if let Some(c) = f.convergence {
            assert!(cn.convergence.unwrap() < c, "{k} converges faster");
        }
        assert!(
            cn.anti_interference < f.anti_interference,
            "{k} anti-interference"
        );
        assert!(cn.stability < f.stability, "{k} stability");
    }
}

/// Two runs of the same scenario give the same bits (the loop is deterministic).
#[test]
fn runs_are_bit_reproducible() {
    let mut sc = Scenario::paper();
    sc.simulation.duration = 12.0;
    let a = simulate(&sc, ControllerKind::Cnsm);
    let b = simulate(&sc, ControllerKind::Cnsm);
    assert_eq!(a.rows.len(), b.rows.len());
    for (x, y) in a.rows.iter().zip(&b.rows) {
        assert!(x
            .values()
            .iter()
            .zip(y.values().iter())
            .all(|(p, q)| p.to_bits() == q.to_bits()));
    }
}
