use amsim_controller::{simulate, ControllerKind, Scenario};
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let sc = Scenario::parse(amsim_controller::scenario::WALL_TOML, "wall", &args).unwrap();
    for kind in ControllerKind::ALL {
        let log = simulate(&sc, kind);
        if let Some(d) = &log.divergence { println!("{kind}: {d}"); continue; }
        let mut em = 0.0f64; let mut ef = 0.0f64; let mut ec = 0.0f64;
        let mut first_touch = None;
        for r in &log.rows {
            if first_touch.is_none() && r.F_contact > 0.0 { first_touch = Some(r.t); }
            if r.t >= 18.0 && r.t < 31.99 {
                em = em.max((r.F_meas - r.F_d).abs());
                ef = ef.max((r.F - r.F_d).abs());
                ec = ec.max((r.F_contact - r.F_d).abs());
            }
        }
        let at = |t: f64| log.rows[(t / 0.001) as usize];
        let r = at(25.0);
        println!("{kind}: touch {:?} max|Fmeas-Fd| {em:.4} max|F-Fd| {ef:.4} max|Fc-Fd| {ec:.4}  @25: x {:.4} y {:.4} z {:.4} th {:.4} Fc {:.4} F {:.4}  @39 x {:.3} Fc {:.3}", first_touch, r.x, r.y, r.z, r.theta, r.F_contact, r.F, at(39.0).x, at(39.0).F_contact);
    }
}
