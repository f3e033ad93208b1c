//! The FMUs in external tools, driven from the pinned Python venv (`scripts/python-env.sh`):
//! `fmpy validate` and `fmutool -check`; the Gauss-Seidel closed loop in fmpy's `FMU2Slave`,
//! bit-identical to the in-process run for every controller (all five in one Python process);
//! and libcosim's Jacobi master, bit-identical to the in-process loop with one sample of
//! measurement delay; Ecos (ecospy), in process and one process per FMU, bit-identical to the
//! in-process loop in Ecos's documented order of calls.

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
        .arg("fmus")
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

/// The in-process loop in the order Ecos's fixed-step master calls the FMUs
/// (`fmu/models/tests/py/ecospy_closed_loop.py` derives it from Ecos's sources): at sample
/// k ≥ 1 the plant integrates over [t_k, t_k+1) the command of sample k computed from the
/// measurement of t_{k−1} (read right after the controller's step, before the transfer),
/// while the controller commits sample k recomputed from the measurement of t_k (read after
/// the transfer), which is also what its outputs show and what its observer takes as the
/// applied command. Sample 0 sees t_0's measurement in both reads (initialization transfers
/// it first).
fn ecos_order_run(sc: &Scenario, kind: ControllerKind) -> Vec<Sample> {
    let mut plant = PlantStack::from_scenario(sc);
    let mut ctl = ControllerStack::from_scenario(sc, kind);
    let params = *plant.plant().params();
    let n = sc.intervals();
    let mut applied = Command::default();
    let mut prev = plant.measure(0);
    let mut rows = Vec::with_capacity(n as usize + 1);
    for k in 0..=n {
        let now = plant.measure(k);
        let truth = plant.truth(k);
        let late = (k > 0).then(|| {
            let base = ctl.snapshot();
            let seen = Measurement { t: now.t, ..prev };
            let out = ctl.sample(&seen, &applied);
            ctl.restore(&base);
            out.command
        });
        let out = ctl.sample(&now, &applied);
        rows.push(assemble_sample(&params, &now, &truth, &out));
        if k < n {
            plant
                .advance(k, &late.unwrap_or(out.command))
                .expect("the loop in Ecos's order diverged");
        }
        applied = out.command;
        prev = now;
    }
    rows
}

fn ecospy_run(mode: &str, steps: u64) {
    let dir = scratch(&format!("ecospy-{mode}"));
    let sc = Scenario::paper();
    let kind = ControllerKind::Cngftsm;
    write_csv(&dir.join("ecos_order.csv"), &ecos_order_run(&sc, kind));
    write_csv(&dir.join("zero_delay.csv"), &simulate(&sc, kind).rows);
    let script = repo_root().join("fmu/models/tests/py/ecospy_closed_loop.py");
    let out = run(Process::new(python())
        .arg(script)
        .arg(mode)
        .arg(fmu("amsim_controller"))
        .arg(fmu("amsim_plant"))
        .arg(dir.join("ecos_order.csv"))
        .arg(dir.join("zero_delay.csv"))
        .arg(kind.name())
        .arg(steps.to_string())
        .current_dir(&dir));
    assert!(
        out.contains("bit-identical to the in-process loop in Ecos's order"),
        "{out}"
    );
}

#[test]
fn ecospy_runs_the_pair_in_process_bit_identical_to_its_documented_order() {
    ecospy_run("local", Scenario::paper().intervals());
}

#[test]
fn ecospy_runs_each_fmu_in_its_own_process_bit_identical_to_its_documented_order() {
    // The whole run too: every sample crosses the two process boundaries.
    ecospy_run("proxy", Scenario::paper().intervals());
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

/// fmpy's SSP master (`simulate_ssp`, see `py/fmpy_ssp.py`) as an in-process loop: connectors
/// start at 0, every component steps before any value is transferred. Sample 0 and 1 see a
/// zero measurement, sample k ≥ 2 the state of t_{k−1}; the plant's first period gets U = 0,
/// period k ≥ 1 sample k's command. Row n is what fmpy records after its step n: the plant
/// state at t_{n+1} and the command of sample n + 1.
fn fmpy_ssp_run(sc: &Scenario, kind: ControllerKind, steps: u64) -> Vec<[f64; 16]> {
    let mut plant = PlantStack::from_scenario(sc);
    let mut ctl = ControllerStack::from_scenario(sc, kind);
    let mut applied = Command::default();
    let zero = amsim_plant::State([0.0; 12]);
    let mut prev = zero;
    let mut rows = Vec::new();
    let mut sample = |k: u64, seen: amsim_plant::State, applied: &mut Command| {
        let out = ctl.sample(
            &Measurement {
                t: k as f64 * sc.simulation.h,
                state: seen,
                force: 0.0,
            },
            applied,
        );
        *applied = out.command;
        out.command
    };
    let mut cmd = sample(0, zero, &mut applied);
    for n in 0..steps {
        let u = if n == 0 { Command::default() } else { cmd };
        let seen_next = if n == 0 { zero } else { prev };
        plant.advance(n, &u).expect("the fmpy-order loop diverged");
        let next = sample(n + 1, seen_next, &mut applied);
        let x = plant.measure(n + 1).state;
        let mut row = [0.0; 16];
        row[..12].copy_from_slice(&x.0);
        row[12..].copy_from_slice(&next.u);
        rows.push(row);
        prev = x;
        cmd = next;
    }
    rows
}

#[test]
fn fmpy_runs_the_ssp_in_its_documented_transfer_order() {
    let dir = scratch("fmpy-ssp");
    let sc = Scenario::paper();
    let stop = 10.0;
    let rows = fmpy_ssp_run(&sc, ControllerKind::Cngftsm, 10_000);
    let mut s = amsim_plant::STATE_NAMES.join(",");
    s.push_str(",U1,U2,U3,U4\n");
    for r in &rows {
        let v: Vec<String> = r.iter().map(|x| format!("{x:?}")).collect();
        s.push_str(&v.join(","));
        s.push('\n');
    }
    std::fs::write(dir.join("expected.csv"), s).unwrap();
    let ssp = support::fmu_dir().join("amsim_closed_loop.ssp");
    let script = repo_root().join("fmu/models/tests/py/fmpy_ssp.py");
    let out = run(Process::new(python())
        .arg(script)
        .arg(&ssp)
        .arg(dir.join("expected.csv"))
        .arg(format!("{stop}")));
    assert!(out.contains("3 passed, 0 failed"), "{out}");
}

#[test]
fn libcosim_runs_the_system_files_with_exactly_one_sample_of_delay() {
    let dir = scratch("libcosim-system");
    let sc = Scenario::paper();
    let kind = ControllerKind::Cngftsm;
    write_csv(&dir.join("delayed.csv"), &delayed_run(&sc, kind));
    write_csv(&dir.join("zero_delay.csv"), &simulate(&sc, kind).rows);
    let script = repo_root().join("fmu/models/tests/py/libcosim_closed_loop.py");
    for (mode, file) in [
        ("ssp", "amsim_closed_loop.ssp"),
        ("osp", "OspSystemStructure.xml"),
    ] {
        let out = run(Process::new(python())
            .arg(&script)
            .arg(mode)
            .arg(support::fmu_dir().join(file))
            .arg(dir.join("delayed.csv"))
            .arg(dir.join("zero_delay.csv"))
            .arg(kind.name()));
        assert!(
            out.contains("bit-identical to the in-process loop with one sample"),
            "{mode}: {out}"
        );
    }
}

/// Each FMU alone in `fmpy.simulate_fmu` with fmpy's default step (0.064 s on 50 s), a 0.1 s
/// step and a stop time that is not a multiple of h: all complete, and every grid point equals
/// the 1 ms run bit for bit (`py/fmpy_alone.py`).
#[test]
fn fmpy_simulates_each_fmu_alone_with_its_default_step() {
    let script = repo_root().join("fmu/models/tests/py/fmpy_alone.py");
    let out = run(Process::new(python())
        .arg(script)
        .arg(fmu("amsim_controller"))
        .arg(fmu("amsim_plant")));
    assert!(out.contains("2 passed, 0 failed"), "{out}");
    assert!(out.contains("(first 0.064 s"), "{out}");
}

/// `examples/replay_controller.py` on a 50 s CSV of the paper run (written as `amsim simulate`
/// writes it): the set → read → step order gives back every command bit for bit; the generic
/// set → step → read order does not (the one-sample shift docs/fmu.md describes).
#[test]
fn the_replay_example_reproduces_a_recorded_run_bit_for_bit() {
    let dir = scratch("replay");
    let sc = Scenario::paper();
    let log = simulate(&sc, ControllerKind::Cngftsm);
    assert_eq!(log.rows.len(), 50_001);
    write_csv(&dir.join("cngftsm.csv"), &log.rows);
    let out = run(Process::new(python())
        .arg(repo_root().join("examples/replay_controller.py"))
        .arg("--csv")
        .arg(dir.join("cngftsm.csv"))
        .arg("--fmu")
        .arg(fmu("amsim_controller"))
        .args(["--order", "both", "--check"]));
    assert!(
        out.contains("set-read-step: 50001 of 50001 rows bit-identical"),
        "{out}"
    );
    assert!(out.contains("1 passed, 0 failed"), "{out}");
    let shifted = out
        .lines()
        .find(|l| l.starts_with("set-step-read:"))
        .unwrap_or_else(|| panic!("{out}"));
    let same: usize = shifted.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert!(same < 100, "the shifted order matched {same} rows: {out}");
}
