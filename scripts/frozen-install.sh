#!/usr/bin/env bash
# A frozen install of one commit, for experiments that span sessions (scripts/bench-tables.sh): every run of a
# table must come from one code version, and a build folder that follows main changes version with each commit.
#
#   scripts/frozen-install.sh COMMIT        prints the install's bin/motionlab (building it if missing)
#
# The commit is checked out with `git worktree` into .cache/frozen/src-SHA (clean, so its code version is the
# commit's 12 hex digits, without a "+diff" suffix), built with the release preset (only the two executables)
# and installed into .cache/frozen/SHA. The build uses -march=native: on another CPU kind (a new machine) run it
# again; an install whose binary no longer starts here is rebuilt. Progress goes to stderr, the path to stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -eq 1 ] || { echo "usage: scripts/frozen-install.sh COMMIT" >&2; exit 2; }
sha=$(git rev-parse --verify --quiet "$1^{commit}") || { echo "error: $1: no such commit in $(pwd)" >&2; exit 2; }
short=${sha:0:12}
root=$PWD/.cache/frozen
prefix=$root/$short
bin=$prefix/bin/motionlab
names_commit() { [ -x "$bin" ] && case "$("$bin" --version 2>/dev/null | head -1)" in *"$short"*) true ;; *) false ;; esac; }
if names_commit; then echo "$bin"; exit 0; fi
src=$root/src-$short
mkdir -p "$root"
if [ ! -d "$src" ]; then
  git worktree prune
  git worktree add --detach "$src" "$sha" >&2
fi
[ -z "$(git -C "$src" status --porcelain)" ] || { echo "error: $src: the worktree has changes; remove it (git worktree remove --force $src)" >&2; exit 2; }
echo "frozen-install: building $short in $src (release, $(nproc) jobs)" >&2
(cd "$src" && cmake --preset release -DMOTIONLAB_BUILD_TESTS=OFF -DMOTIONLAB_BUILD_BENCH=OFF -DMOTIONLAB_PYTHON=OFF > /dev/null &&
  cmake --build --preset release -j "$(nproc)" --target motionlab motionlab-torch >&2 &&
  cmake --install build/release --prefix "$prefix.tmp" > /dev/null)
rm -rf "$prefix" && mv "$prefix.tmp" "$prefix"
names_commit || { echo "error: $bin: --version does not name $short" >&2; exit 1; }
echo "$bin"
