#!/usr/bin/env bash
# The Debian package and the CMake package: `cpack -G DEB` in the build folder, the .deb's metadata and
# contents, then, unpacked with `dpkg-deb -x` into a temporary root (nothing installed into /): a ten-line
# consumer project built against it with find_package(motionlab) computes one RCCD value, the packaged Python
# module computes the same value, and the packaged binaries run (list, and `loss eval`, which execs
# motionlab-torch). Usage: test_package.sh BUILD_DIR SOURCE_DIR PYTHON
set -euo pipefail
build="$(cd "$1" && pwd)"
src="$(cd "$2" && pwd)"
python="${3:-/usr/bin/python3}"
tmp="$(mktemp -d "${TMPDIR:-/tmp}/motionlab_package.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
fail() { echo "package: $*" >&2; exit 1; }

(cd "$build" && cpack -G DEB -B "$tmp/pkg") >"$tmp/cpack.log" 2>&1 || { cat "$tmp/cpack.log"; fail "cpack failed"; }
version="$(sed -n 's/^project(motionlab VERSION \([0-9.]*\).*/\1/p' "$src/CMakeLists.txt")"
deb="$tmp/pkg/motionlab_${version}_amd64.deb"
[ -f "$deb" ] || fail "no $(basename "$deb") in: $(ls "$tmp/pkg")"
info="$(dpkg-deb -f "$deb" Package Version Architecture Depends)"
for want in "Package: motionlab" "Version: $version" "Architecture: amd64" "libtorch1.13" "libyaml-cpp" "libsqlite3" "python3-torch"; do
  grep -q "$want" <<<"$info" || fail "the control file lacks '$want':"$'\n'"$info"
done
contents="$(dpkg-deb -c "$deb")"
for f in ./usr/bin/motionlab ./usr/bin/motionlab-torch ./usr/lib/cmake/motionlab/motionlabConfig.cmake \
         ./usr/lib/cmake/motionlab/motionlabTargets.cmake ./usr/include/motionlab/loss/motion_loss.hpp \
         ./usr/include/motionlab/store/store.hpp ./usr/share/motionlab/experiments/profiles/cpu.yaml \
         ./usr/share/doc/motionlab/README.md ./usr/lib/python3/dist-packages/motionlab.; do
  grep -q " $f" <<<"$contents" || fail "$f is not in the package"
done
ls "$build"/lib*.a >/dev/null
dpkg-deb -x "$deb" "$tmp/root"
root="$tmp/root/usr"

# A consumer project of the CMake package.
mkdir -p "$tmp/consumer"
cat >"$tmp/consumer/CMakeLists.txt" <<'CMAKE'
cmake_minimum_required(VERSION 3.22)
project(consumer CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(motionlab 0.1 REQUIRED)
add_executable(rccd main.cpp)
target_link_libraries(rccd PRIVATE motionlab::losses)
CMAKE
cat >"$tmp/consumer/main.cpp" <<'CPP'
#include <cstdio>
#include "loss/motion_loss.hpp"
int main() {
  motionlab::data::BevGrid grid;  // 16 x 16 cells of 0.5 m
  grid.x_range = grid.y_range = {-4.0, 4.0};
  grid.voxel = {0.5, 0.5, 0.4};
  const auto cur = torch::arange(36, torch::kFloat32).reshape({12, 3}).div(12.0) - 1.0;
  const motionlab::loss::MotionLossSample s{cur - 0.3, cur, cur + 0.3};
  const auto r = motionlab::loss::motion_loss(torch::full({1, 2, 16, 16}, 0.1), {s},
                                              motionlab::loss::loss_presets().get("rccd").options, grid, 1, 1);
  std::printf("%.9g\n", r.total.item<double>());
}
CPP
cmake -S "$tmp/consumer" -B "$tmp/consumer/build" -G Ninja -DCMAKE_PREFIX_PATH="$root" -DCMAKE_BUILD_TYPE=Release \
  >"$tmp/consumer.log" 2>&1 || { cat "$tmp/consumer.log"; fail "the consumer project does not configure"; }
grep -q "$root/lib/cmake/motionlab" "$tmp/consumer/build/CMakeCache.txt" || fail "the consumer found another motionlab"
cmake --build "$tmp/consumer/build" >>"$tmp/consumer.log" 2>&1 || { cat "$tmp/consumer.log"; fail "the consumer project does not build"; }
cxx="$("$tmp/consumer/build/rccd")"

# The packaged Python module: the same value.
py="$(PYTHONPATH="$root/lib/python3/dist-packages" "$python" -c '
import torch, motionlab
cur = torch.arange(36, dtype=torch.float32).reshape(12, 3) / 12.0 - 1.0
t, _ = motionlab.motion_loss(torch.full((1, 2, 16, 16), 0.1), cur - 0.3, cur, cur + 0.3, preset="rccd",
                             x_range=[-4, 4], y_range=[-4, 4], voxel_size=[0.5, 0.5, 0.4])
print("%.9g" % t.item(), motionlab.__file__)')"
[ "${py%% *}" = "$cxx" ] || fail "the Python module says ${py%% *}, the C++ consumer $cxx"
[[ "$py" == *"$root/lib/python3/dist-packages/"* ]] || fail "python imported another module: $py"

# The packaged binaries, run from the unpacked root (share/motionlab beside bin/).
"$root/bin/motionlab" list penalty | grep -q '^penalty:' || fail "the packaged motionlab does not list"
"$root/bin/motionlab" loss eval --loss ccd_cvpr --inputs "$src/tests/data/golden/reference-seed0" --out "$tmp/eval/r.json" \
  >/dev/null || fail "the packaged motionlab does not run loss eval"
echo "package: ok ($(du -h "$deb" | cut -f1) $(basename "$deb"), RCCD $cxx from C++ and Python)"
