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

// Reads a .pcd.bin. InputError naming the file when its size is not a whole number of 20-byte points,
// when it is empty, or when a coordinate is not finite.
PointCloud read_pcd_bin(const std::filesystem::path& path);
PointCloud parse_pcd_bin(const std::string& bytes, const std::string& name);
std::string serialize_pcd_bin(const PointCloud& cloud);

}  // namespace motionlab::data
