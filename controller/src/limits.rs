//! The limits on every number that sizes a run's work or memory (docs/scenarios.md, "Limits").
//!
//! Each limit is a named constant so that it is easy to raise (for example
//! [`MAX_INTERVALS`] once the outputs stream to disk instead of being held in memory). The
//! scenario validation ([`crate::Scenario::parse`]), the CLI and the FMUs refuse values beyond
//! them with an error that names the key and the limit, instead of running for hours or
//! aborting on a failed allocation.

/// Largest scenario file read, bytes (1 MiB; the paper scenario is about 6 KiB). A longer file
/// is refused after reading at most `MAX_SCENARIO_BYTES + 1` bytes, before parsing.
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;

/// Smallest sample period `simulation.h`, s (1 µs, the resolution of `amsim run --period-us`).
pub const MIN_H: f64 = 1e-6;

/// Largest sample period `simulation.h`, s.
pub const MAX_H: f64 = 1.0;

/// Most sample intervals N = `simulation.duration / simulation.h` in one run (rows logged:
/// N + 1): 10⁸, 10⁵ s at the paper's h = 1 ms. The CLI streams its rows (memory does not grow
/// with N; the CSV size is checked against the free space first), so this bounds the time a
/// run can take (minutes to hours), not its memory.
pub const MAX_INTERVALS: u64 = 100_000_000;

/// Most RK4 substeps per sample period, `simulation.substeps`.
pub const MAX_SUBSTEPS: u32 = 1_000;

/// Most RK4 steps of one run, N · `simulation.substeps` (2·10⁹: well under an hour of plant
/// integration on one core).
pub const MAX_RK4_STEPS: u64 = 2_000_000_000;

/// Largest 1-norm of `A·h` whose exponential [`crate::discretize::expm`] computes (2³⁰, so at
/// most 31 squarings). The ESO's generator `[[A h, B h], [0, 0]]` has norm
/// `max(1, |η_a| + |η_b|)·h`; the paper's attitude channel's is 0.96.
pub const MAX_EXPM_NORM: f64 = 1_073_741_824.0;
