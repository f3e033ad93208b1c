use amsim_controller::*;
fn main() {
    let sc = Scenario::paper();
    for k in ControllerKind::ALL {
        let t0 = std::time::Instant::now();
        let log = simulate(&sc, k);
        let el = t0.elapsed();
        let m = metrics::compute(&log.rows, &sc.metrics, [0.0, 1.0, 1.0], sc.simulation.h);
        let last = log.rows.last().unwrap();
        println!(
            "{k}: {:?} rows={} div={:?} guard={} last y={} z={} x={} F={}",
            el,
            log.rows.len(),
            log.divergence,
            log.tilt_guard_hits,
            last.y,
            last.z,
            last.x,
            last.F
        );
        println!("  {}", serde_json_like(&m));
        let r = &log.rows[9500];
        println!("  t=9.5 y={} z={} x={}", r.y, r.z, r.x);
    }
}
fn serde_json_like(m: &metrics::Metrics) -> String {
    format!("{:?}", m)
}
