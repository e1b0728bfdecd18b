#!/usr/bin/env bash
# The installed copy stands alone: `cmake --install` into a temporary prefix, then, in a private mount
# namespace where the source tree and the build tree are empty folders, `motionlab --version`, `list`,
# `sweep plan` of an installed spec, and a tiny data synth -> prepare -> train -> eval from the installed
# resources. Usage: test_install.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build="$(cd "$1" && pwd)"
src="$(cd "$2" && pwd)"
tmp="$(mktemp -d "${TMPDIR:-/tmp}/motionlab_install.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT

cmake --install "$build" --prefix "$tmp/prefix" >"$tmp/install.log" || { cat "$tmp/install.log"; exit 1; }
for f in bin/motionlab bin/motionlab-torch share/motionlab/experiments/profiles/tiny.yaml share/motionlab/experiments/tiny/selfmotion_ng.yaml \
         share/motionlab/sweeps/demo.yaml share/motionlab/data/splits/nuscenes_motionnet.txt share/doc/motionlab/README.md; do
  [ -e "$tmp/prefix/$f" ] || { echo "install: $f is missing from the prefix" >&2; exit 1; }
done
[ ! -L "$tmp/prefix/share/motionlab/experiments" ] || { echo "install: experiments/ is a link, not a copy" >&2; exit 1; }

# The part that runs with the source and build trees out of reach.
cat >"$tmp/inside.sh" <<'INSIDE'
set -euo pipefail
src="$1"; build="$2"; prefix="$3"; work="$4"
for d in "$build" "$src"; do mount -t tmpfs -o size=1m none "$d"; done
[ -z "$(ls -A "$src")" ] || { echo "the source tree is still visible" >&2; exit 1; }
export PATH="$prefix/bin:/usr/bin:/bin"
unset MOTIONLAB_DATA_DIR
mkdir -p "$work" && cd "$work"
motionlab --version
motionlab list | grep -q '^profile' || { echo "motionlab list names no profiles" >&2; exit 1; }
motionlab sweep plan "$prefix/share/motionlab/sweeps/demo.yaml" --db plan.sqlite >/dev/null
motionlab data synth --profile tiny --out results/data/synth-tiny >/dev/null
motionlab --threads 2 data prepare --profile tiny >/dev/null   # the tiny profile from the installed resources
motionlab train "$prefix/share/motionlab/experiments/tiny/selfmotion_ng.yaml" runtime.threads=2 >train.log 2>&1 \
  || { cat train.log; exit 1; }
run="$(ls -d results/runs/*/)"
[ -f "$run/metrics.json" ] || { echo "no metrics.json in $run" >&2; exit 1; }
grep -q '"state": *"done"' "$run/status.json" || { echo "the run is not done" >&2; exit 1; }
# An explicit MOTIONLAB_DATA_DIR that holds no resources is refused in one line.
set +e
MOTIONLAB_DATA_DIR="$work/nowhere" motionlab data prepare --profile tiny 2>err.txt; rc=$?
set -e
[ "$rc" -eq 2 ] && [ "$(wc -l <err.txt)" -eq 1 ] && grep -q "MOTIONLAB_DATA_DIR" err.txt \
  || { echo "bad MOTIONLAB_DATA_DIR: rc $rc, stderr:" >&2; cat err.txt >&2; exit 1; }
echo "installed copy: ok ($run)"
INSIDE

if [ "$(id -u)" -eq 0 ]; then ns=(unshare --mount --propagation private); else ns=(unshare --map-root-user --mount --propagation private); fi
"${ns[@]}" bash "$tmp/inside.sh" "$src" "$build" "$tmp/prefix" "$tmp/work"
