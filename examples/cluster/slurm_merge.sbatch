#!/usr/bin/env bash
# The merge of an amsim sweep's shards, as a Slurm job queued after the array
# (slurm_submit.sh: sbatch --dependency=afterok:<array job id>; docs/sweeps.md).
#
# Environment: AMSIM (default: amsim on PATH), SHARDS (the shard directories' parent; default:
# sweep-shards), OUT (the merged sweep; default: sweep-merged).
#SBATCH --job-name=amsim-merge
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time=00:10:00
#SBATCH --output=amsim-merge-%j.out
set -euo pipefail

shards="${SHARDS:-sweep-shards}"
exec "${AMSIM:-amsim}" sweep merge "$shards"/* --out "${OUT:-sweep-merged}"
