// .pcd.bin reading on the real nuScenes fixtures, and its rejections.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "data/pointcloud.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::data;

namespace {
std::filesystem::path fixture(const std::string& rel) { return test::data_path("real/" + rel); }
std::string error_of(const std::string& bytes) {
  return test::input_error_of([&] { parse_pcd_bin(bytes, "s.pcd.bin"); });
}
}  // namespace

TEST(PointCloud, ReadsTheRealFixtures) {
  const auto full = read_pcd_bin(fixture(
      "mmdet3d-nuscenes-demo/n015-2018-07-24-11-22-45+0800__LIDAR_TOP__1532402927647951.pcd.bin"));
  EXPECT_EQ(full.size(), 34688u);
  float max_ring = 0, max_range = 0;
  for (std::size_t i = 0; i < full.size(); ++i) {
    max_ring = std::max(max_ring, full.ring[i]);
    max_range = std::max(max_range, std::hypot(full.xyz[3 * i], full.xyz[3 * i + 1]));
  }
  EXPECT_EQ(max_ring, 31.f);
  EXPECT_GT(max_range, 90.f);
  const auto key = read_pcd_bin(fixture(
      "mmdet3d-nuscenes-tests/samples/LIDAR_TOP/n015-2018-08-02-17-16-37+0800__LIDAR_TOP__1533201470948018.pcd.bin"));
  EXPECT_EQ(key.size(), 40u);
  const auto sweep = read_pcd_bin(fixture(
      "mmdet3d-nuscenes-tests/sweeps/LIDAR_TOP/n008-2018-09-18-12-07-26-0400__LIDAR_TOP__1537287083900561.pcd.bin"));
  EXPECT_EQ(sweep.size(), 400u);
  // The 100-point file is the first 2000 bytes of the 400-point one (fixture README).
  const auto head = read_pcd_bin(fixture(
      "mmdet3d-nuscenes-tests/sweeps/LIDAR_TOP/n015-2018-08-02-17-16-37+0800__LIDAR_TOP__1533201470898274.pcd.bin"));
  ASSERT_EQ(head.size(), 100u);
  for (std::size_t i = 0; i < 300; ++i) EXPECT_EQ(head.xyz[i], sweep.xyz[i]);
  // Round trip.
  EXPECT_EQ(serialize_pcd_bin(sweep), read_file(fixture(
      "mmdet3d-nuscenes-tests/sweeps/LIDAR_TOP/n008-2018-09-18-12-07-26-0400__LIDAR_TOP__1537287083900561.pcd.bin")));
}

TEST(PointCloud, RejectsOddSizesEmptySweepsAndNonFiniteCoordinates) {
  const std::string good(40, '\0');
  EXPECT_NE(error_of(good.substr(0, 39)).find("s.pcd.bin: 39 bytes is not a whole number of 20-byte points"),
            std::string::npos);
  EXPECT_NE(error_of("").find("s.pcd.bin: empty sweep"), std::string::npos);
  std::string bad = good;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(bad.data() + 20 + 8, &nan, 4);
  EXPECT_NE(error_of(bad).find("s.pcd.bin: point 1 has a non-finite coordinate"), std::string::npos);
  EXPECT_EQ(error_of(good), "<no error>");
  try {
    read_pcd_bin("/nonexistent/x.pcd.bin");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.pcd.bin: no such file"), std::string::npos);
  }
}
