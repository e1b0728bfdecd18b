#!/usr/bin/env bash
# The main job, from a fresh Debian 12 machine: installs what is missing, builds the release binary, and
# runs motionlab. With no arguments it runs `motionlab demo`; otherwise the arguments are passed on
# (e.g. scripts/run.sh list).
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/setup.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target motionlab

if [ $# -gt 0 ]; then
  exec ./build/release/motionlab "$@"
fi
# The default job: synthetic dataset -> sample cache -> the demo sweep (Table 6 rows a and h) -> report/.
exec ./build/release/motionlab demo
