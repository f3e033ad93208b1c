//! The scenario harness: arbitrary bytes as a scenario file.

use amsim_controller::limits;
use amsim_controller::{ClosedLoop, ControllerKind, Scenario};

/// The name the harness gives its input, which every refusal must mention.
pub const SOURCE: &str = "fuzz-input.toml";

/// What the parser made of one input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Not UTF-8 (the CLI refuses such a file before parsing).
    NotText,
    /// Refused with a message naming the source.
    Refused,
    /// Accepted; the scenario passed every check of [`check_accepted`].
    Accepted,
}

/// Longest refusal message accepted: values are echoed cut to 200 characters
/// (controller/src/echo.rs), so a message is a few lines whatever the input.
pub const MAX_MESSAGE: usize = 4096;

/// Closed-loop samples stepped per law for an accepted scenario.
const STEPS: u32 = 5;

/// Parse `data` as a scenario file and check the outcome; panics on a broken invariant.
pub fn check(data: &[u8]) -> Verdict {
    let Ok(text) = std::str::from_utf8(data) else {
        return Verdict::NotText;
    };
    match Scenario::parse(text, SOURCE, &[]) {
        Err(e) => {
            let msg = e.to_string();
            assert!(
                msg.contains(SOURCE),
                "a refusal must name its source {SOURCE:?}: {msg:?}"
            );
            assert!(
                msg.len() <= MAX_MESSAGE,
                "a refusal of {} bytes (the input was {} bytes)",
                msg.len(),
                data.len()
            );
            Verdict::Refused
        }
        Ok(sc) => {
            check_accepted(&sc);
            Verdict::Accepted
        }
    }
}

/// The invariants of an accepted scenario: within the limits of docs/scenarios.md, unchanged
/// by a TOML round trip, and a closed loop for every law that steps without a panic.
pub fn check_accepted(sc: &Scenario) {
    let sim = &sc.simulation;
    assert!(
        (limits::MIN_H..=limits::MAX_H).contains(&sim.h),
        "accepted h = {:?}",
        sim.h
    );
    assert!(
        sc.intervals() <= limits::MAX_INTERVALS,
        "accepted {} intervals",
        sc.intervals()
    );
    assert!(
        sim.substeps <= limits::MAX_SUBSTEPS,
        "accepted {} substeps",
        sim.substeps
    );
    assert!(
        sc.intervals()
            .saturating_mul(u64::from(sim.substeps.max(1)))
            <= limits::MAX_RK4_STEPS,
        "accepted {} intervals of {} substeps",
        sc.intervals(),
        sim.substeps
    );
    let text = sc.to_toml();
    let again = Scenario::parse(&text, "round-trip.toml", &[])
        .unwrap_or_else(|e| panic!("an accepted scenario's own TOML is refused: {e}\n{text}"));
    assert_eq!(
        &again, sc,
        "the TOML round trip changed the scenario:\n{text}"
    );
    for kind in ControllerKind::ALL {
        let mut cl = ClosedLoop::new(sc, kind);
        for _ in 0..STEPS {
            match cl.step() {
                Ok(true) => {}
                Ok(false) | Err(_) => break,
            }
        }
    }
}
