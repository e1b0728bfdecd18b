#!/usr/bin/env bash
# Fetches the Debian packages (.deb) that the GPU build needs besides LibTorch into DIR (default
# .device-debs/, ignored by git), for a machine without a package registry: scripts/device-check.sh
# unpacks them there into a prefix with `dpkg -x` (never into /). Run here, on Debian 12, with network.
set -euo pipefail
cd "$(dirname "$0")/.."
dir="${1:-.device-debs}"
mkdir -p "$dir"
cd "$dir"
PACKAGES=(
  libyaml-cpp-dev libyaml-cpp0.7 libfmt-dev libfmt9 libspdlog-dev libspdlog1.10 libcli11-dev
  libsqlite3-dev libsqlite3-0 libsimdjson-dev libsimdjson14 nlohmann-json3-dev libeigen3-dev
  libnanoflann-dev libgtest-dev libbenchmark-dev libbenchmark1debian zlib1g-dev zlib1g
)
apt-get download "${PACKAGES[@]}" 2>&1 | grep -v "^W: Download is performed unsandboxed" || true
n=$(ls ./*.deb | wc -l)
echo "device-deps: $n packages in $PWD ($(du -sh . | cut -f1))"
