//! The FMUs in external tools, driven from the pinned Python venv (`scripts/python-env.sh`):
//! `fmpy validate` and `fmutool -check`; the Gauss-Seidel closed loop in fmpy's `FMU2Slave`,
//! bit-identical to the in-process run for every controller (all five in one Python process);
//! and libcosim's Jacobi master, bit-identical to the in-process loop with one sample of
//! measurement delay.

mod support;

use amsim_controller::closed_loop::{assemble_sample, ControllerStack, PlantStack};
use amsim_controller::sample::Sample;
use amsim_controller::signals::{Command, Measurement};
use amsim_controller::{simulate, ControllerKind, Scenario, COLUMNS};
use std::path::Path;
use std::process::Command as Process;
use support::{fmu, python, repo_root, scratch};

fn write_csv(path: &Path, rows: &[Sample]) {
    let mut s = COLUMNS.join(",");
    s.push('\n');
    for r in rows {
        let v: Vec<String> = r.values().iter().map(|x| format!("{x}")).collect();
        s.push_str(&v.join(","));
        s.push('\n');
    }
    std::fs::write(path, s).unwrap();
}

fn run(cmd: &mut Process) -> String {
    let out = cmd.output().expect("starting the Python tool");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    println!("{text}");
    assert!(
        out.status.success(),
        "{cmd:?} failed ({}):\n{text}",
        out.status
    );
    text
}

fn venv_tool(name: &str) -> std::path::PathBuf {
    python().parent().unwrap().join(name)
}

#[test]
fn fmpy_validate_and_fmutool_check_pass_on_every_fmu() {
    for name in amsim_fmu_models::MODELS.iter().map(|m| m.identifier) {
        let out = run(Process::new(venv_tool("fmpy"))
            .arg("validate")
            .arg(fmu(name)));
        assert!(out.contains("No problems found"), "{name}: {out}");
        let out = run(Process::new(venv_tool("fmutool"))
            .arg("-input")
            .arg(fmu(name))
            .arg("-check"));
        assert!(out.contains("compliant with FMI-2.0"), "{name}: {out}");
        assert!(out.contains("No semantic error"), "{name}: {out}");
        assert!(!out.contains("ERROR"), "{name}: {out}");
    }
}

#[test]
fn fmpy_gauss_seidel_loop_is_bit_identical_for_every_controller() {
    let dir = scratch("fmpy-reference");
    let sc = Scenario::paper();
    for kind in ControllerKind::ALL {
        let log = simulate(&sc, kind);
        assert!(log.divergence.is_none());
        write_csv(&dir.join(format!("{kind}.csv")), &log.rows);
    }
    let script = repo_root().join("fmu/models/tests/py/fmpy_closed_loop.py");
    let out = run(Process::new(python())
        .arg(script)
        .arg(fmu("amsim_controller"))
        .arg(fmu("amsim_plant"))
        .arg(&dir)
        .args(ControllerKind::ALL.map(|k| k.name())));
    assert!(out.contains("5 passed, 0 failed"), "{out}");
}

/// The in-process loop with one sample of measurement delay: sample k is computed from the
/// plant state of t_{k−1} (t_0's at k = 0) with time t_k. The logged state columns are the
/// plant's own state at t_k.
fn delayed_run(sc: &Scenario, kind: ControllerKind) -> Vec<Sample> {
    let mut plant = PlantStack::from_scenario(sc);
    let mut ctl = ControllerStack::from_scenario(sc, kind);
    let params = *plant.plant().params();
    let n = sc.intervals();
    let mut applied = Command::default();
    let mut prev = plant.measure(0).state;
    let mut rows = Vec::with_capacity(n as usize + 1);
    for k in 0..=n {
        let now = plant.measure(k);
        let seen = Measurement {
            t: now.t,
            state: if k == 0 { now.state } else { prev },
            force: 0.0,
        };
        let truth = plant.truth(k);
        let out = ctl.sample(&seen, &applied);
        rows.push(assemble_sample(&params, &now, &truth, &out));
        if k < n {
            plant
                .advance(k, &out.command)
                .expect("delayed loop diverged");
        }
        applied = out.command;
        prev = now.state;
    }
    rows
}

#[test]
fn libcosim_runs_the_pair_with_exactly_one_sample_of_delay() {
    let dir = scratch("libcosim-reference");
    let sc = Scenario::paper();
    let kind = ControllerKind::Cngftsm;
    write_csv(&dir.join("delayed.csv"), &delayed_run(&sc, kind));
    write_csv(&dir.join("zero_delay.csv"), &simulate(&sc, kind).rows);
    let script = repo_root().join("fmu/models/tests/py/libcosim_closed_loop.py");
    let out = run(Process::new(python())
        .arg(script)
        .arg(fmu("amsim_controller"))
        .arg(fmu("amsim_plant"))
        .arg(dir.join("delayed.csv"))
        .arg(dir.join("zero_delay.csv"))
        .arg(kind.name()));
    assert!(
        out.contains("bit-identical to the in-process loop with one sample"),
        "{out}"
    );
}

/// fmpy's own master (`simulate_fmu`, default settings) on a diverging plant: the step returns
/// fmi2Discard, fmpy asks fmi2Terminated, records the outputs at the last successful time and
/// stops instead of raising. That time and the state there are the in-process plant's last
/// finite period under the same constant command.
#[test]
fn fmpy_stops_a_diverging_plant_at_its_last_successful_time() {
    let script = repo_root().join("fmu/models/tests/py/fmpy_discard.py");
    let out = run(Process::new(python()).arg(script).arg(fmu("amsim_plant")));
    let value = |prefix: &str| -> &str {
        out.lines()
            .find_map(|l| l.strip_prefix(prefix))
            .unwrap_or_else(|| panic!("no {prefix:?} in {out}"))
    };
    let t: f64 = value("stopped at t = ")
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let state: Vec<f64> = value("state ")
        .split_whitespace()
        .map(|kv| kv.split_once('=').unwrap().1.parse().unwrap())
        .collect();

    let paper = Scenario::paper().to_toml();
    let sc = Scenario::parse(&paper, "paper", &["plant.ix=1e-6".to_string()]).unwrap();
    let mut plant = PlantStack::from_scenario(&sc);
    let cmd = Command {
        u: [17.64, 0.1, 0.0, 0.0],
        virt: [0.0; 3],
    };
    let mut k = 0;
    let mut last_finite = *plant.plant().state();
    while plant.advance(k, &cmd).is_ok() {
        last_finite = *plant.plant().state();
        k += 1;
        assert!(k < 1000, "the in-process plant did not diverge");
    }
    assert_eq!(t, plant.time(k), "{out}");
    let want: Vec<u64> = last_finite.0.iter().map(|v| v.to_bits()).collect();
    let got: Vec<u64> = state.iter().map(|v| v.to_bits()).collect();
    assert_eq!(got, want, "{out}");
}
