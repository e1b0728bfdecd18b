#!/usr/bin/env bash
# The checks of a GPU machine (issue 24), in one run: on a machine with an NVIDIA GPU and a PyTorch
# installation but no package registry, unpacks the Debian packages of .device-debs/ (fetched beforehand
# with scripts/device-deps.sh) into a prefix, configures and builds motionlab against PyTorch's LibTorch,
# runs the CUDA tests (the loss and its gradient on the GPU against the CPU, a model forward/backward,
# a one-rank NCCL group; a tiny training on cuda that evaluates, and one of two ranks sharing the GPU) and prints the benchmark lines (the paper-profile training step,
# fp32 and bf16, with its data-wait share; the 12k-point loss on the GPU against the CPU).
# Usage: scripts/device-check.sh [DEBS_DIR]   (writes build/device/ and build/device-prefix/)
set -euo pipefail
cd "$(dirname "$0")/.."
debs="${1:-.device-debs}"
start=$(date +%s)
say() { echo "device-check [$(( $(date +%s) - start )) s]: $*"; }

command -v nvidia-smi >/dev/null && nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader || true
torch_prefix=$(python3 -c 'import torch; print(torch.utils.cmake_prefix_path)')
say "PyTorch $(python3 -c 'import torch; print(torch.__version__, "cuda", torch.version.cuda)') at $torch_prefix"

prefix="$PWD/build/device-prefix"
if [ ! -f "$prefix/.unpacked" ]; then
  ls "$debs"/*.deb >/dev/null 2>&1 || { echo "device-check: no .deb files in $debs (run scripts/device-deps.sh first)" >&2; exit 2; }
  rm -rf "$prefix" && mkdir -p "$prefix"
  for d in "$debs"/*.deb; do dpkg -x "$d" "$prefix"; done
  touch "$prefix/.unpacked"
  say "unpacked $(ls "$debs"/*.deb | wc -l) packages into $prefix"
fi
arch=x86_64-linux-gnu
export LD_LIBRARY_PATH="$prefix/usr/lib/$arch${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"

generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
# NCCL's header: pip's nvidia-nccl package (nvidia/nccl/include or nvidia/cu*/include), else NCCL_HOME.
nccl_inc=$(python3 - <<'PY' 2>/dev/null || true
import glob, os, site
roots = site.getsitepackages() + [site.getusersitepackages()]
try:
    import torch  # the folder torch itself sits in first (a venv, conda, dist-packages)
    roots.insert(0, os.path.dirname(os.path.dirname(torch.__file__)))
except ImportError:
    pass
for r in roots:
    for h in sorted(glob.glob(os.path.join(r, "nvidia", "**", "nccl.h"), recursive=True)):
        print(os.path.dirname(h)); raise SystemExit
PY
)
say "nccl.h: ${nccl_inc:-not found in the Python packages}"
configure() {
  cmake -S . -B build/device "${generator[@]}" -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_PREFIX_PATH="$torch_prefix;$prefix/usr" -DCMAKE_LIBRARY_ARCHITECTURE=$arch \
    -DCMAKE_IGNORE_PREFIX_PATH=/usr -DMOTIONLAB_BUILD_BENCH=ON -DMOTIONLAB_PYTHON=OFF -DMOTIONLAB_NCCL_INCLUDE_DIR="$nccl_inc" "$@" \
    > build/device-configure.log 2>&1 || { tail -30 build/device-configure.log; exit 1; }
  grep -E "NCCL|gloo" build/device-configure.log | head -3 || true
}
build() {
  cmake --build build/device -j "$(nproc)" --target motionlab motionlab_torch_tests bench_model bench_loss > build/device-build.log 2>&1
}
configure
say "configured (build/device-configure.log)"
if ! build; then
  grep -m 20 -B2 -A6 "error" build/device-build.log
  # The NCCL file passed its trial build; should the rest not, build without NCCL so the GPU checks run.
  say "build failed; again without NCCL"
  configure -DMOTIONLAB_NCCL=OFF
  build || { grep -m 20 -B2 -A6 "error" build/device-build.log; exit 1; }
fi
say "built"
build/device/motionlab --version

# The CUDA tests (they skip, saying so, without a GPU) and the CPU tests they lean on.
build/device/tests/motionlab_torch_tests --gtest_filter='Cuda*:SyncBatchNorm.*:MotionLoss.DenseNeighbour*:DenseNeighbours.*' 2>&1 | tail -40
say "tests done"

# A tiny training on the GPU, trained and evaluated end to end.
tiny="build/device/tiny"
rm -rf "$tiny" && mkdir -p "$tiny"
build/device/motionlab data synth --out "$tiny/data" --profile tiny > "$tiny/synth.log" 2>&1
build/device/motionlab data prepare --profile tiny --dataset "$tiny/data" runtime.cache_dir="$tiny/cache" > "$tiny/prepare.log" 2>&1
build/device/motionlab train experiments/tiny/weakmotion_fb.yaml data.dataset="$tiny/data" runtime.cache_dir="$tiny/cache" \
  runtime.runs_dir="$tiny/runs" runtime.device=cuda 2>&1 | grep -v "^\[" | tail -12
say "tiny training on cuda done"

# Two ranks on the one GPU (auto: they share it, so Gloo reduces; NCCL wants a GPU a rank).
build/device/motionlab train experiments/tiny/weakmotion_fb.yaml data.dataset="$tiny/data" runtime.cache_dir="$tiny/cache" \
  runtime.runs_dir="$tiny/runs2" runtime.device=cuda --nproc 2 --dist-timeout 120 > "$tiny/ranks2.log" 2>&1 || true
grep -E "collectives over|training on|error" "$tiny/ranks2.log" | head -4 || true
grep -A3 "^test:" "$tiny/ranks2.log" || true
say "two-rank tiny training on cuda done"

build/device/tests/bench_model --benchmark_filter='BM_TrainStep/paper_cuda|BM_TrainStep/paper/' 2>&1 | grep -E "^BM_|^---|Benchmark"
build/device/tests/bench_loss --benchmark_filter='BM_RCCDSmooth(Cuda)?/12000' 2>&1 | grep -E "^BM_|Benchmark"
say "done"
