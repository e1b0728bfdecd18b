// The BEV grid: extents, voxel size and the exact index rule of the reference (float64 division of the
// float32 coordinate, idx = floor(p / vs) - floor(lo / vs), strict crop lo < p < hi).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

namespace motionlab::data {

struct BevGrid {
  std::array<double, 2> x_range{-32.0, 32.0};
  std::array<double, 2> y_range{-32.0, 32.0};
  std::array<double, 2> z_range{-3.0, 2.0};
  std::array<double, 3> voxel{0.25, 0.25, 0.4};

  static std::int64_t offset(double lo, double vs) { return std::int64_t(std::floor(lo / vs)); }
  static std::int64_t dim(double lo, double hi, double vs) {
    return std::int64_t(std::ceil(hi / vs)) - 1 - offset(lo, vs) + 1;
  }
  std::int64_t size_x() const { return dim(x_range[0], x_range[1], voxel[0]); }  // H (first axis)
  std::int64_t size_y() const { return dim(y_range[0], y_range[1], voxel[1]); }  // W
  std::int64_t size_z() const { return dim(z_range[0], z_range[1], voxel[2]); }  // C (height bins)

  // Strict crop on all three axes, applied to the float32 coordinates.
  bool contains(float x, float y, float z) const {
    return double(x) > x_range[0] && double(x) < x_range[1] && double(y) > y_range[0] && double(y) < y_range[1] &&
           double(z) > z_range[0] && double(z) < z_range[1];
  }
  std::int64_t index_x(float x) const { return std::int64_t(std::floor(double(x) / voxel[0])) - offset(x_range[0], voxel[0]); }
  std::int64_t index_y(float y) const { return std::int64_t(std::floor(double(y) / voxel[1])) - offset(y_range[0], voxel[1]); }
  std::int64_t index_z(float z) const { return std::int64_t(std::floor(double(z) / voxel[2])) - offset(z_range[0], voxel[2]); }

  // Cell (i, j) of a point, clamped to the grid (only in-range points should get here; clamp anyway).
  std::int64_t cell_x(float x) const { return clamp(index_x(x), size_x()); }
  std::int64_t cell_y(float y) const { return clamp(index_y(y), size_y()); }

 private:
  static std::int64_t clamp(std::int64_t v, std::int64_t n) { return v < 0 ? 0 : (v >= n ? n - 1 : v); }
};

}  // namespace motionlab::data
