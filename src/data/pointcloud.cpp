#include "data/pointcloud.hpp"

#include <cmath>
#include <cstring>

#include "core/error.hpp"
#include "core/fs.hpp"

namespace motionlab::data {

PointCloud parse_pcd_bin(const std::string& bytes, const std::string& name, int fields) {
  if (fields != 4 && fields != 5) throw InputError(name + ": point files hold 4 or 5 float32 per point, not " + std::to_string(fields));
  const std::size_t kStride = std::size_t(fields) * sizeof(float);
  if (bytes.size() % kStride != 0)
    throw InputError(name + ": " + std::to_string(bytes.size()) + " bytes is not a whole number of " + std::to_string(kStride) +
                     "-byte points (" + (fields == 5 ? "x, y, z, intensity, ring" : "x, y, z, reflectance") +
                     " float32): truncated or not a " + (fields == 5 ? "nuScenes .pcd.bin" : "KITTI velodyne .bin"));
  const std::size_t n = bytes.size() / kStride;
  if (n == 0) throw InputError(name + ": empty sweep (no points)");
  PointCloud c;
  c.xyz.resize(3 * n);
  c.intensity.resize(n);
  c.ring.resize(n);
  const char* p = bytes.data();
  for (std::size_t i = 0; i < n; ++i) {
    float v[5] = {0, 0, 0, 0, 0};
    std::memcpy(v, p + i * kStride, kStride);
    if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
      throw InputError(name + ": point " + std::to_string(i) + " has a non-finite coordinate");
    c.xyz[3 * i] = v[0];
    c.xyz[3 * i + 1] = v[1];
    c.xyz[3 * i + 2] = v[2];
    c.intensity[i] = v[3];
    c.ring[i] = v[4];
  }
  return c;
}

PointCloud read_pcd_bin(const std::filesystem::path& path, int fields) {
  return parse_pcd_bin(read_file(path, kMaxPointFileBytes), path.string(), fields);
}

int point_fields_of(const std::filesystem::path& path) {
  const std::string n = path.filename().string();
  return n.size() >= 8 && n.compare(n.size() - 8, 8, ".pcd.bin") == 0 ? 5 : 4;
}

std::string serialize_pcd_bin(const PointCloud& c) {
  std::string out(c.size() * 20, '\0');
  for (std::size_t i = 0; i < c.size(); ++i) {
    const float v[5] = {c.xyz[3 * i], c.xyz[3 * i + 1], c.xyz[3 * i + 2], c.intensity[i], c.ring[i]};
    std::memcpy(out.data() + i * 20, v, 20);
  }
  return out;
}

}  // namespace motionlab::data
