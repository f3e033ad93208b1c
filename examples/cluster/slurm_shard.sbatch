#!/usr/bin/env bash
# One shard of an amsim Monte-Carlo sweep, as one task of a Slurm job array (docs/sweeps.md).
#
#   sbatch --array=0-63 examples/cluster/slurm_shard.sbatch --trials 12800 --seed 1
#   examples/cluster/slurm_submit.sh --trials 12800 --seed 1   # the array, then the merge
#
# Arguments: those of `amsim sweep` except --shard, --out and --threads, which this script sets:
# task K of an array of M tasks (SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_COUNT, numbered 0..M-1)
# runs `amsim sweep --shard auto/M` on its --cpus-per-task cores into $SHARDS/K.
# Environment (sbatch passes the submitting shell's): AMSIM (the amsim binary; default: amsim
# on PATH), SHARDS (directory of the shard directories, on a file system every node sees;
# default: sweep-shards).
#SBATCH --job-name=amsim-shard
#SBATCH --array=0-63
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=2
#SBATCH --time=00:30:00
#SBATCH --output=amsim-shard-%A_%a.out
set -euo pipefail

: "${SLURM_ARRAY_TASK_ID:?not a Slurm array task: submit with sbatch --array=0-63}"
count="${SLURM_ARRAY_TASK_COUNT:?not a Slurm array task: submit with sbatch --array=0-63}"
shards="${SHARDS:-sweep-shards}"
mkdir -p "$shards"
exec "${AMSIM:-amsim}" sweep --shard "auto/$count" --threads "${SLURM_CPUS_PER_TASK:-0}" \
  --out "$shards/$SLURM_ARRAY_TASK_ID" "$@"
