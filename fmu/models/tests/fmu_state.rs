//! FMU state through the real libraries (`fmi` crate): get/set, serialize/deserialize into a
//! fresh instance, the committed golden blobs of every interface version (format stability)
//! and what `cargo xtask golden` writes, and rejection of truncated, corrupted and foreign
//! blobs.

mod support;

use amsim_controller::{simulate, ControllerKind, Scenario};
use fmi::traits::FmiStatus;
use support::{first_difference, Fmu, Loop};

const SAVE_AT: u64 = 15_000; // t = 15 s

#[test]
fn save_at_15_s_run_to_the_end_restore_and_run_again_is_identical() {
    let plant = Fmu::load("amsim_plant");
    let ctl = Fmu::load("amsim_controller");
    let end = Scenario::paper().intervals();
    let mut lp = Loop::new(&plant, &ctl, "cngftsm");
    lp.run_to(SAVE_AT);
    // Save between the exchange of sample 15 000 and its step (outputs already published).
    let ps = lp.plant.get_fmu_state().unwrap();
    let cs = lp.ctl.get_fmu_state().unwrap();
    lp.step();
    let first = lp.run_to(end);
    assert!(lp.plant.set_fmu_state(&ps).ok().is_ok());
    assert!(lp.ctl.set_fmu_state(&cs).ok().is_ok());
    lp.k = SAVE_AT;
    lp.step();
    let second = lp.run_to(end);
    assert_eq!(first.len() as u64, end - SAVE_AT);
    if let Some(d) = first_difference(&second, &first) {
        panic!("restored run differs: {d}");
    }
    // And both equal the in-process run.
    let want = simulate(&Scenario::paper(), ControllerKind::Cngftsm);
    if let Some(d) = first_difference(&first, &want.rows[SAVE_AT as usize + 1..]) {
        panic!("differs from the in-process run: {d}");
    }

    // Serialize, deserialize into fresh instances, continue: identical again.
    let pb = lp.plant.serialize_fmu_state(&ps).unwrap();
    let cb = lp.ctl.serialize_fmu_state(&cs).unwrap();
    let mut fresh = Loop::new(&plant, &ctl, "gftsm"); // parameters come back with the state
    let ps2 = fresh.plant.deserialize_fmu_state(&pb).unwrap();
    let cs2 = fresh.ctl.deserialize_fmu_state(&cb).unwrap();
    assert!(fresh.plant.set_fmu_state(&ps2).ok().is_ok());
    assert!(fresh.ctl.set_fmu_state(&cs2).ok().is_ok());
    fresh.k = SAVE_AT;
    fresh.step();
    let third = fresh.run_to(end);
    if let Some(d) = first_difference(&third, &first) {
        panic!("deserialized continuation differs: {d}");
    }
}

fn golden_file(file: &str) -> Vec<u8> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(file);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The committed blobs were saved at t = 1 s of the CNGFTSM paper run (after the exchange of
/// sample 1000). `amsim_plant-v3-t1s.bin` and `amsim_controller-v4-t1s.bin` are the current
/// interfaces, written by `cargo xtask golden` with the row of that sample beside them
/// (`expected-t1s.csv`); loading them, and the earlier interfaces' `<model>-v2-t1s.bin` and
/// `amsim_controller-v3-t1s.bin` of the same run (upgraded), must give back every column of
/// that row bit for bit. `<model>-v1-t1s.bin` (the first interfaces, read
/// through the upgrade paths) and `<model>-v2-glibc-t1s.bin` were saved by builds before the
/// deterministic maths (docs/determinism.md), with the row `saved-glibc-t1s.csv`, and are never
/// rewritten. Loading them must give back the
/// plant state they store bit for bit; the columns the FMUs recompute from it with today's maths
/// (commands, estimates, `F`, truth) agree with the saved row to rounding. The loop must go on
/// from every combination.
#[test]
fn committed_golden_blobs_still_load_with_their_values() {
    let current = golden_file("expected-t1s.csv");
    golden_loads(
        "v3 + v4",
        &golden_file("amsim_plant-v3-t1s.bin"),
        &golden_file("amsim_controller-v4-t1s.bin"),
        &current,
        Match::Exact,
    );
    golden_loads(
        "v3 + v3",
        &golden_file("amsim_plant-v3-t1s.bin"),
        &golden_file("amsim_controller-v3-t1s.bin"),
        &current,
        Match::Exact,
    );
    golden_loads(
        "v2 + v2",
        &golden_file("amsim_plant-v2-t1s.bin"),
        &golden_file("amsim_controller-v2-t1s.bin"),
        &current,
        Match::Exact,
    );
    let saved = golden_file("saved-glibc-t1s.csv");
    for (plant_blob, ctl_blob) in [
        ("amsim_plant-v1-t1s.bin", "amsim_controller-v1-t1s.bin"),
        (
            "amsim_plant-v2-glibc-t1s.bin",
            "amsim_controller-v2-glibc-t1s.bin",
        ),
        (
            "amsim_plant-v1-t1s.bin",
            "amsim_controller-v2-glibc-t1s.bin",
        ),
        (
            "amsim_plant-v2-glibc-t1s.bin",
            "amsim_controller-v1-t1s.bin",
        ),
    ] {
        golden_loads(
            &format!("{plant_blob} + {ctl_blob}"),
            &golden_file(plant_blob),
            &golden_file(ctl_blob),
            &saved,
            Match::StateExactRestRounded,
        );
    }
}

/// What `cargo xtask golden` writes (computed in process through the export layer's API
/// bodies) loads into the real libraries and gives back its own row, which is the in-process
/// run's row of sample 1000.
#[test]
fn the_golden_writer_output_loads_in_the_libraries_with_its_row() {
    let files = amsim_fmu_models::golden::files().expect("golden files");
    let get = |suffix: &str| {
        files
            .iter()
            .find(|(n, _)| n.ends_with(suffix))
            .unwrap_or_else(|| {
                panic!(
                    "no {suffix} among {:?}",
                    files.iter().map(|f| &f.0).collect::<Vec<_>>()
                )
            })
            .1
            .clone()
    };
    let plant = get(&amsim_fmu_models::golden::blob_name::<
        amsim_fmu_models::PlantFmu,
    >());
    let ctl = get(&amsim_fmu_models::golden::blob_name::<
        amsim_fmu_models::ControllerFmu,
    >());
    let csv = get("expected-t1s.csv");
    golden_loads("written now", &plant, &ctl, &csv, Match::Exact);
    let want = simulate(&Scenario::paper(), ControllerKind::Cngftsm).rows[1000];
    let (_, row) = golden_row(&csv);
    assert_eq!(
        row.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        want.values()
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<_>>()
    );
}

/// How a loaded row must match its golden row.
#[derive(Clone, Copy, PartialEq)]
enum Match {
    /// Every column bit for bit.
    Exact,
    /// The 12 plant state columns bit for bit; every other column within 1e-9 relative (the
    /// FMUs recompute them from the loaded state, with other maths than the saved run had).
    StateExactRestRounded,
}

/// The header and the values of a one-row golden CSV.
fn golden_row(csv: &[u8]) -> (Vec<String>, Vec<f64>) {
    let text = std::str::from_utf8(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let values: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(header, amsim_controller::COLUMNS);
    (header, values)
}

/// Loads both blobs, checks the row they give against `csv` as `how` says, runs on to sample
/// 2000.
fn golden_loads(what: &str, plant_blob: &[u8], ctl_blob: &[u8], csv: &[u8], how: Match) {
    let plant = Fmu::load("amsim_plant");
    let ctl = Fmu::load("amsim_controller");
    let mut lp = Loop::new(&plant, &ctl, "gftsm");
    let ps = lp
        .plant
        .deserialize_fmu_state(plant_blob)
        .unwrap_or_else(|e| panic!("{what}: plant blob: {e:?}"));
    let cs = lp
        .ctl
        .deserialize_fmu_state(ctl_blob)
        .unwrap_or_else(|e| panic!("{what}: controller blob: {e:?}"));
    assert!(lp.plant.set_fmu_state(&ps).ok().is_ok());
    assert!(lp.ctl.set_fmu_state(&cs).ok().is_ok());
    lp.k = 1000;
    let row = lp.exchange();
    let (header, values) = golden_row(csv);
    for ((name, want), got) in header.iter().zip(&values).zip(row.values()) {
        let exact = how == Match::Exact || support::STATE.contains(&name.as_str());
        if exact {
            assert_eq!(
                got.to_bits(),
                want.to_bits(),
                "{what}: {name}: loaded {got:?}, saved {want:?}"
            );
        } else {
            assert!(
                (got - want).abs() <= 1e-9 * want.abs().max(1e-6),
                "{what}: {name}: recomputed {got:?}, saved {want:?}"
            );
        }
    }
    lp.step();
    let rest = lp.run_to(2000);
    assert!(rest
        .iter()
        .all(|r| r.values().iter().all(|v| v.is_finite())));
}

#[test]
fn truncated_corrupted_and_foreign_blobs_are_rejected_and_the_instance_stays_usable() {
    let plant = Fmu::load("amsim_plant");
    let ctl = Fmu::load("amsim_controller");
    let mut lp = Loop::new(&plant, &ctl, "cngftsm");
    lp.run_to(10);
    let cs = lp.ctl.get_fmu_state().unwrap();
    let blob = lp.ctl.serialize_fmu_state(&cs).unwrap();
    let ps = lp.plant.get_fmu_state().unwrap();
    let plant_blob = lp.plant.serialize_fmu_state(&ps).unwrap();

    let truncated = &blob[..blob.len() - 7];
    let mut corrupted = blob.clone();
    let mid = corrupted.len() / 2;
    corrupted[mid] ^= 0x01;
    let mut future = blob.clone();
    future[8] = 99;
    for (what, bad) in [
        ("truncated", truncated.to_vec()),
        ("corrupted", corrupted),
        ("future version", future),
        ("the plant's", plant_blob),
        ("empty", Vec::new()),
    ] {
        assert!(
            lp.ctl.deserialize_fmu_state(&bad).is_err(),
            "a {what} blob was accepted"
        );
    }
    // The instance was not touched: the loop goes on and still matches the in-process run.
    lp.step();
    let rows = lp.run_to(100);
    let want = simulate(&Scenario::paper(), ControllerKind::Cngftsm);
    if let Some(d) = first_difference(&rows, &want.rows[11..=100]) {
        panic!("after rejected blobs: {d}");
    }
}
