// RANSAC ground segmentation: a known plane under clutter, determinism, the selection rule, the
// no-plane fallback, and the real nuScenes sweep.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "data/pointcloud.hpp"
#include "geometry/ransac.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::geometry;

namespace {
// A tilted road (2 degrees about x) 1.84 m below the sensor, walls and boxes above it.
std::vector<float> scene(std::uint64_t seed, std::vector<std::uint8_t>* truth) {
  std::mt19937 rng{static_cast<unsigned>(seed)};
  std::uniform_real_distribution<float> u(-30, 30);
  std::normal_distribution<float> noise(0, 0.03f);
  const double tilt = 2.0 * M_PI / 180;
  std::vector<float> p;
  for (int i = 0; i < 20000; ++i) {
    const float x = u(rng), y = u(rng);
    p.insert(p.end(), {x, y, float(-1.84 + std::tan(tilt) * y) + noise(rng)});
    truth->push_back(1);
  }
  std::uniform_real_distribution<float> h(-0.8f, 1.5f);
  for (int i = 0; i < 8000; ++i) {
    p.insert(p.end(), {u(rng), 15.f + noise(rng), h(rng)});  // a wall
    truth->push_back(0);
  }
  std::uniform_real_distribution<float> box(-1.2f, 0.0f);
  for (int i = 0; i < 3000; ++i) {
    p.insert(p.end(), {5.f + noise(rng) * 30, -6.f + noise(rng) * 30, box(rng)});  // a car body
    truth->push_back(0);
  }
  return p;
}
}  // namespace

TEST(Ransac, FindsTheGroundUnderClutter) {
  std::vector<std::uint8_t> truth;
  const auto p = scene(1, &truth);
  const GroundResult r = segment_ground(p.data(), p.size() / 3, GroundOptions{}, 2);
  ASSERT_TRUE(r.found);
  EXPECT_NEAR(std::acos(r.plane[2]) * 180 / M_PI, 2.0, 1.0);
  EXPECT_NEAR(-r.plane[3] / r.plane[2], -1.84, 0.15);
  std::int64_t tp = 0, fp = 0, fn = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    tp += r.mask[i] && truth[i];
    fp += r.mask[i] && !truth[i];
    fn += !r.mask[i] && truth[i];
  }
  EXPECT_GT(double(tp) / double(tp + fn), 0.98);  // recall
  EXPECT_GT(double(tp) / double(tp + fp), 0.95);  // precision (car bottoms within 0.4 m count as ground)
}

TEST(Ransac, DeterministicAndIndependentOfThreads) {
  std::vector<std::uint8_t> truth;
  const auto p = scene(2, &truth);
  const GroundResult a = segment_ground(p.data(), p.size() / 3, GroundOptions{}, 1);
  const GroundResult b = segment_ground(p.data(), p.size() / 3, GroundOptions{}, 2);
  EXPECT_EQ(a.mask, b.mask);
  EXPECT_EQ(a.plane, b.plane);
  GroundOptions other;
  other.seed = 99;
  const GroundResult c = segment_ground(p.data(), p.size() / 3, other, 2);
  EXPECT_NE(a.plane, c.plane);  // another seed samples other planes
}

TEST(Ransac, NoCandidatesOrNoHorizontalPlaneMeansAllNonGround) {
  std::vector<float> wall;
  for (int i = 0; i < 500; ++i) wall.insert(wall.end(), {float(i % 50) * 0.1f, 5.0f, -2.5f + float(i / 50) * 0.1f});
  const GroundResult r = segment_ground(wall.data(), wall.size() / 3, GroundOptions{}, 2);
  EXPECT_FALSE(r.found);
  EXPECT_EQ(r.ground, 0);
  std::vector<float> high = {3, 3, 1, 4, 4, 1, 5, 3, 1};
  EXPECT_FALSE(segment_ground(high.data(), 3, GroundOptions{}, 1).found);
  // Close points (|x| < 1 and |y| < 1, the ego vehicle) are never ground.
  std::vector<std::uint8_t> truth;
  auto p = scene(3, &truth);
  p.insert(p.end(), {0.5f, -0.5f, -1.84f});
  const GroundResult s = segment_ground(p.data(), p.size() / 3, GroundOptions{}, 2);
  EXPECT_EQ(s.mask.back(), 0);
}

TEST(Ransac, RealNuScenesSweepHasAPlausibleGround) {
  const auto cloud = data::read_pcd_bin(test::data_path("real/mmdet3d-nuscenes-demo/"
                                            "n015-2018-07-24-11-22-45+0800__LIDAR_TOP__1532402927647951.pcd.bin"));
  const GroundResult r = segment_ground(cloud.xyz.data(), cloud.size(), GroundOptions{}, 2);
  ASSERT_TRUE(r.found);
  const double height = -r.plane[3] / r.plane[2];  // z of the plane under the sensor
  EXPECT_GT(height, -2.2);
  EXPECT_LT(height, -1.5);
  EXPECT_LT(std::acos(r.plane[2]) * 180 / M_PI, 5.0);
  const double frac = double(r.ground) / double(cloud.size());
  EXPECT_GT(frac, 0.3);
  EXPECT_LT(frac, 0.8);
}
