//! `amsim sweep`: a Monte-Carlo robustness study of the five controllers.
//!
//! Trial `i` draws, from the sweep seed through the stateless generator
//! [`amsim_plant::noise`] (key `(seed, draw stream, i)`, so trial `i`'s draws do not depend on
//! how many trials run or in which order), a wind factor, a mass factor and an inertia factor
//! uniformly from their ranges, and a sensor-noise seed. Every controller flies trial `i` in
//! the same conditions, noise realisation included (common random numbers), on the base
//! scenario with `[mismatch]` set to the drawn factors and `[sensors]` set to the sweep's noise
//! (uniform attitude noise ±`attitude_bound`, Gaussian position noise `position_sigma`).
//!
//! Trials × controllers run on `std` threads over the available cores, each run streaming its
//! rows into a [`stats::Accumulator`] (no log is kept). See [`stats`] for the success verdict.
//!
//! Because trial i depends only on (seed, ranges, i), a sweep splits into shards
//! ([`shard`]: contiguous blocks of trials, one process each, e.g. an array job of a cluster
//! engine) that write partial outputs with a [`manifest`]; [`merge`] checks and combines them
//! into the very bytes of the unsharded run ([`outputs`] writes both). [`throughput`] is the
//! speed report (`summary.json`).
//!
//! The sweep sets `sensors.seed`, `sensors.attitude`, `sensors.attitude_bound`,
//! `sensors.position_sigma` and the three `mismatch` factors of every trial; every other key of
//! the base scenario (including `--set actuators.*` or `sensors.velocity_sigma`) is kept. A
//! row of `sweep.csv` is reproduced exactly by `amsim simulate` with those keys set to the
//! row's values.

pub mod command;
pub mod manifest;
pub mod merge;
pub mod outputs;
pub mod plots;
pub mod provenance;
pub mod read;
pub mod report;
pub mod shard;
pub mod stats;
pub mod throughput;

use amsim_controller::{ClosedLoop, ControllerKind, Scenario};
use amsim_plant::{noise, AttitudeNoise};
use stats::{Accumulator, RunStats};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// A closed interval `[lo, hi]` to draw a factor from uniformly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Range {
    /// `[lo, hi]`.
    pub const fn new(lo: f64, hi: f64) -> Self {
        Self { lo, hi }
    }

    /// The value at `u ∈ (0, 1)`.
    pub fn at(&self, u: f64) -> f64 {
        self.lo + (self.hi - self.lo) * u
    }
}

impl std::str::FromStr for Range {
    type Err = String;

    /// `LO:HI` (or a single value for a fixed factor), both finite and positive, LO ≤ HI.
    fn from_str(s: &str) -> Result<Self, String> {
        let parse = |v: &str| {
            v.trim()
                .parse::<f64>()
                .map_err(|_| format!("`{v}` is not a number"))
        };
        let (lo, hi) = match s.split_once(':') {
            Some((a, b)) => (parse(a)?, parse(b)?),
            None => {
                let v = parse(s)?;
                (v, v)
            }
        };
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
            return Err(format!(
                "`{s}`: expected LO:HI with 0 < LO <= HI (or one positive value)"
            ));
        }
        Ok(Self { lo, hi })
    }
}

impl std::fmt::Display for Range {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.lo, self.hi)
    }
}

/// Most trials of one sweep, `--trials`: 10⁶ trials × 5 controllers are 5·10⁶ runs (about 40
/// core-hours at 30 ms a run, for shards on a cluster), whose merged results `amsim sweep
/// merge` holds in memory (well under 1 GB).
pub const MAX_TRIALS: usize = 1_000_000;

/// Most worker threads, `--threads`.
pub const MAX_THREADS: usize = 1024;

/// What a sweep draws and how.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepConfig {
    /// Number of trials (each flown by every controller).
    pub trials: usize,
    /// Sweep seed.
    pub seed: u64,
    /// Range of the wind factor (`mismatch.disturbance`).
    pub disturbance: Range,
    /// Range of the true/nominal mass factor (`mismatch.mass`).
    pub mass: Range,
    /// Range of the true/nominal inertia factor (`mismatch.inertia`).
    pub inertia: Range,
    /// Bound of the uniform attitude noise, rad (0: none).
    pub attitude_bound: f64,
    /// σ of the position noise, m.
    pub position_sigma: f64,
    /// Worker threads (0: one per available core).
    pub threads: usize,
}

impl Default for SweepConfig {
    /// 100 trials, seed 1, wind ×[0.8, 1.2], mass ×[0.95, 1.05], inertia ×[0.8, 1.2], the
    /// paper's ±0.03 rad IMU attitude noise and 5 mm position noise. Why these ranges: the
    /// contact force F = m g tan θ is regulated through θ_d = atan(F_d / (m g)) with the
    /// *nominal* m, so a mass error of x % is a force error of x % for every controller (the
    /// requirement is ±5 %); and the paper's wind, scaled beyond ≈1.2, leaves so little net
    /// gravity against the 6 m/s² up-wind that holding y needs a roll near π/2.
    fn default() -> Self {
        Self {
            trials: 100,
            seed: 1,
            disturbance: Range::new(0.8, 1.2),
            mass: Range::new(0.95, 1.05),
            inertia: Range::new(0.8, 1.2),
            attitude_bound: 0.03,
            position_sigma: 0.005,
            threads: 0,
        }
    }
}

/// The conditions of one trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trial {
    /// Trial index.
    pub index: usize,
    /// Wind factor.
    pub disturbance: f64,
    /// Mass factor.
    pub mass: f64,
    /// Inertia factor.
    pub inertia: f64,
    /// Seed of the trial's sensor noise (below 2³¹).
    pub noise_seed: u64,
}

/// Noise streams of the trial draws (distinct from the sensor streams of
/// [`amsim_plant::sensor::stream`]).
const DRAW_STREAMS: [u64; 4] = [0x5eed_0001, 0x5eed_0002, 0x5eed_0003, 0x5eed_0004];

impl SweepConfig {
    /// The conditions of trial `i` (a pure function of the seed and `i`).
    pub fn trial(&self, i: usize) -> Trial {
        let u = |s: u64| noise::uniform(self.seed, s, i as u64);
        Trial {
            index: i,
            disturbance: self.disturbance.at(u(DRAW_STREAMS[0])),
            mass: self.mass.at(u(DRAW_STREAMS[1])),
            inertia: self.inertia.at(u(DRAW_STREAMS[2])),
            // 31 bits: a valid scenario seed everywhere (TOML integers, the plant FMU's
            // Integer parameter), so a trial is reproduced with `--set sensors.seed=…`.
            noise_seed: noise::bits(self.seed, DRAW_STREAMS[3], i as u64) >> 33,
        }
    }

    /// The scenario of `trial` on the base scenario `base`.
    pub fn scenario(&self, base: &Scenario, trial: &Trial) -> Scenario {
        let mut sc = base.clone();
        sc.mismatch.disturbance = trial.disturbance;
        sc.mismatch.mass = trial.mass;
        sc.mismatch.inertia = trial.inertia;
        sc.sensors.seed = trial.noise_seed;
        sc.sensors.attitude = if self.attitude_bound > 0.0 {
            AttitudeNoise::Uniform
        } else {
            AttitudeNoise::None
        };
        sc.sensors.attitude_bound = self.attitude_bound;
        sc.sensors.position_sigma = self.position_sigma;
        sc
    }
}

/// One controller's run of one trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialResult {
    /// The conditions.
    pub trial: Trial,
    /// The controller.
    pub kind: ControllerKind,
    /// What the run achieved.
    pub stats: RunStats,
}

/// Fly `scenario` with `kind`, streaming its rows into the requirement metrics.
pub fn run_one(scenario: &Scenario, kind: ControllerKind) -> RunStats {
    run_one_counted(scenario, kind).0
}

/// [`run_one`], also returning the number of closed-loop steps flown (samples logged).
pub fn run_one_counted(scenario: &Scenario, kind: ControllerKind) -> (RunStats, u64) {
    let r = &scenario.reference;
    let mut acc = Accumulator::new(&scenario.metrics, [r.x_d, r.y_d, r.z_d]);
    let mut lp = ClosedLoop::new(scenario, kind);
    let mut steps = 0u64;
    while let Some((row, outcome)) = lp.step_logged() {
        steps += 1;
        acc.push(&row);
        if let Err(d) = outcome {
            acc.diverged(d.t);
            break;
        }
    }
    (acc.finish(), steps)
}

/// What [`run_trials`] produced.
#[derive(Debug, Clone)]
pub struct SweepRun {
    /// Results, ordered by trial, then by the order of the controllers.
    pub results: Vec<TrialResult>,
    /// Closed-loop steps flown over all runs.
    pub steps: u64,
    /// Worker threads used.
    pub threads: usize,
    /// Wall time of the runs (threads started to all joined).
    pub elapsed: Duration,
}

/// The worker threads `threads` (0: one per available core) means.
pub fn resolve_threads(threads: usize) -> usize {
    match threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    }
}

/// Run every trial of `cfg` with every controller of `kinds` on `base`; `progress` is called
/// after each finished run (from the worker threads). Results are ordered by trial, then by
/// the order of `kinds`.
pub fn run(
    base: &Scenario,
    cfg: &SweepConfig,
    kinds: &[ControllerKind],
    progress: &(dyn Fn() + Sync),
) -> Vec<TrialResult> {
    run_trials(base, cfg, kinds, 0..cfg.trials, progress).results
}

/// Run the trials `trials` (indices into the sweep `cfg`; a shard's block) with every
/// controller of `kinds` on `base`, on `cfg.threads` worker threads that take the next
/// (trial, controller) job from a shared counter. Trial i's result does not depend on which
/// other trials run, or on the threads.
pub fn run_trials(
    base: &Scenario,
    cfg: &SweepConfig,
    kinds: &[ControllerKind],
    trials: std::ops::Range<usize>,
    progress: &(dyn Fn() + Sync),
) -> SweepRun {
    let started = Instant::now();
    let first = trials.start;
    let jobs = trials.len() * kinds.len();
    let threads = resolve_threads(cfg.threads).min(jobs.max(1));
    let next = AtomicUsize::new(0);
    let steps = AtomicU64::new(0);
    let results: Mutex<Vec<Option<TrialResult>>> = Mutex::new(vec![None; jobs]);
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                let j = next.fetch_add(1, Ordering::Relaxed);
                if j >= jobs {
                    break;
                }
                let trial = cfg.trial(first + j / kinds.len());
                let kind = kinds[j % kinds.len()];
                let (stats, n) = run_one_counted(&cfg.scenario(base, &trial), kind);
                steps.fetch_add(n, Ordering::Relaxed);
                results.lock().unwrap_or_else(|e| e.into_inner())[j] =
                    Some(TrialResult { trial, kind, stats });
                progress();
            });
        }
    });
    SweepRun {
        results: results
            .into_inner()
            .unwrap_or_else(|e| e.into_inner())
            .into_iter()
            .flatten()
            .collect(),
        steps: steps.into_inner(),
        threads,
        elapsed: started.elapsed(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_in_their_ranges_reproducible_and_seed_dependent() {
        let cfg = SweepConfig::default();
        for i in 0..200 {
            let t = cfg.trial(i);
            assert!((0.8..=1.2).contains(&t.disturbance));
            assert!((0.95..=1.05).contains(&t.mass));
            assert!((0.8..=1.2).contains(&t.inertia));
            assert_eq!(t, cfg.trial(i));
        }
        let other = SweepConfig {
            seed: 2,
            ..cfg.clone()
        };
        assert_ne!(cfg.trial(3), other.trial(3));
        assert_ne!(cfg.trial(3).mass, cfg.trial(4).mass);
        // Mean of 2000 uniform wind factors ≈ 1.0 (standard error 0.0026).
        let m: f64 = (0..2000).map(|i| cfg.trial(i).disturbance).sum::<f64>() / 2000.0;
        assert!((m - 1.0).abs() < 0.01, "{m}");
    }

    #[test]
    fn ranges_parse_and_reject_nonsense() {
        assert_eq!("0.5:1.5".parse::<Range>(), Ok(Range::new(0.5, 1.5)));
        assert_eq!("1".parse::<Range>(), Ok(Range::new(1.0, 1.0)));
        assert!("2:1".parse::<Range>().is_err());
        assert!("0:1".parse::<Range>().is_err());
        assert!("a:1".parse::<Range>().is_err());
    }

    #[test]
    fn the_trial_scenario_sets_mismatch_and_noise_and_keeps_the_nominal_model() {
        let cfg = SweepConfig::default();
        let t = cfg.trial(0);
        let sc = cfg.scenario(&Scenario::paper(), &t);
        assert_eq!(sc.plant, Scenario::paper().plant);
        assert_eq!(sc.mismatch.mass, t.mass);
        assert_eq!(sc.sensors.attitude, AttitudeNoise::Uniform);
        assert_eq!(sc.sensors.seed, t.noise_seed);
        assert!((0..200).all(|i| cfg.trial(i).noise_seed < 1 << 31));
        // The trial scenario serializes (and parses back to itself).
        let back = Scenario::parse(&sc.to_toml(), "trial", &[]).unwrap();
        assert_eq!(back, sc);
    }
}
