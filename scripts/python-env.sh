#!/usr/bin/env bash
# Creates (idempotently) the Python virtual environment `.venv/` at the repository root with the
# pinned FMI tools the FMU tests and examples use: fmpy (validate + FMU2Slave), the FMU
# manipulation toolbox (`fmutool -check`), libcosimpy (the libcosim master), matplotlib (the
# example's plot) and hyperqueue (its embedded server and worker run the sweep's HyperQueue
# recipe in tests/cluster.rs), ziglang (zig as the linker of `cargo xtask fmu`, through
# cargo-zigbuild, so the FMU libraries need only glibc 2.17) and iceoryx2 (the Python binding
# the IPC examples and python/amsim_ipc.py use to join an `amsim run`, tests/ipc_open.rs),
# ecospy (the Ecos co-simulation engine, in process and one process per FMU through its
# proxyfmu; its libecosc needs the Debian package libtbb12, which scripts/test.sh installs),
# pythonfmu (a third-party FMU exporter: tests/fmu_import.rs flies a PD law it packages), and
# numpy (python/baseline/paper_loop.py, the independent NumPy loop of tests/numpy_baseline.rs).
# Re-running it only installs what is missing or pinned differently.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$root/.venv"
python="${PYTHON:-python3}"

pins=(
  "fmpy==0.3.32"
  "fmu-manipulation-toolbox==2.0"
  "libcosimpy==0.0.6"
  "matplotlib==3.10.9"
  "hyperqueue==0.27.0"
  "ziglang==0.17.1"
  "iceoryx2==0.10.0"
  "ecospy==0.7.2"
  "pythonfmu==0.7.0"
  "numpy==2.4.6"
)

if [ ! -x "$venv/bin/python" ]; then
  "$python" -m venv "$venv"
fi

# ecospy 0.7.2's wheel stores its proxyfmu executable without the execute bit, so Ecos cannot
# start the per-FMU processes ("Unable to create/bind proxyfmu process!"): set it (idempotent).
fix_ecospy() {
  find "$venv/lib" -path '*/site-packages/ecospy/binaries/proxyfmu' -exec chmod +x {} +
}

stamp="$venv/.amsim-pins"
wanted="$(printf '%s\n' "${pins[@]}")"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$wanted" ]; then
  fix_ecospy
  exit 0
fi

"$venv/bin/python" -m pip install --disable-pip-version-check --quiet "${pins[@]}"
fix_ecospy
printf '%s\n' "$wanted" >"$stamp"
echo "python-env: $venv ready (${pins[*]})"
