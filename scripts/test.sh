#!/usr/bin/env bash
# Builds motionlab and runs its tests: installs missing Debian packages, configures the release preset,
# builds on every core, runs the fast unit tests and the end-to-end tests (CTest). Then the torch-free
# core tests again under AddressSanitizer + UBSan, and a short libFuzzer run of each file reader.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/setup.sh
jobs="$(nproc)"

cmake --preset release >/dev/null
cmake --build --preset release -j "$jobs"

# A private one-node SLURM cluster for the SLURM test (skipped without root or slurm-wlm).
slurm_dir="$PWD/build/release/slurm-local"
if [ "$(id -u)" -eq 0 ] && command -v slurmctld >/dev/null && command -v munged >/dev/null; then
  if SLURM_CONF=$(bash scripts/slurm-local.sh start "$slurm_dir"); then
    export SLURM_CONF
    trap 'bash scripts/slurm-local.sh stop "$slurm_dir"' EXIT
  else
    echo "test: the local SLURM cluster did not start; the SLURM test will skip" >&2
  fi
fi

ctest --preset release -j "$jobs"

if [ "${MOTIONLAB_SKIP_ASAN:-0}" != "1" ]; then
  cmake --preset asan >/dev/null
  cmake --build --preset asan -j "$jobs"
  ctest --preset asan -j "$jobs"
fi

# A short libFuzzer run of each reader (seconds each, from the seed corpus; clang + ASan + UBSan).
if [ "${MOTIONLAB_SKIP_FUZZ:-0}" != "1" ]; then
  cmake --preset fuzz >/dev/null
  cmake --build --preset fuzz -j "$jobs"
  ctest --preset fuzz -j "$jobs"
fi
