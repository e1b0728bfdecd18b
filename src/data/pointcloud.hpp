// nuScenes LIDAR_TOP point files (.pcd.bin): headerless little-endian float32, 5 values per point
// (x, y, z, intensity, ring), in the sensor frame.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace motionlab::data {

struct PointCloud {
  std::vector<float> xyz;        // 3 per point
  std::vector<float> intensity;  // 1 per point
  std::vector<float> ring;       // 1 per point (0..31 on the HDL-32E)
  std::size_t size() const { return intensity.size(); }
};

// Reads a .pcd.bin (fields = 5), or a KITTI velodyne .bin (fields = 4: x, y, z, reflectance; ring 0).
// InputError naming the file when its size is not a whole number of points, when it is empty, or when a
// coordinate is not finite.
// The largest point file read_pcd_bin takes (a nuScenes sweep is about 1 MB, a 64-beam frame a few MB).
constexpr std::uint64_t kMaxPointFileBytes = std::uint64_t(256) << 20;
PointCloud read_pcd_bin(const std::filesystem::path& path, int fields = 5);
PointCloud parse_pcd_bin(const std::string& bytes, const std::string& name, int fields = 5);
// 5 for a name ending in .pcd.bin (nuScenes), 4 otherwise (KITTI's .bin).
int point_fields_of(const std::filesystem::path& path);
std::string serialize_pcd_bin(const PointCloud& cloud);

}  // namespace motionlab::data
