#!/usr/bin/env bash
# Do the committed reports regenerate from the archived runs alone? Clones this repository's HEAD into a
# temporary folder (nothing of results/ comes with it), restores report/runs.tar.xz and its manifest there
# (scripts/results.sh restore), renders every report (`motionlab report --out report --format md`) and
# compares each committed report/*.md and report/figures/**/*.png with the render, and the render with a
# second one from the same store. Exit 0 when all are the same bytes; 1 with the differing files listed. Reports of sweeps that have no committed report (a table
# still running) are listed as new, not as differences.
#
#   bash scripts/check-reports.sh            # with build/release/motionlab (or set MOTIONLAB)
set -euo pipefail
cd "$(dirname "$0")/.."
motionlab=$(realpath "${MOTIONLAB:-build/release/motionlab}")
[ -x "$motionlab" ] || { echo "error: $motionlab: not built (cmake --build --preset release, or set MOTIONLAB)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
git clone -q "$PWD" "$work/repo"
cd "$work/repo"
t0=$(date +%s)
MOTIONLAB=$motionlab bash scripts/results.sh restore | tail -1
t1=$(date +%s)
"$motionlab" report --out report --format md > "$work/report.log" 2>&1 || { tail -5 "$work/report.log" >&2; exit 1; }
t2=$(date +%s)
# A second render from the same store: the same bytes (reports are deterministic).
"$motionlab" report --out "$work/second" --format md > "$work/second.log" 2>&1 || { tail -5 "$work/second.log" >&2; exit 1; }
unstable=$(cd report && find . \( -name '*.md' -o -name '*.png' \) -print | sort | while read -r f; do
  cmp -s "$f" "$work/second/$f" || echo "$f"; done)
changed=$(git status --porcelain -- report | grep -v '^??' | cut -c4- || true)
new=$(git status --porcelain -- report | grep '^??' | cut -c4- || true)
committed=$(git ls-files report | grep -c -E '\.(md|png)$')
echo "restore $((t1 - t0)) s, report $((t2 - t1)) s; $committed committed report files"
[ -z "$new" ] || echo "not committed (sweeps without a committed report): $(echo "$new" | tr '\n' ' ')"
if [ -n "$unstable" ]; then
  echo "a second render differs:"
  echo "$unstable" | sed 's/^/  /'
  exit 1
fi
echo "a second render from the same store gives the same bytes"
if [ -n "$changed" ]; then
  echo "differ from the committed ones:"
  echo "$changed" | sed 's/^/  /'
  exit 1
fi
echo "every committed report regenerates byte-identically"
