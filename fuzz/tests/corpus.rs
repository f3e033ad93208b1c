//! Replays the committed corpus (`fuzz/corpus/scenario/*`, `fuzz/corpus/fmi_calls/*`) through
//! the harnesses: every input that ever broke an invariant, or that a campaign kept for the
//! coverage it adds, stays a regression test. Also checks that the corpus does what it is for
//! (the scenario corpus has accepted and refused files, the call corpus reaches `stepComplete`
//! on both models and reaches the error state).

use amsim_fuzz::{fmi_calls, scenario};
use std::path::{Path, PathBuf};

fn files(dir: &str) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("corpus")
        .join(dir);
    let mut v: Vec<PathBuf> = std::fs::read_dir(&root)
        .unwrap_or_else(|e| panic!("{}: {e}", root.display()))
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.is_file())
        .collect();
    v.sort();
    assert!(!v.is_empty(), "{} is empty", root.display());
    v
}

#[test]
fn scenario_corpus() {
    let mut accepted = 0;
    let mut refused = 0;
    for p in files("scenario") {
        let data = std::fs::read(&p).expect("read corpus file");
        match scenario::check(&data) {
            scenario::Verdict::Accepted => accepted += 1,
            scenario::Verdict::Refused => refused += 1,
            scenario::Verdict::NotText => {}
        }
    }
    assert!(
        accepted >= 2,
        "the embedded paper and wall scenarios are in the corpus"
    );
    assert!(
        refused >= 10,
        "the reproduced failures are refused ({refused})"
    );
}

#[test]
fn fmi_call_corpus() {
    let mut stepped = [false; 2];
    let mut errors = 0;
    for p in files("fmi_calls") {
        let data = std::fs::read(&p).expect("read corpus file");
        let r = fmi_calls::check(&data);
        if let Some(&first) = data.first() {
            stepped[usize::from(first % 2)] |= r.stepped;
        }
        errors += r.errors;
    }
    assert_eq!(stepped, [true, true], "both models reach stepComplete");
    assert!(
        errors > 0,
        "the corpus reaches refusals and the error state"
    );
}
