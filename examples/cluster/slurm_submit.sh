#!/usr/bin/env bash
# Submit an amsim sweep to Slurm: an array of M shard tasks (default 64), then the merge, which
# starts only once every shard succeeded (docs/sweeps.md).
#
#   AMSIM=$PWD/target/release/amsim examples/cluster/slurm_submit.sh --trials 12800 --seed 1
#
# Arguments: those of `amsim sweep` (see slurm_shard.sbatch). Environment: M (shards), AMSIM,
# SHARDS, OUT (see the two job scripts; sbatch passes them on).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
tasks="${M:-64}"
array_job="$(sbatch --parsable --array="0-$((tasks - 1))" "$here/slurm_shard.sbatch" "$@")"
array_job="${array_job%%;*}" # --parsable prints <job id>[;<cluster>]
merge_job="$(sbatch --parsable --dependency="afterok:$array_job" "$here/slurm_merge.sbatch")"
echo "shards: job array $array_job (0-$((tasks - 1))); merge: job ${merge_job%%;*} into ${OUT:-sweep-merged}"
