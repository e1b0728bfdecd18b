#!/usr/bin/env bash
# The paper's tables on the cpu benchmark (issue 42, docs/findings.md), one after another, each run with
# `sweep run --until-decided` (looks at 3 and 5 seeds per row by default) from one binary and one thread count,
# so that every table is one code version: start it from a frozen install (`cmake --install build/release
# --prefix DIR`), not from a build folder that later changes. Kill it at any time: the next start skips
# what is done and resumes the rest (a run in progress resumes from its last epoch).
#
#   MOTIONLAB=/path/to/frozen/bin/motionlab nice -n 15 bash scripts/bench-tables.sh >> results/logs/tables.log 2>&1 &
#
# Order: Table 6 (21 claims), Table 1 (21), Table 7 (23), Table 9 (3), Table 2 (4; Table 1's runs), then
# Table 6 on the paper's recipe (the paper's start, on record). Runs that another code version trained (the
# recipe probe's L1-start rows are Table 1's, 6's and 7's) train again, so no table mixes versions.
# Then: `motionlab report --out report --format md`, and the CPU hours each table took:
# `python3 scripts/cpu_hours.py table6_cpu96 table1_cpu96 table7_cpu96 table9_cpu96 table2_cpu96`.
set -euo pipefail
cd "$(dirname "$0")/.."
motionlab=${MOTIONLAB:-build/release/motionlab}
max_seeds=${MAX_SEEDS:-5}
jobs=${JOBS:-2}
threads=${THREADS_PER_JOB:-1}
tables=${TABLES:-"table6 table1 table7 table9 table2 table6_paper_recipe"}
[ -x "$motionlab" ] || { echo "error: $motionlab: not built (set MOTIONLAB to a frozen install's bin/motionlab)" >&2; exit 2; }
"$motionlab" --version | head -1
for t in $tables; do
  spec=sweeps/cpu96/$t.yaml
  [ -f "$spec" ] || { echo "error: $spec: no such spec" >&2; exit 2; }
  echo "== $(date -u +%FT%TZ) $spec"
  "$motionlab" sweep run "$spec" --until-decided --max-seeds "$max_seeds" --jobs "$jobs" --threads-per-job "$threads" \
    --rerun-on-new-code
done
echo "== $(date -u +%FT%TZ) all tables done"
