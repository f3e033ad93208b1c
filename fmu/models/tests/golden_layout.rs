//! The committed golden FMU states decoded in process (no shared library): a blob of the
//! current interface re-encodes to the same bytes (the core types' serde derive writes the
//! layout the blobs were saved with), and a blob of an earlier interface upgrades to exactly
//! the current interface's blob saved at the same point of the same run.

use amsim_fmi2::snapshot::{decode_payload, encode, open, Snapshot};
use amsim_fmi2::Model;
use amsim_fmu_models::{controller, plant, ControllerFmu, PlantFmu};

fn golden(file: &str) -> Vec<u8> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(file);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The current-interface snapshot in `file`, checked to re-encode byte for byte.
fn current<M: Model>(file: &str) -> Snapshot<M::State>
where
    M::State: PartialEq + std::fmt::Debug,
{
    let bytes = golden(file);
    let (which, payload) = open(&bytes, &[M::INFO.guid]).expect(file);
    assert_eq!(which, 0);
    let snap: Snapshot<M::State> = decode_payload(payload).expect(file);
    assert_eq!(
        encode(&snap, M::INFO.guid).unwrap(),
        bytes,
        "{file}: the derived serde layout differs from the saved one"
    );
    snap
}

/// The earlier-interface snapshot in `file`, saved under `legacy` (one of
/// `M::LEGACY_GUIDS`), upgraded.
fn upgraded<M: Model>(file: &str, legacy: &str) -> Snapshot<M::State> {
    let bytes = golden(file);
    let which = M::LEGACY_GUIDS
        .iter()
        .position(|g| *g == legacy)
        .expect("a legacy GUID of the model");
    let (found, payload) = open(&bytes, &[M::INFO.guid, legacy]).expect(file);
    assert_eq!(found, 1, "{file} is not a state of {legacy}");
    M::upgrade(which, payload).unwrap_or_else(|e| panic!("{file}: {e}"))
}

#[test]
fn current_blobs_re_encode_to_the_same_bytes() {
    current::<ControllerFmu>("amsim_controller-v4-t1s.bin");
    current::<PlantFmu>("amsim_plant-v3-t1s.bin");
}

#[test]
fn the_first_controller_interface_upgrades_to_the_second_at_the_same_point() {
    // Both saved by builds before the deterministic maths, from the same run.
    let v2 = upgraded::<ControllerFmu>("amsim_controller-v2-glibc-t1s.bin", controller::GUID_V2);
    let v1 = upgraded::<ControllerFmu>("amsim_controller-v1-t1s.bin", controller::GUID_V1);
    assert_eq!(v1, v2);
}

#[test]
fn the_first_plant_interface_upgrades_to_the_second_at_the_same_point() {
    let v2 = upgraded::<PlantFmu>("amsim_plant-v2-glibc-t1s.bin", plant::GUID_V2);
    let v1 = upgraded::<PlantFmu>("amsim_plant-v1-t1s.bin", plant::GUID_V1);
    assert_eq!(v1, v2);
}

/// The second interfaces' blobs (saved on the grid, as every v2 state was) upgrade to exactly
/// the third's blobs of the same point of the same run.
#[test]
fn the_second_interfaces_upgrade_to_the_third_at_the_same_point() {
    let v3 = upgraded::<ControllerFmu>("amsim_controller-v3-t1s.bin", controller::GUID_V3);
    let v2 = upgraded::<ControllerFmu>("amsim_controller-v2-t1s.bin", controller::GUID_V2);
    assert_eq!(v2, v3);
    let v3 = current::<PlantFmu>("amsim_plant-v3-t1s.bin");
    let v2 = upgraded::<PlantFmu>("amsim_plant-v2-t1s.bin", plant::GUID_V2);
    assert_eq!(v2, v3);
}

/// The controller's third interface (every parameter fixed) has today's layout: its blob
/// upgrades to exactly the fourth's of the same point of the same run.
#[test]
fn the_third_controller_interface_upgrades_to_the_fourth_at_the_same_point() {
    let v4 = current::<ControllerFmu>("amsim_controller-v4-t1s.bin");
    let v3 = upgraded::<ControllerFmu>("amsim_controller-v3-t1s.bin", controller::GUID_V3);
    assert_eq!(v3, v4);
}
