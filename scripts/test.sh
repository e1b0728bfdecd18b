#!/usr/bin/env bash
# Builds motionlab and runs its tests: installs missing Debian packages, configures the release preset,
# builds on every core, runs the fast unit tests and the end-to-end tests (CTest). Then the torch-free
# core tests again under AddressSanitizer + UBSan.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/setup.sh
jobs="$(nproc)"

cmake --preset release >/dev/null
cmake --build --preset release -j "$jobs"
ctest --preset release -j "$jobs"

if [ "${MOTIONLAB_SKIP_ASAN:-0}" != "1" ]; then
  cmake --preset asan >/dev/null
  cmake --build --preset asan -j "$jobs"
  ctest --preset asan -j "$jobs"
fi
