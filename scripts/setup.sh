#!/usr/bin/env bash
# Installs the Debian packages motionlab needs, only when some are missing (a fast no-op otherwise).
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build ccache git
  libtorch-dev          # LibTorch 1.13 (CPU): models, autograd, oneDNN convolutions
  libgloo-dev           # headers of the Gloo inside LibTorch: data-parallel training (`train --nproc`)
  libeigen3-dev         # rigid transforms, small linear algebra (RANSAC planes)
  libnanoflann-dev      # KD-tree nearest neighbours for the Chamfer losses
  libyaml-cpp-dev       # configs and sweep specs
  libsqlite3-dev        # results store
  zlib1g-dev            # Waymo range images (zlib-compressed matrices)
  libfmt-dev libspdlog-dev
  nlohmann-json3-dev    # JSON for configs, metrics and small tables (sorted keys -> canonical hashes)
  libsimdjson-dev       # on-demand parsing of the large nuScenes tables (hundreds of MB)
  libcli11-dev          # command line
  libgtest-dev libbenchmark-dev
  gnuplot-nox           # report figures (PNG and SVG)
  slurm-wlm munge       # `sweep submit|collect`; the tests start a private one-node cluster
  clang libclang-rt-14-dev  # libFuzzer for the fuzz targets of the readers (the fuzz preset)
  python3-torch pybind11-dev python3-numpy  # the Python loss module (`import motionlab`, docs/python.md)
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "setup: installing ${#missing[@]} missing Debian packages: ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup: done" >&2
