#!/usr/bin/env bash
# The finished runs behind the committed reports, kept in the repository without their checkpoints.
#
#   scripts/results.sh archive [RUNS_DIR]   copy every finished run folder's small files (metrics, status,
#                                          config, training curves, BEV figure) to report/runs/<run id>/
#   scripts/results.sh restore              copy them back into results/runs (folders that exist there are
#                                          left alone) and import them into results/motionlab.sqlite with
#                                          `motionlab sweep collect` for each sweep with a report in report/
#
# A restored run is done for `sweep run` (it is skipped) and for `report`; it has no checkpoints, so
# `eval RUN_DIR` and `model run` need it trained again. The run folders' data hash must match the dataset's:
# make the data first (`motionlab data synth --out results/data/synth-cpu --profile cpu`, deterministic).
set -euo pipefail
cd "$(dirname "$0")/.."
cmd=${1:-}
runs=results/runs
[ "$cmd" = archive ] && runs=${2:-results/runs}
archive=report/runs
files=(metrics.json status.json config.json config.yaml train.jsonl bev_figure.json)
motionlab=${MOTIONLAB:-build/release/motionlab}

case "$cmd" in
  archive)
    [ -d "$runs" ] || { echo "error: $runs: no run folders" >&2; exit 2; }
    n=0
    for dir in "$runs"/*/; do
      id=$(basename "$dir")
      [ -f "$dir/metrics.json" ] && grep -q '"state": *"done"' "$dir/status.json" 2>/dev/null || continue
      mkdir -p "$archive/$id.tmp"
      for f in "${files[@]}"; do [ -f "$dir/$f" ] && cp "$dir/$f" "$archive/$id.tmp/"; done
      rm -rf "$archive/$id" && mv "$archive/$id.tmp" "$archive/$id"
      n=$((n + 1))
    done
    echo "archived $n finished runs to $archive/ ($(du -sh "$archive" | cut -f1))"
    ;;
  restore)
    [ -d "$archive" ] || { echo "error: $archive: no archived runs" >&2; exit 2; }
    [ -x "$motionlab" ] || { echo "error: $motionlab: not built (cmake --build --preset release, or set MOTIONLAB)" >&2; exit 2; }
    mkdir -p "$runs"
    n=0
    for dir in "$archive"/*/; do
      id=$(basename "$dir")
      [ -e "$runs/$id" ] && continue
      cp -r "$dir" "$runs/$id.tmp" && mv "$runs/$id.tmp" "$runs/$id"
      n=$((n + 1))
    done
    echo "restored $n run folders into $runs/"
    # The sweeps that have a committed report (report/<name>.md), each through the spec that names it.
    for md in report/*.md; do
      name=$(basename "$md" .md)
      [ "$name" = paper ] && continue
      spec=$(grep -l -x "name: $name" sweeps/*.yaml sweeps/*/*.yaml | head -1 || true)
      [ -n "$spec" ] || { echo "warning: no spec under sweeps/ names $name" >&2; continue; }
      "$motionlab" sweep collect "$spec" > /dev/null
    done
    echo "imported into the store; render with: $motionlab report"
    ;;
  *)
    echo "usage: scripts/results.sh archive|restore [RUNS_DIR]" >&2
    exit 2
    ;;
esac
