// RANSAC ground segmentation: a known plane under clutter, determinism, the selection rule, the
// no-plane fallback, and the real nuScenes sweep.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "data/pointcloud.hpp"
#include "core/error.hpp"
#include "core/fs.hpp"
#include "geometry/ground.hpp"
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
  other.refit = 0;  // [R]: the winning 3-point plane as it is
  GroundOptions r0 = other;
  r0.seed = 1234;
  EXPECT_NE(segment_ground(p.data(), p.size() / 3, r0, 2).plane,
            segment_ground(p.data(), p.size() / 3, other, 2).plane);  // another seed samples other planes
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

namespace {

// The labelled SemanticKITTI scan (sequence 00, scan 0; CC BY-NC-SA): x, y, z, reflectance and the ground
// classes road, parking, sidewalk, other-ground, lane marking, terrain.
struct LabelledScan {
  data::PointCloud cloud;
  std::vector<std::uint8_t> ground;
};
const LabelledScan& kitti() {
  static const LabelledScan scan = [] {
    LabelledScan s;
    const std::string dir = "real/mmdet3d-semantickitti/sequences/00/";
    s.cloud = data::read_pcd_bin(test::data_path(dir + "velodyne/000000.bin"), 4);
    const std::string labels = read_file(test::data_path(dir + "labels/000000.label"));
    EXPECT_EQ(labels.size(), 4 * s.cloud.size());
    for (std::size_t i = 0; i < s.cloud.size(); ++i) {
      std::uint32_t l;
      std::memcpy(&l, labels.data() + 4 * i, 4);
      const std::uint32_t c = l & 0xFFFF;
      s.ground.push_back(c == 40 || c == 44 || c == 48 || c == 49 || c == 60 || c == 72);
    }
    return s;
  }();
  return scan;
}

// IoU of a mask against the labels, on every point or inside +-32 m (x and y).
double iou(const LabelledScan& s, const std::vector<std::uint8_t>& mask, bool box) {
  std::int64_t tp = 0, fp = 0, fn = 0;
  for (std::size_t i = 0; i < s.ground.size(); ++i) {
    if (box && !(std::abs(s.cloud.xyz[3 * i]) < 32 && std::abs(s.cloud.xyz[3 * i + 1]) < 32)) continue;
    tp += mask[i] && s.ground[i], fp += mask[i] && !s.ground[i], fn += !mask[i] && s.ground[i];
  }
  return double(tp) / double(tp + fp + fn);
}

}  // namespace

// The public RANSAC of the authors' code gives IoU 0.849 on all points and 0.858 inside +-32 m of this scan
// (measured outside the project with the paper's settings). The paper's RANSAC here, with the same
// settings and its least-squares refits, must do at least as well; the zone model at least 0.90.
TEST(GroundKitti, ThePapersRansacWithRefitsBeatsThePublicOne) {
  const auto& s = kitti();
  ASSERT_EQ(s.cloud.size(), 124668u);
  const GroundResult r = segment(s.cloud.xyz.data(), s.cloud.size(), GroundOptions{}, 2);
  ASSERT_TRUE(r.found);
  EXPECT_GE(iou(s, r.mask, false), 0.849);
  EXPECT_GE(iou(s, r.mask, true), 0.858);
  EXPECT_NEAR(r.plane[3] / r.plane[2], 1.73, 0.05);  // KITTI's sensor height above the road
  // Without the refits ([R] as it is) the 3-point plane that wins on count rides on the low clutter.
  GroundOptions bare;
  bare.refit = 0;
  const GroundResult b = segment(s.cloud.xyz.data(), s.cloud.size(), bare, 2);
  EXPECT_LT(iou(s, b.mask, false), iou(s, r.mask, false) - 0.02);
  // crop: nothing outside the fit box is ground; without it the plane labels the whole scan.
  GroundOptions cropped;
  cropped.crop = true;
  const GroundResult c = segment(s.cloud.xyz.data(), s.cloud.size(), cropped, 2);
  std::int64_t outside = 0, outside_ground = 0;
  for (std::size_t i = 0; i < s.cloud.size(); ++i) {
    if (std::abs(s.cloud.xyz[3 * i]) < 32 && std::abs(s.cloud.xyz[3 * i + 1]) < 32) continue;
    ++outside, outside_ground += r.mask[i];
    EXPECT_EQ(c.mask[i], 0);
  }
  EXPECT_GT(outside, 1000);
  EXPECT_GT(outside_ground, 100);
}

TEST(GroundKitti, TheZoneModelReachesPointNine) {
  const auto& s = kitti();
  GroundOptions o;
  o.method = "zones";
  const GroundResult z1 = segment(s.cloud.xyz.data(), s.cloud.size(), o, 1);
  const GroundResult z2 = segment(s.cloud.xyz.data(), s.cloud.size(), o, 2);
  EXPECT_EQ(z1.mask, z2.mask);  // independent of the thread count
  EXPECT_GE(iou(s, z1.mask, false), 0.90);
  EXPECT_GE(iou(s, z1.mask, true), 0.90);
  const GroundResult r = segment(s.cloud.xyz.data(), s.cloud.size(), GroundOptions{}, 2);
  EXPECT_GT(iou(s, z1.mask, false), iou(s, r.mask, false) + 0.02);
}

TEST(GroundKitti, AnUnknownSegmenterIsOneClearError) {
  GroundOptions o;
  o.method = "patchwork";
  const float p[9] = {0, 0, -2, 1, 0, -2, 0, 1, -2};
  const std::string e = test::input_error_of([&] { segment(p, 3, o, 1); });
  EXPECT_NE(e.find("unknown ground 'patchwork'"), std::string::npos) << e;
  EXPECT_NE(e.find("ransac"), std::string::npos) << e;
}
