//! The FMU importer end to end (docs/fmu-import.md): amsim's own FMUs flown by
//! `amsim simulate --controller-fmu` / `--plant-fmu` give CSVs byte-identical to the native
//! runs; `compare --controller-fmu` adds one row; a PD law exported by pythonfmu (a different
//! exporter) flies, its commands those of the law applied to the logged state; bad FMUs and bad
//! wiring are refused with their messages before anything runs, and an FMU failing mid-run is
//! reported naming it and the call.

mod common;

use amsim_plant::maths::cos;
use common::fmus::{fmu, pythonfmu_pd, rewrite_zip};
use common::{amsim, temp_dir, Scratch};
use std::path::{Path, PathBuf};
use std::process::Output;

fn run(dir: &Path, args: &[&str]) -> Output {
    amsim(dir, args)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn ok(o: &Output, what: &str) {
    assert!(o.status.success(), "{what}: {}", stderr(o));
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `simulate` with `extra` args into `dir/out`, returning the bytes of `csv`.
fn simulate_csv(dir: &Path, out: &str, extra: &[&str], csv: &str) -> Vec<u8> {
    let mut args = vec!["simulate", "-o", out];
    args.extend_from_slice(extra);
    let o = run(dir, &args);
    ok(&o, &format!("simulate {extra:?}"));
    std::fs::read(dir.join(out).join(csv)).unwrap()
}

#[test]
fn our_controller_fmu_gives_the_native_csv_byte_for_byte_for_every_law() {
    let dir = temp_dir("fmu-import", "controller");
    let ctl = fmu("amsim_controller");
    // CNGFTSM past the switch to force mode at 10 s; the baselines over 3 s.
    for (law, duration) in [
        ("cngftsm", "12"),
        ("gftsm", "3"),
        ("cnsm", "3"),
        ("cpid", "3"),
        ("ibc", "3"),
    ] {
        let d = format!("simulation.duration={duration}");
        let native = simulate_csv(
            &dir,
            &format!("n_{law}"),
            &["-c", law, "--set", &d],
            &format!("{law}.csv"),
        );
        let param = format!("controller={law}");
        let imported = simulate_csv(
            &dir,
            &format!("f_{law}"),
            &[
                "--controller-fmu",
                path(&ctl),
                "--fmu-param",
                &param,
                "--set",
                &d,
            ],
            "amsim_controller.csv",
        );
        let rows = native.iter().filter(|&&b| b == b'\n').count();
        assert_eq!(
            rows as f64,
            1.0 + duration.parse::<f64>().unwrap() * 1000.0 + 1.0
        );
        assert!(
            native == imported,
            "{law}: the controller FMU's CSV differs from the native one"
        );
    }
    // The wall scenario (a real contact surface, its own references and wind): the scenario's
    // keys reach the FMU's parameters and its references come from amsim's inputs.
    let d = "simulation.duration=11";
    let native = simulate_csv(&dir, "n_wall", &["-s", "wall", "--set", d], "cngftsm.csv");
    let imported = simulate_csv(
        &dir,
        "f_wall",
        &["-s", "wall", "--controller-fmu", path(&ctl), "--set", d],
        "amsim_controller.csv",
    );
    assert!(
        native == imported,
        "wall: the controller FMU's CSV differs from the native one"
    );
}

#[test]
fn our_plant_fmu_gives_the_native_csv_byte_for_byte() {
    let dir = temp_dir("fmu-import", "plant");
    let plant = fmu("amsim_plant");
    let d = "simulation.duration=12";
    let native = simulate_csv(&dir, "n", &["-c", "cngftsm", "--set", d], "cngftsm.csv");
    let imported = simulate_csv(
        &dir,
        "f",
        &["-c", "cngftsm", "--plant-fmu", path(&plant), "--set", d],
        "cngftsm.csv",
    );
    assert!(
        native == imported,
        "the plant FMU's CSV differs from the native one"
    );
    // Both FMUs at once: FMU against FMU, still the same bytes.
    let both = simulate_csv(
        &dir,
        "b",
        &[
            "--controller-fmu",
            path(&fmu("amsim_controller")),
            "--plant-fmu",
            path(&plant),
            "--set",
            d,
        ],
        "amsim_controller.csv",
    );
    assert!(
        native == both,
        "the FMU-against-FMU CSV differs from the native one"
    );
}

#[test]
fn compare_adds_the_controller_fmu_as_one_more_row_labelled_by_its_model_name() {
    let dir = temp_dir("fmu-import", "compare");
    let ctl = fmu("amsim_controller");
    let o = run(
        &dir,
        &[
            "compare",
            "-o",
            "c",
            "--controller-fmu",
            path(&ctl),
            "--set",
            "simulation.duration=2",
        ],
    );
    ok(&o, "compare --controller-fmu");
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("amsim_controller"), "{table}");
    let metrics: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("c/metrics.json")).unwrap()).unwrap();
    let ctrls = metrics["controllers"].as_object().unwrap();
    assert_eq!(ctrls.len(), 6, "{ctrls:?}");
    assert_eq!(ctrls["amsim_controller"]["label"], "amsim_controller");
    // The FMU runs CNGFTSM by default: its metrics are CNGFTSM's.
    assert_eq!(
        ctrls["amsim_controller"]["metrics"],
        ctrls["cngftsm"]["metrics"]
    );
    assert_eq!(
        std::fs::read(dir.join("c/amsim_controller.csv")).unwrap(),
        std::fs::read(dir.join("c/cngftsm.csv")).unwrap()
    );
}

/// The PD law of tests/fmu_py/pd_controller.py, in Rust, for the expectation.
fn pd(row: &[f64], col: &dyn Fn(&str) -> usize, kp_pos: f64) -> [f64; 4] {
    let (m, g, ix, iy, iz, l) = (1.8, 9.8, 0.1535, 0.1535, 0.307, 0.25);
    let v = |n: &str| row[col(n)];
    let (kd_pos, kp_att, kd_att) = (4.0, 100.0, 20.0);
    // The paper's references: (0, 1, 1), yaw 0.
    let ax = kp_pos * (0.0 - v("x")) - kd_pos * v("vx");
    let ay = kp_pos * (1.0 - v("y")) - kd_pos * v("vy");
    let az = kp_pos * (1.0 - v("z")) - kd_pos * v("vz");
    let theta_d = (ax / g).clamp(-0.8, 0.8);
    let phi_d = (-ay / g).clamp(-0.8, 0.8);
    [
        m * (g + az) / (cos(v("phi")) * cos(v("theta"))),
        ix / l * (kp_att * (phi_d - v("phi")) - kd_att * v("p")),
        iy / l * (kp_att * (theta_d - v("theta")) - kd_att * v("q")),
        iz / l * (kp_att * (0.0 - v("psi")) - kd_att * v("r")),
    ]
}

#[test]
fn a_pd_law_exported_by_pythonfmu_flies_in_simulate() {
    let dir = temp_dir("fmu-import", "pythonfmu");
    let pd_fmu = pythonfmu_pd(&dir);
    // The paper's take-off without its wind (a PD law has no disturbance rejection).
    let mut args: Vec<String> = [
        "simulate",
        "-o",
        "p",
        "--controller-fmu",
        path(&pd_fmu),
        "--fmu-param",
        "kp_pos=6",
        "--set",
        "simulation.duration=3",
    ]
    .map(String::from)
    .to_vec();
    for c in ["x", "y", "z", "phi", "theta", "psi"] {
        args.extend(["--set".to_string(), format!("disturbance.{c}=[]")]);
    }
    let o = run(&dir, &args.iter().map(String::as_str).collect::<Vec<_>>());
    ok(&o, "simulate with the pythonfmu PD law");
    let text = std::fs::read_to_string(dir.join("p/PdController.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|c| c.parse::<f64>().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 3001);
    // Every command is the PD law of that row's (noise-free) state with kp_pos = 6 as set:
    // the wiring by name, the parameter and the direct feedthrough of the master's order.
    for (k, row) in rows.iter().enumerate() {
        let want = pd(row, &col, 6.0);
        for (i, w) in want.iter().enumerate() {
            let got = row[col(&format!("U{}", i + 1))];
            assert!(
                (got - w).abs() <= 1e-9 * (1.0 + w.abs()),
                "row {k} U{}: {got} vs {w}",
                i + 1
            );
        }
    }
    // It flies: at (0, 1, 1) within 1 cm after 3 s.
    let last = rows.last().unwrap();
    for (c, want) in [("x", 0.0), ("y", 1.0), ("z", 1.0)] {
        assert!((last[col(c)] - want).abs() < 0.01, "{c} = {}", last[col(c)]);
    }
    // Diagnostics it does not give are NaN, not made up.
    assert!(last[col("s_x")].is_nan());
    // It has no estimator: amsim's observer runs beside it, and its estimates of the
    // (wind-free) disturbance are logged, the true ones being zero.
    for c in ["Dhat_x_m", "Dhat_y_m", "Dhat_z_m"] {
        assert!(last[col(c)].abs() < 0.05, "{c} = {}", last[col(c)]);
    }
}

/// A copy of our controller FMU with `edit` applied to its entries.
fn edited(
    dir: &Scratch,
    name: &str,
    edit: impl FnMut(&str, Vec<u8>) -> Option<(String, Vec<u8>)>,
) -> PathBuf {
    let dst = dir.join(name);
    rewrite_zip(&fmu("amsim_controller"), &dst, edit);
    dst
}

fn refused(dir: &Path, fmu_path: &Path, role: &str) -> String {
    let flag = format!("--{role}-fmu");
    let o = run(
        dir,
        &[
            "simulate",
            "-o",
            "bad",
            &flag,
            path(fmu_path),
            "--set",
            "simulation.duration=1",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        !dir.join("bad").join("metrics.json").exists(),
        "nothing runs"
    );
    stderr(&o)
}

fn with_description(dir: &Scratch, name: &str, f: impl Fn(String) -> String) -> PathBuf {
    edited(dir, name, |n, b| {
        if n == "modelDescription.xml" {
            Some((n.into(), f(String::from_utf8(b).unwrap()).into_bytes()))
        } else {
            Some((n.into(), b))
        }
    })
}

#[test]
fn bad_fmus_are_refused_with_what_is_wrong() {
    let dir = temp_dir("fmu-import", "bad");
    // Not a zip at all, and a zip without a model description.
    std::fs::write(dir.join("text.fmu"), "hello").unwrap();
    let e = refused(&dir, &dir.join("text.fmu"), "controller");
    assert!(e.contains("is not an FMU: not a zip archive"), "{e}");
    let plain = edited(&dir, "plain.fmu", |n, b| {
        (n != "modelDescription.xml").then(|| (n.into(), b))
    });
    let e = refused(&dir, &plain, "controller");
    assert!(
        e.contains("is not an FMU: the archive has no modelDescription.xml"),
        "{e}"
    );
    // No linux64 binary.
    let nobin = edited(&dir, "nobin.fmu", |n, b| {
        Some((
            n.replace("binaries/linux64/", "binaries/win64/")
                .replace(".so", ".dll"),
            b,
        ))
    });
    let e = refused(&dir, &nobin, "controller");
    assert!(
        e.contains("has no binary for linux64 (expected binaries/linux64/amsim_controller.so; the archive has binaries/{win64})"),
        "{e}"
    );
    // FMI 1.0 and 3.0.
    for v in ["1.0", "3.0"] {
        let f = with_description(&dir, &format!("v{v}.fmu"), |x| {
            x.replace("fmiVersion=\"2.0\"", &format!("fmiVersion=\"{v}\""))
        });
        let e = refused(&dir, &f, "controller");
        assert!(
            e.contains(&format!(
                "FMI {v} FMUs are not supported (the importer supports FMI 2.0 Co-Simulation only)"
            )),
            "{e}"
        );
    }
    // Model Exchange only.
    let me = with_description(&dir, "me.fmu", |x| {
        x.replace("<CoSimulation", "<ModelExchange")
            .replace("</CoSimulation>", "</ModelExchange>")
    });
    let e = refused(&dir, &me, "controller");
    assert!(
        e.contains("FMU `amsim_controller` is Model Exchange only"),
        "{e}"
    );
    // fmi2Instantiate returns NULL (a GUID the library does not know); the FMU's own log
    // message is quoted.
    let guid = with_description(&dir, "guid.fmu", |x| {
        let i = x.find("guid=\"").unwrap() + 6;
        format!("{}0{}", &x[..i], &x[i + 1..])
    });
    let o = run(
        &dir,
        &[
            "simulate",
            "-o",
            "g",
            "--controller-fmu",
            path(&guid),
            "--set",
            "simulation.duration=1",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains(
            "FMU `amsim_controller`: fmi2Instantiate returned NULL: fmi2Instantiate: GUID mismatch"
        ),
        "{e}"
    );
}

#[test]
fn wiring_problems_are_listed_together_before_anything_runs() {
    let dir = temp_dir("fmu-import", "wiring");
    // The controller FMU offered as the plant: its inputs are not the command and it has none
    // of the state outputs.
    let e = refused(&dir, &fmu("amsim_controller"), "plant");
    assert!(e.contains("FMU `amsim_controller` cannot be used ("), "{e}");
    assert!(
        e.contains("input `x` (Real) is not connected: no signal `x` (signals: U1, U2, U3, U4)"),
        "{e}"
    );
    assert!(
        e.contains("input `force_mode` (Boolean) is not connected"),
        "{e}"
    );
    assert!(
        e.contains("`theta` is an input, not an output (`theta` must come from an output)"),
        "{e}"
    );
    // Bad maps and parameters are in the same message.
    let o = run(
        &dir,
        &[
            "simulate",
            "-o",
            "w",
            "--controller-fmu",
            path(&fmu("amsim_controller")),
            "--map",
            "nothing=U1",
            "--map",
            "x=elsewhere",
            "--fmu-param",
            "controller.nope=1",
            "--fmu-param",
            "fmu.max_samples_per_step=many",
        ],
    );
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    for want in [
        "--map nothing=U1: the FMU has no variable `nothing`",
        "--map x=elsewhere: `elsewhere` is not a signal of this run",
        "input `x` (Real) is not connected: no signal `elsewhere`",
        "--fmu-param controller.nope=1: the FMU has no variable `controller.nope`",
        "--fmu-param fmu.max_samples_per_step=many: `many` is not a valid Integer value",
    ] {
        assert!(e.contains(want), "missing `{want}` in {e}");
    }
    assert!(!dir.join("w").exists(), "nothing ran");
}

#[test]
fn an_fmu_that_fails_in_a_step_is_reported_naming_it_and_the_call() {
    let dir = temp_dir("fmu-import", "fails");
    // An absurd roll inertia in the plant FMU: its state turns non-finite in the first steps
    // and it refuses the step.
    let o = run(
        &dir,
        &[
            "simulate",
            "-o",
            "f",
            "--plant-fmu",
            path(&fmu("amsim_plant")),
            "--fmu-param",
            "plant.ix=1e-300",
            "--set",
            "simulation.duration=1",
        ],
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("FMU `amsim_plant`: fmi2DoStep(t = "), "{e}");
    assert!(e.contains("; the rows up to then are written"), "{e}");
    assert!(dir.join("f/cngftsm.csv").is_file());
}

#[test]
fn an_fmu_that_aborts_in_a_step_is_reported_naming_it_and_the_call() {
    let dir = temp_dir("fmu-import", "abort");
    let fmu_path = common::fmus::c_controller_fmu(&dir, "aborter", "abort();");
    // The crashed process cannot remove its unpacked FMU: let it unpack into the scratch
    // directory, which the test removes.
    let tmp = dir.to_str().unwrap().to_string();
    let o = common::amsim_env(
        &dir,
        &[
            "simulate",
            "-o",
            "a",
            "--controller-fmu",
            path(&fmu_path),
            "--set",
            "simulation.duration=1",
        ],
        &[("TMPDIR", tmp.as_str())],
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("error: FMU `aborter` crashed in fmi2DoStep (SIGABRT); the run is lost"),
        "{e}"
    );
}
