//! `shard.json`: what a shard of a sweep is (the sweep it belongs to, its trials) and where it
//! ran (amsim version, command line, build target, binary hash, CPU model, host).
//!
//! The merge requires every field of [`ShardManifest::identity`] to agree across shards; the
//! provenance fields (command line, binary, CPU, host) may differ and are reported.

use super::shard::Shard;
use super::{Range, SweepConfig};
use amsim_controller::ControllerKind;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Version of the `shard.json` layout.
pub const FORMAT: u32 = 1;

/// File name of the manifest in a shard's directory.
pub const FILE: &str = "shard.json";

/// The shard's place in the sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardPlace {
    /// K.
    pub index: usize,
    /// M.
    pub count: usize,
}

/// A half-open range of trial indices `start..end`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct TrialIndices {
    /// First trial.
    pub start: usize,
    /// One past the last trial.
    pub end: usize,
}

/// The build that ran the shard.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Build {
    /// Target triple, e.g. `x86_64-unknown-linux-gnu`.
    pub target: String,
    /// SHA-256 of the `amsim` executable.
    pub binary_sha256: String,
}

/// The machine that ran the shard.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Host {
    /// Host name.
    pub hostname: String,
    /// CPU model.
    pub cpu_model: String,
}

/// The content of `shard.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardManifest {
    /// Layout version ([`FORMAT`]).
    pub format: u32,
    /// `amsim` version (Cargo package version).
    pub amsim_version: String,
    /// The shard's command line (argv).
    pub command_line: Vec<String>,
    /// SHA-256 of the base scenario's canonical TOML (the shard's `scenario.toml`).
    pub scenario_sha256: String,
    /// SHA-256 of the shard's `sweep.csv` (a copy that lost or changed rows is refused).
    pub sweep_csv_sha256: String,
    /// Sweep seed.
    pub seed: u64,
    /// Trials of the whole sweep.
    pub trials: usize,
    /// Controllers, in the order of the rows.
    pub controllers: Vec<String>,
    /// Wind factor range `[lo, hi]`.
    pub disturbance: [f64; 2],
    /// Mass factor range `[lo, hi]`.
    pub mass: [f64; 2],
    /// Inertia factor range `[lo, hi]`.
    pub inertia: [f64; 2],
    /// Bound of the uniform attitude noise, rad.
    pub attitude_noise_bound: f64,
    /// σ of the position noise, m.
    pub position_noise_sigma: f64,
    /// K of M.
    pub shard: ShardPlace,
    /// The trials this shard ran.
    pub trial_indices: TrialIndices,
    /// The build.
    pub build: Build,
    /// The machine.
    pub host: Host,
}

impl ShardManifest {
    /// The manifest of `shard` of the sweep `cfg` × `kinds` on a base scenario whose canonical
    /// TOML is `scenario_toml`, run by this process, which wrote the rows `sweep_csv`.
    pub fn new(
        cfg: &SweepConfig,
        kinds: &[ControllerKind],
        scenario_toml: &str,
        sweep_csv: &str,
        shard: Shard,
    ) -> Self {
        let r = shard.trials(cfg.trials);
        let pair = |r: Range| [r.lo, r.hi];
        Self {
            format: FORMAT,
            amsim_version: env!("CARGO_PKG_VERSION").to_string(),
            command_line: std::env::args_os()
                .map(|a| a.to_string_lossy().into_owned())
                .collect(),
            scenario_sha256: super::provenance::sha256_hex(scenario_toml.as_bytes()),
            sweep_csv_sha256: super::provenance::sha256_hex(sweep_csv.as_bytes()),
            seed: cfg.seed,
            trials: cfg.trials,
            controllers: kinds.iter().map(|k| k.name().to_string()).collect(),
            disturbance: pair(cfg.disturbance),
            mass: pair(cfg.mass),
            inertia: pair(cfg.inertia),
            attitude_noise_bound: cfg.attitude_bound,
            position_noise_sigma: cfg.position_sigma,
            shard: ShardPlace {
                index: shard.index,
                count: shard.count,
            },
            trial_indices: TrialIndices {
                start: r.start,
                end: r.end,
            },
            build: Build {
                target: super::provenance::target_triple(),
                binary_sha256: super::provenance::binary_sha256(),
            },
            host: Host {
                hostname: std::fs::read_to_string("/proc/sys/kernel/hostname")
                    .map(|s| s.trim().to_string())
                    .unwrap_or_else(|_| "unknown".into()),
                cpu_model: super::provenance::cpu_model(),
            },
        }
    }

    /// The fields that must be equal in every shard of one sweep, as (name, value) for
    /// messages.
    pub fn identity(&self) -> Vec<(&'static str, String)> {
        vec![
            ("format", j(&self.format)),
            ("amsim_version", j(&self.amsim_version)),
            ("scenario_sha256", j(&self.scenario_sha256)),
            ("seed", j(&self.seed)),
            ("trials", j(&self.trials)),
            ("controllers", j(&self.controllers)),
            ("disturbance", j(&self.disturbance)),
            ("mass", j(&self.mass)),
            ("inertia", j(&self.inertia)),
            ("attitude_noise_bound", j(&self.attitude_noise_bound)),
            ("position_noise_sigma", j(&self.position_noise_sigma)),
            ("shard.count", j(&self.shard.count)),
        ]
    }

    /// The sweep configuration (threads: 0).
    pub fn config(&self) -> SweepConfig {
        let range = |[lo, hi]: [f64; 2]| Range::new(lo, hi);
        SweepConfig {
            trials: self.trials,
            seed: self.seed,
            disturbance: range(self.disturbance),
            mass: range(self.mass),
            inertia: range(self.inertia),
            attitude_bound: self.attitude_noise_bound,
            position_sigma: self.position_noise_sigma,
            threads: 0,
        }
    }

    /// The controllers, or the name this build does not know.
    pub fn kinds(&self) -> Result<Vec<ControllerKind>, String> {
        self.controllers
            .iter()
            .map(|n| ControllerKind::from_name(n).ok_or_else(|| n.clone()))
            .collect()
    }

    /// Write to `dir/shard.json`.
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        crate::atomic::write(&dir.join(FILE), (text + "\n").as_bytes())
    }

    /// Read `dir/shard.json`; the error names the file.
    pub fn read(dir: &Path) -> Result<Self, String> {
        let path = dir.join(FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            format!(
                "{}: cannot read ({e}); is it a shard directory of `amsim sweep --shard`?",
                path.display()
            )
        })?;
        let manifest: Self = serde_json::from_str(&text)
            .map_err(|e| format!("{}: not a shard manifest: {e}", path.display()))?;
        if manifest.trials > super::MAX_TRIALS {
            return Err(format!(
                "{}: trials = {} is above the limit of {} (MAX_TRIALS, docs/sweeps.md)",
                path.display(),
                manifest.trials,
                super::MAX_TRIALS
            ));
        }
        Ok(manifest)
    }
}

/// `v` as compact JSON (for the identity comparison and its messages).
fn j<T: Serialize>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_else(|e| format!("<{e}>"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_manifest_round_trips_and_describes_its_sweep() {
        let cfg = SweepConfig {
            trials: 10,
            seed: 7,
            ..SweepConfig::default()
        };
        let kinds = [ControllerKind::Cngftsm, ControllerKind::Ibc];
        let m = ShardManifest::new(
            &cfg,
            &kinds,
            "x = 1\n",
            "a,b\n",
            Shard { index: 1, count: 4 },
        );
        assert_eq!(m.trial_indices, TrialIndices { start: 2, end: 5 });
        assert_eq!(m.config(), SweepConfig { threads: 0, ..cfg });
        assert_eq!(m.kinds().unwrap(), kinds);
        assert_eq!(
            m.scenario_sha256,
            super::super::provenance::sha256_hex(b"x = 1\n")
        );
        assert_eq!(m.build.binary_sha256.len(), 64);
        let dir = std::env::temp_dir().join(format!("amsim-manifest-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        m.write(&dir).unwrap();
        assert_eq!(ShardManifest::read(&dir).unwrap(), m);
        std::fs::write(dir.join(FILE), "{}").unwrap();
        let e = ShardManifest::read(&dir).unwrap_err();
        assert!(
            e.contains("shard.json") && e.contains("missing field"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
        let other = ShardManifest {
            seed: 8,
            ..m.clone()
        };
        let diff: Vec<_> = m
            .identity()
            .into_iter()
            .zip(other.identity())
            .filter(|(a, b)| a != b)
            .map(|(a, _)| a.0)
            .collect();
        assert_eq!(diff, ["seed"]);
    }
}
