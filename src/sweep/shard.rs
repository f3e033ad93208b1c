//! Which trials a shard of a sweep runs: `--shard K/M` (or `auto/M`, K from the array-job
//! environment of Slurm or HyperQueue).
//!
//! Shard K of M runs the **contiguous block** of trials `⌊K·N/M⌋ .. ⌊(K+1)·N/M⌋` (sizes differ
//! by at most one). Why blocks and not `i ≡ K (mod M)`: trial i is a pure function of
//! (seed, ranges, i) and its cost does not depend on i (the draws are i.i.d.), so striding buys
//! no load balance; blocks make a shard's `sweep.csv` a verbatim slice of the unsharded one
//! (the merge is a concatenation in shard order, and `shard.json` records a range instead of a
//! list of indices).

use std::ops::Range;

/// Environment variables that carry an array task's index, in the order they are consulted.
pub const TASK_ID_VARS: [&str; 2] = ["SLURM_ARRAY_TASK_ID", "HQ_TASK_ID"];

/// A parsed `--shard` value: `K/M` or `auto/M`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShardSpec {
    /// K, or `None` for `auto` (taken from [`TASK_ID_VARS`]).
    pub index: Option<usize>,
    /// M, the number of shards.
    pub count: usize,
}

impl std::str::FromStr for ShardSpec {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let (k, m) = s
            .split_once('/')
            .ok_or_else(|| format!("`{s}`: expected K/M (e.g. 3/64) or auto/M"))?;
        let count: usize = m
            .trim()
            .parse()
            .map_err(|_| format!("`{s}`: the shard count M = `{m}` is not a positive integer"))?;
        if count == 0 {
            return Err(format!("`{s}`: the shard count M must be at least 1"));
        }
        let index = match k.trim() {
            "auto" => None,
            k => {
                let k: usize = k.parse().map_err(|_| {
                    format!("`{s}`: the shard index K = `{k}` is not an integer >= 0 (or `auto`)")
                })?;
                if k >= count {
                    return Err(format!(
                        "`{s}`: the shard index K must be below M = {count}"
                    ));
                }
                Some(k)
            }
        };
        Ok(Self { index, count })
    }
}

/// A resolved shard: index K of M.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// K (0-based).
    pub index: usize,
    /// M.
    pub count: usize,
}

impl Shard {
    /// The trials of this shard in a sweep of `trials` trials (the contiguous block described in
    /// the module documentation).
    pub fn trials(&self, trials: usize) -> Range<usize> {
        let at = |k: usize| (k as u128 * trials as u128 / self.count as u128) as usize;
        at(self.index)..at(self.index + 1)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl ShardSpec {
    /// Resolve `auto` through `env` (a lookup of environment variables; the process
    /// environment in the CLI). Errors name the variable and its value.
    pub fn resolve(&self, env: impl Fn(&str) -> Option<String>) -> Result<Shard, String> {
        let count = self.count;
        if let Some(index) = self.index {
            return Ok(Shard { index, count });
        }
        let mut found: Option<(&str, usize)> = None;
        for var in TASK_ID_VARS {
            let Some(v) = env(var) else { continue };
            let k: usize = v.trim().parse().map_err(|_| {
                format!("--shard auto/{count}: {var} = `{v}` is not an integer >= 0")
            })?;
            if k >= count {
                return Err(format!(
                    "--shard auto/{count}: {var} = {k} is out of range 0..{count} (an array of \
                     M tasks must be numbered 0..M-1, e.g. sbatch --array=0-{})",
                    count - 1
                ));
            }
            match found {
                Some((first, j)) if j != k => {
                    return Err(format!(
                        "--shard auto/{count}: {first} = {j} and {var} = {k} disagree"
                    ))
                }
                Some(_) => {}
                None => found = Some((var, k)),
            }
        }
        match found {
            Some((_, index)) => Ok(Shard { index, count }),
            None => Err(format!(
                "--shard auto/{count}: neither {} is set (run it as an array task, or give K/M)",
                TASK_ID_VARS.join(" nor ")
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_partition_the_trials_in_order_with_sizes_within_one() {
        for n in [1usize, 5, 6, 7, 100, 1001] {
            for m in 1..=n.min(70) {
                let mut next = 0;
                let mut sizes = Vec::new();
                for k in 0..m {
                    let r = Shard { index: k, count: m }.trials(n);
                    assert_eq!(r.start, next, "n {n} m {m} k {k}");
                    next = r.end;
                    sizes.push(r.len());
                }
                assert_eq!(next, n);
                let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
                assert!(hi - lo <= 1 && *lo >= 1, "n {n} m {m}: {sizes:?}");
            }
        }
        // 10 trials in 4 shards: 2, 3, 2, 3.
        let r: Vec<_> = (0..4)
            .map(|k| Shard { index: k, count: 4 }.trials(10))
            .collect();
        assert_eq!(r, [0..2, 2..5, 5..7, 7..10]);
    }

    #[test]
    fn specs_parse_and_reject_nonsense() {
        assert_eq!(
            "3/64".parse::<ShardSpec>(),
            Ok(ShardSpec {
                index: Some(3),
                count: 64
            })
        );
        assert_eq!(
            "auto/8".parse::<ShardSpec>(),
            Ok(ShardSpec {
                index: None,
                count: 8
            })
        );
        for bad in ["3", "4/4", "-1/4", "a/4", "1/0", "1/x", "auto"] {
            assert!(bad.parse::<ShardSpec>().is_err(), "{bad}");
        }
    }

    #[test]
    fn auto_takes_the_index_from_slurm_or_hyperqueue_and_rejects_the_rest() {
        let spec: ShardSpec = "auto/4".parse().unwrap();
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |k: &str| {
                pairs
                    .iter()
                    .find(|(n, _)| *n == k)
                    .map(|(_, v)| v.to_string())
            }
        };
        let shard = |k| Shard { index: k, count: 4 };
        assert_eq!(
            spec.resolve(env(&[("SLURM_ARRAY_TASK_ID", "2")])),
            Ok(shard(2))
        );
        assert_eq!(spec.resolve(env(&[("HQ_TASK_ID", "3")])), Ok(shard(3)));
        assert_eq!(
            spec.resolve(env(&[("SLURM_ARRAY_TASK_ID", "1"), ("HQ_TASK_ID", "1")])),
            Ok(shard(1))
        );
        let err = spec.resolve(env(&[])).unwrap_err();
        assert!(
            err.contains("SLURM_ARRAY_TASK_ID") && err.contains("HQ_TASK_ID"),
            "{err}"
        );
        let err = spec.resolve(env(&[("HQ_TASK_ID", "4")])).unwrap_err();
        assert!(
            err.contains("HQ_TASK_ID = 4") && err.contains("0..4"),
            "{err}"
        );
        let err = spec
            .resolve(env(&[("SLURM_ARRAY_TASK_ID", "x")]))
            .unwrap_err();
        assert!(err.contains("SLURM_ARRAY_TASK_ID = `x`"), "{err}");
        let err = spec
            .resolve(env(&[("SLURM_ARRAY_TASK_ID", "0"), ("HQ_TASK_ID", "1")]))
            .unwrap_err();
        assert!(err.contains("disagree"), "{err}");
        // A fixed K ignores the environment.
        let fixed: ShardSpec = "1/4".parse().unwrap();
        assert_eq!(fixed.resolve(env(&[("HQ_TASK_ID", "3")])), Ok(shard(1)));
    }
}
