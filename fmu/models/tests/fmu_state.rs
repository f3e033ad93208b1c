//! FMU state through the real libraries (`fmi` crate): get/set, serialize/deserialize into a
//! fresh instance, a committed golden blob per FMU (format stability), and rejection of
//! truncated, corrupted and foreign blobs.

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

fn golden(name: &str) -> Vec<u8> {
    golden_file(&format!("{name}-t1s.bin"))
}

/// The committed blobs were saved at t = 1 s of the CNGFTSM paper run (after the exchange of
/// sample 1000). `amsim_plant-t1s.bin` is the plant's first interface (GUID v1, read through the
/// upgrade path) and is never rewritten; `amsim_plant-v2-t1s.bin` (the current interface) and
/// `amsim_controller-t1s.bin` are rewritten by [`write_golden_blobs_when_asked`].
///
/// Loading them must give back exactly the saved values: every column of the row beside the
/// current blobs (`expected-t1s.csv`); for the v1 blob, the state it stores, bit for bit as in
/// the row saved with it (`amsim_plant-t1s.csv`, from before the deterministic maths), and the
/// whole row it forms with the current controller blob (`expected-v1-t1s.csv`: the controller
/// recomputes its outputs, and the plant its `F` and truth columns, from the loaded state with
/// today's maths). The loop must go on from there.
#[test]
fn committed_golden_blobs_still_load_with_their_values() {
    let v1 = golden_loads("amsim_plant", "expected-v1-t1s.csv");
    let (header, saved) = golden_row("amsim_plant-t1s.csv");
    for name in support::STATE {
        let i = header.iter().position(|h| *h == name).unwrap();
        assert_eq!(
            v1.values()[i].to_bits(),
            saved[i].to_bits(),
            "v1 blob: state {name}: loaded {:?}, saved {:?}",
            v1.values()[i],
            saved[i]
        );
    }
    golden_loads("amsim_plant-v2", "expected-t1s.csv");
}

/// The header and the values of a one-row golden CSV.
fn golden_row(file: &str) -> (Vec<String>, Vec<f64>) {
    let text = String::from_utf8(golden_file(file)).unwrap();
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
    assert_eq!(header, amsim_controller::COLUMNS, "{file}");
    (header, values)
}

/// Loads `plant_blob` and the controller blob, checks the row they give against `expected`
/// bit for bit, runs on to sample 2000 and returns the loaded row.
fn golden_loads(plant_blob: &str, expected: &str) -> amsim_controller::Sample {
    let plant = Fmu::load("amsim_plant");
    let ctl = Fmu::load("amsim_controller");
    let (mut lp, row) = load_blobs(&plant, &ctl, plant_blob);
    let (header, values) = golden_row(expected);
    for ((name, want), got) in header.iter().zip(&values).zip(row.values()) {
        assert_eq!(
            got.to_bits(),
            want.to_bits(),
            "{plant_blob}: {name}: loaded {got:?}, saved {want:?}"
        );
    }
    lp.step();
    let rest = lp.run_to(2000);
    assert!(rest
        .iter()
        .all(|r| r.values().iter().all(|v| v.is_finite())));
    row
}

/// A loop restored from `plant_blob` and the controller blob at sample 1000, and its row.
fn load_blobs(plant: &Fmu, ctl: &Fmu, plant_blob: &str) -> (Loop, amsim_controller::Sample) {
    let mut lp = Loop::new(plant, ctl, "gftsm");
    let ps = lp
        .plant
        .deserialize_fmu_state(&golden(plant_blob))
        .expect("plant golden blob");
    let cs = lp
        .ctl
        .deserialize_fmu_state(&golden("amsim_controller"))
        .expect("controller golden blob");
    assert!(lp.plant.set_fmu_state(&ps).ok().is_ok());
    assert!(lp.ctl.set_fmu_state(&cs).ok().is_ok());
    lp.k = 1000;
    let row = lp.exchange();
    (lp, row)
}

/// One golden row file.
fn write_row(dir: &std::path::Path, file: &str, row: &amsim_controller::Sample) {
    let values: Vec<String> = row.values().iter().map(|v| format!("{v:?}")).collect();
    let csv = format!(
        "{}\n{}\n",
        amsim_controller::COLUMNS.join(","),
        values.join(",")
    );
    std::fs::write(dir.join(file), csv).unwrap();
}

/// Writes the current golden blobs and their rows (run with `AMSIM_WRITE_GOLDEN=1` after a
/// deliberate format or interface change, together with a GUID change, or after a deliberate
/// change of the trajectory; keep the earlier interface's blob and teach the FMU to upgrade
/// it). The plant's v1 blob and the row saved with it are never rewritten.
#[test]
fn write_golden_blobs_when_asked() {
    if std::env::var_os("AMSIM_WRITE_GOLDEN").is_none() {
        return;
    }
    let plant = Fmu::load("amsim_plant");
    let ctl = Fmu::load("amsim_controller");
    let mut lp = Loop::new(&plant, &ctl, "cngftsm");
    let row = lp.run_to(1000).pop().unwrap();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    std::fs::create_dir_all(&dir).unwrap();
    let ps = lp.plant.get_fmu_state().unwrap();
    let cs = lp.ctl.get_fmu_state().unwrap();
    let pb = lp.plant.serialize_fmu_state(&ps).unwrap();
    let cb = lp.ctl.serialize_fmu_state(&cs).unwrap();
    std::fs::write(dir.join("amsim_plant-v2-t1s.bin"), pb).unwrap();
    std::fs::write(dir.join("amsim_controller-t1s.bin"), cb).unwrap();
    write_row(&dir, "expected-t1s.csv", &row);
    // The v1 plant blob with the controller blob just written.
    let (_, v1) = load_blobs(&plant, &ctl, "amsim_plant");
    write_row(&dir, "expected-v1-t1s.csv", &v1);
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
