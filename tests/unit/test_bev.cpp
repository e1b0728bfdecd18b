// The BEV index rule of the reference and voxelisation against a brute-force oracle.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "data/bev.hpp"

using namespace motionlab::data;

TEST(BevGrid, PaperDimensionsAndIndexRule) {
  const BevGrid g;
  EXPECT_EQ(g.size_x(), 256);
  EXPECT_EQ(g.size_y(), 256);
  EXPECT_EQ(g.size_z(), 13);
  EXPECT_EQ(g.index_x(0.0f), 128);
  EXPECT_EQ(g.index_x(-0.01f), 127);
  EXPECT_EQ(g.index_x(-32.0f + 1e-5f), 0);
  EXPECT_EQ(g.index_y(31.99f), 255);
  // The float32 nearest to -2.8 is -2.79999995: k = 1, not 0 (float64 division of the float32 value).
  EXPECT_EQ(g.index_z(-2.8f), 1);
  EXPECT_EQ(g.index_z(-2.81f), 0);
  EXPECT_EQ(g.index_z(1.6f), 12);
  // The crop is strict on both ends.
  EXPECT_FALSE(g.contains(-32.0f, 0, 0));
  EXPECT_FALSE(g.contains(0, 32.0f, 0));
  EXPECT_FALSE(g.contains(0, 0, 2.0f));
  EXPECT_FALSE(g.contains(0, 0, -3.0f));
  EXPECT_TRUE(g.contains(-31.999f, 31.999f, 1.999f));
}

TEST(BevGrid, WaymoZOffset) {
  BevGrid g;
  g.z_range = {-1.0, 4.0};
  EXPECT_EQ(g.size_z(), 13);
  EXPECT_EQ(g.index_z(0.0f), 3);  // -floor(-1 / 0.4) = 3
}

TEST(Voxelize, MatchesABruteForceOracle) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-40, 40), uz(-4, 3);
  std::vector<float> pts;
  for (int i = 0; i < 5000; ++i) pts.insert(pts.end(), {u(rng), u(rng), uz(rng)});
  pts.insert(pts.end(), {-32.f, 0.f, 0.f, 0.f, 0.f, -2.8f, 31.875f, 31.875f, 1.99f});
  BevGrid g;
  const auto occ = voxelize(pts.data(), pts.size() / 3, g);
  std::vector<std::uint8_t> want(occ.size(), 0), cells(256 * 256, 0);
  for (std::size_t i = 0; i < pts.size() / 3; ++i) {
    const double x = pts[3 * i], y = pts[3 * i + 1], z = pts[3 * i + 2];
    if (!(x > -32 && x < 32 && y > -32 && y < 32 && z > -3 && z < 2)) continue;
    const int ix = int(std::floor(x / 0.25)) + 128, iy = int(std::floor(y / 0.25)) + 128,
              iz = int(std::floor(z / 0.4)) + 8;
    want[std::size_t((ix * 256 + iy) * 13 + iz)] = 1;
    cells[std::size_t(ix * 256 + iy)] = 1;
  }
  EXPECT_EQ(occ, want);
  EXPECT_EQ(non_empty_cells(pts.data(), pts.size() / 3, g), cells);
  EXPECT_EQ(want[std::size_t((128 * 256 + 128) * 13 + 1)], 1);  // the -2.8 point in bin 1
}
