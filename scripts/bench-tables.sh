#!/usr/bin/env bash
# The paper's tables on the cpu benchmark (issue 42, docs/findings.md), one after another, each run with
# `sweep run --until-decided` (looks at 3 and 5 seeds per row by default) from one binary and one thread count,
# so that every table is one code version: start it from a frozen install (`cmake --install build/release
# --prefix DIR`), not from a build folder that later changes. Kill it at any time: the next start skips
# what is done and resumes the rest (a run in progress resumes from its last epoch).
#
#   mkdir -p results/logs && nice -n 15 bash scripts/bench-tables.sh >> results/logs/tables.log 2>&1 &
#
# On a new machine it builds the frozen install of the tables' commit (scripts/frozen-install.sh), restores the
# archived runs (scripts/results.sh restore) and generates the worlds it needs; before a session ends, archive
# what finished (`scripts/results.sh archive`) and commit report/runs.tar.xz, so the next one resumes there
# (and once an hour or so during it: a machine can end without warning, and what is not committed goes with it).
#
# Order: the Waymo table (issue 44; sweeps/cpu/table_waymo.yaml), Table 6 (21 claims), Table 1 (21), Table 7
# (23), Table 9 (3), Table 2 (4; Table 1's runs), then Table 6 on the paper's recipe (the paper's start, on
# record). Runs that another code version trained (the recipe probe's L1-start rows are Table 1's, 6's and
# 7's) train again, so no table mixes versions.
# Then: `motionlab report --out report --format md`, and the CPU hours each table took:
# `python3 scripts/cpu_hours.py table_waymo_cpu table6_cpu96 table1_cpu96 table7_cpu96 table9_cpu96 table2_cpu96`.
set -euo pipefail
cd "$(dirname "$0")/.."
# The tables' code version (issue 42/44): every table is trained by this commit's frozen install, rebuilt by
# scripts/frozen-install.sh on a new machine (same commit, same code version). Set MOTIONLAB to override.
commit=${TABLES_COMMIT:-d35b8cb}
motionlab=${MOTIONLAB:-$(bash scripts/frozen-install.sh "$commit")}
max_seeds=${MAX_SEEDS:-5}
jobs=${JOBS:-2}
threads=${THREADS_PER_JOB:-1}
tables=${TABLES:-"cpu/table_waymo cpu96/table6 cpu96/table1 cpu96/table7 cpu96/table9 cpu96/table2 cpu96/table6_paper_recipe"}
[ -x "$motionlab" ] || { echo "error: $motionlab: not built (set MOTIONLAB to a frozen install's bin/motionlab)" >&2; exit 2; }
"$motionlab" --version | head -1
# The runs archived by an earlier session (report/runs.tar.xz) count as done where their dataset is here: on a
# machine without a store only (a live store knows more than the archive: the runs moved aside to retrain).
# The restore reads the archive's manifest with a binary that knows it (this checkout's build, when built).
restorer=$motionlab
[ -x build/release/motionlab ] && build/release/motionlab sweep collect --help 2>/dev/null | grep -q -- --manifest &&
  restorer=build/release/motionlab
if [ -f report/runs.tar.xz ] && [ ! -f results/motionlab.sqlite ]; then
  MOTIONLAB=$restorer bash scripts/results.sh restore | tail -2
fi
for t in $tables; do
  case $t in */*) spec=sweeps/$t.yaml ;; *) spec=sweeps/cpu96/$t.yaml ;; esac
  [ -f "$spec" ] || { echo "error: $spec: no such spec" >&2; exit 2; }
  # The worlds are generated here (deterministic from their seed: the same data hash on every machine).
  case $t in
    *waymo*) world=results/data/waymo-cpu96 fmt=(--format waymo) ;;
    *) world=results/data/synth-cpu96 fmt=() ;;
  esac
  if [ ! -f "$world/synth.json" ]; then
    echo "== $(date -u +%FT%TZ) data synth ${fmt[*]} --profile cpu --out $world"
    "$motionlab" data synth "${fmt[@]}" --profile cpu --out "$world" --overwrite
  fi
  echo "== $(date -u +%FT%TZ) $spec"
  "$motionlab" sweep run "$spec" --until-decided --max-seeds "$max_seeds" --jobs "$jobs" --threads-per-job "$threads" \
    --rerun-on-new-code
done
echo "== $(date -u +%FT%TZ) all tables done"
