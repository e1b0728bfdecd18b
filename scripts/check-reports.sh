#!/usr/bin/env bash
# Do the committed reports regenerate from the archived runs alone? Clones this repository's HEAD into a
# temporary folder (nothing of results/ comes with it), restores report/runs.tar.xz and its manifest there
# (scripts/results.sh restore), renders every report (`motionlab report --out report --format md`) and
# compares each committed report/*.md and report/figures/**/*.png with the render, and the render with a
# second one from the same store. Exit 0 when all are the same bytes; 1 with the differing files listed. Reports of sweeps that have no committed report (a table
# still running) are listed as new, not as differences.
#
# The archive and manifest are this working tree's (committed or not). --update copies the render of every
# committed report file back into this working tree: how the committed reports are made (a live store can
# differ from its archive, e.g. where an older install's import dropped a moved-aside result's figure).
#
#   bash scripts/check-reports.sh [--update]   # with build/release/motionlab (or set MOTIONLAB)
set -euo pipefail
cd "$(dirname "$0")/.."
update=0
[ "${1:-}" = --update ] && update=1
here=$PWD
motionlab=$(realpath "${MOTIONLAB:-build/release/motionlab}")
[ -x "$motionlab" ] || { echo "error: $motionlab: not built (cmake --build --preset release, or set MOTIONLAB)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
git clone -q "$PWD" "$work/repo"
for f in report/runs.tar.xz report/runs-manifest.json; do [ -f "$f" ] && cp "$f" "$work/repo/$f"; done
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
changed=$(git status --porcelain -- report | grep -v '^??' | cut -c4- | grep -v -x -e report/runs.tar.xz -e report/runs-manifest.json || true)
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
  if [ "$update" = 1 ]; then
    echo "$changed" | while read -r f; do cp "$f" "$here/$f"; done
    echo "copied into $here (commit them with the archive)"
    exit 0
  fi
  exit 1
fi
echo "every committed report regenerates byte-identically"
