#!/usr/bin/env bash
# GNU parallel as the local stand-in for a cluster engine: the M shard tasks (default 64) of an
# amsim sweep as separate processes, one per core at a time, then the merge (docs/sweeps.md).
#
#   AMSIM=$PWD/target/release/amsim M=8 examples/cluster/parallel_sweep.sh --trials 800
#
# Arguments: those of `amsim sweep` except --shard, --out and --threads (one thread per task;
# parallel runs JOBS tasks at once, default one per core). Environment: M, JOBS, AMSIM (default:
# amsim on PATH), SHARDS (default: sweep-shards), OUT (default: sweep-merged).
set -euo pipefail

tasks="${M:-64}"
amsim="${AMSIM:-amsim}"
shards="${SHARDS:-sweep-shards}"
mkdir -p "$shards"
# -q quotes the command for the shell parallel starts it in, so arguments stay as given.
seq 0 $((tasks - 1)) | parallel --will-cite --halt now,fail=1 -j "${JOBS:-100%}" -q \
  "$amsim" sweep --shard "{}/$tasks" --threads 1 --out "$shards/{}" "$@"
exec "$amsim" sweep merge "$shards"/* --out "${OUT:-sweep-merged}"
