#!/usr/bin/env bash
# The main job, from a fresh Debian 12 machine: installs what is missing, builds the release binary, and
# runs motionlab. With no arguments it runs the default job; otherwise the arguments are passed on
# (e.g. scripts/run.sh list).
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/setup.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target motionlab

if [ $# -gt 0 ]; then
  exec ./build/release/motionlab "$@"
fi
# Until `motionlab demo` exists: the registries, an experiment config, and the losses on the golden inputs.
./build/release/motionlab list
./build/release/motionlab config show experiments/profiles/cpu.yaml
golden=../shared/golden/reference-seed0
out=results/loss-eval
for spec in "ccd_cvpr epoch=1" "ccd_cvpr epoch=20" "rccd_smooth epoch=20" "fgbg_seg"; do
  set -- $spec
  name="$1"; shift
  ./build/release/motionlab loss eval --loss "$name" --inputs "$golden" --out "$out/${name}_${1:-default}/result.json" "$@"
done
echo "results in $out/"
