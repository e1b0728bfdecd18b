#!/usr/bin/env bash
# Prints the run id of every job and the cache folder (its name carries the data hash) of every committed
# sweep spec, as the given binary computes them: run it with the binary from before a refactor and from
# after, and diff the two outputs (docs/extending.md, "Run ids and cache keys do not move").
#   bash scripts/check-ids.sh OLD/motionlab > before.txt; bash scripts/check-ids.sh build/release/motionlab > after.txt
set -euo pipefail
bin="$(realpath "${1:?usage: check-ids.sh MOTIONLAB_BINARY}")"
cd "$(dirname "$0")/.."
db="$(mktemp -d)"
trap 'rm -rf "$db"' EXIT
for f in sweeps/*.yaml sweeps/*/*.yaml; do
  echo "== $f"
  "$bin" sweep plan "$f" --db "$db/plan.sqlite" | awk '$1 == "cache" { print $1, $2; next } NF > 2 && $1 != "" { print $2 }' | sort -u
  rm -f "$db"/plan.sqlite*
done
