#include "data/bev.hpp"

namespace motionlab::data {

std::vector<std::uint8_t> voxelize(const float* xyz, std::size_t n, const BevGrid& g) {
  const std::int64_t h = g.size_x(), w = g.size_y(), c = g.size_z();
  std::vector<std::uint8_t> occ(std::size_t(h * w * c), 0);
  for (std::size_t i = 0; i < n; ++i) {
    const float x = xyz[3 * i], y = xyz[3 * i + 1], z = xyz[3 * i + 2];
    if (!g.contains(x, y, z)) continue;
    const std::int64_t ix = g.index_x(x), iy = g.index_y(y), iz = g.index_z(z);
    // The strict crop keeps indices in range except where hi is a multiple of the voxel size from below
    // and rounding lands exactly on the edge; guard anyway.
    if (ix < 0 || ix >= h || iy < 0 || iy >= w || iz < 0 || iz >= c) continue;
    occ[std::size_t((ix * w + iy) * c + iz)] = 1;
  }
  return occ;
}

std::vector<std::uint8_t> non_empty_cells(const float* xyz, std::size_t n, const BevGrid& g) {
  const std::int64_t h = g.size_x(), w = g.size_y();
  std::vector<std::uint8_t> m(std::size_t(h * w), 0);
  for (std::size_t i = 0; i < n; ++i) {
    const float x = xyz[3 * i], y = xyz[3 * i + 1], z = xyz[3 * i + 2];
    if (!g.contains(x, y, z)) continue;
    const std::int64_t ix = g.index_x(x), iy = g.index_y(y);
    if (ix < 0 || ix >= h || iy < 0 || iy >= w) continue;
    m[std::size_t(ix * w + iy)] = 1;
  }
  return m;
}

}  // namespace motionlab::data
