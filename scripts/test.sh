#!/usr/bin/env bash
# The project's one test command (README: "Run all tests"). It installs what the tests need on
# a fresh machine, then checks formatting, lints with -D warnings, and runs every test of the
# workspace. Exits non-zero on any failure. .ci/run calls exactly this script.
set -euo pipefail
cd "$(dirname "$0")/.."

say() { printf '\n==> %s\n' "$*"; }

# System packages: libclang for the `fmi` crate's bindgen (test-only dependency); GNU parallel,
# the local stand-in engine of the sweep's cluster recipe (tests/cluster.rs); tmux, the
# terminal in which tests/watch.rs runs `amsim watch` and reads its screen; libtbb12, which
# the ecospy wheel's libecos links against (fmu/models/tests/py/ecospy_closed_loop.py).
missing=()
for pkg in libclang-dev parallel tmux libtbb12; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  say "installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  # Another process (unattended-upgrades, a neighbour's install) may hold the dpkg/apt locks:
  # wait for them, at most five minutes, instead of failing at once.
  lock=(-o DPkg::Lock::Timeout=300)
  apt-get "${lock[@]}" update -qq
  apt-get "${lock[@]}" install -y -qq "${missing[@]}" >/dev/null
fi

# Python tools the FMU tests drive (pinned, in .venv).
if [ -f scripts/python-env.sh ]; then
  say "python tools (.venv)"
  bash scripts/python-env.sh
fi

# cargo-zigbuild: `cargo xtask fmu` (run by the FMU tests) links the FMU libraries with zig
# against glibc 2.17 (docs/fmu.md); xtask would install it itself, this makes it visible.
if ! cargo zigbuild --help >/dev/null 2>&1; then
  say "installing cargo-zigbuild"
  cargo install --locked cargo-zigbuild --version 0.25.0
fi

say "cargo fmt --check"
cargo fmt --all --check

say "cargo clippy -D warnings"
cargo clippy --workspace --all-targets -- -D warnings

# --no-fail-fast: one failing test binary must not hide the results of all the others.
say "cargo test"
cargo test --workspace --no-fail-fast
