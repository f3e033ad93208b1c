#!/usr/bin/env bash
# Instruction counts (valgrind callgrind) of `cargo bench --bench fmu_import`: the master step
# with amsim's controller FMU driven through the importer next to the native step, as a ratio
# that a loaded or shared machine does not disturb (wall-clock ratios there swing by ±10 %).
#
# Each side runs 2 and then 4 iterations of one complete 5 s paper run (5 001 samples); the
# difference / 2 is one run, so the bench harness, the FMU's unpacking and the process set-up
# cancel out (each FMU iteration still includes its own instantiation and initialisation:
# the ratio is an upper bound of the step's).
#
# Usage: bash scripts/fmu-import-instructions.sh   (needs valgrind: apt-get install valgrind;
# the FMU from $AMSIM_FMU_DIR or target/fmu-test/fmus, built there if missing).
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v valgrind >/dev/null; then
  echo "error: valgrind is not installed (apt-get install valgrind)" >&2
  exit 1
fi
export CARGO_INCREMENTAL=0
fmus=${AMSIM_FMU_DIR:-$PWD/target/fmu-test/fmus}
if [ ! -f "$fmus/amsim_controller.fmu" ]; then
  cargo run --quiet --package xtask --target-dir target/fmu-build -- \
    fmu --out "$fmus" --target-dir target/fmu-build
fi
export AMSIM_FMU_DIR=$fmus

bin=$(cargo bench --bench fmu_import --no-run 2>&1 | sed -n 's/.*Executable .*(\(.*\))$/\1/p' | tail -1)
if [ -z "$bin" ] || [ ! -x "$bin" ]; then
  echo "error: could not build the fmu_import bench" >&2
  exit 1
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Instructions of `$bin` running bench $1 for $2 iterations of one run each.
count() {
  valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.out" \
    "$bin" --bench --sample-count "$2" --sample-size 1 "$1" 2>&1 |
    sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}

per_run() {
  local two four
  two=$(count "$1" 2)
  four=$(count "$1" 4)
  echo $(((four - two) / 2))
}

native=$(per_run native)
fmu=$(per_run controller_fmu)
awk -v n="$native" -v f="$fmu" 'BEGIN {
  printf "instructions per 5 s run (5 001 samples)\n"
  printf "  native          %12d  (%.0f per sample)\n", n, n / 5001
  printf "  controller_fmu  %12d  (%.0f per sample)\n", f, f / 5001
  printf "  ratio           %12.3f\n", f / n
}'
