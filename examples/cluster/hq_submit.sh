#!/usr/bin/env bash
# Run an amsim sweep on a HyperQueue server: a task array of M shards (default 64) on whatever
# workers the server has (`hq worker start` on nodes, or `hq alloc add slurm ...`), wait, merge
# (docs/sweeps.md).
#
#   AMSIM=$PWD/target/release/amsim examples/cluster/hq_submit.sh --trials 12800 --seed 1
#
# Arguments: those of `amsim sweep` except --shard, --out and --threads. Environment: M (shards),
# CPUS (cores per task, default 2), AMSIM (an absolute path every worker can run; default: amsim
# on PATH), SHARDS (default: sweep-shards), OUT (default: sweep-merged).
set -euo pipefail

tasks="${M:-64}"
cpus="${CPUS:-2}"
amsim="$(command -v "${AMSIM:-amsim}")"
shards="$(realpath -m "${SHARDS:-sweep-shards}")"
mkdir -p "$shards"
# Each task gets HQ_TASK_ID (0..M-1) from HyperQueue; `--shard auto/M` reads it.
hq submit --wait --array "0-$((tasks - 1))" --cpus "$cpus" -- \
  bash -c 'exec "$0" sweep --shard "auto/$1" --threads "$2" --out "$3/$HQ_TASK_ID" "${@:4}"' \
  "$amsim" "$tasks" "$cpus" "$shards" "$@"
exec "$amsim" sweep merge "$shards"/* --out "${OUT:-sweep-merged}"
