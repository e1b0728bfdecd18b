// lidarseg join and FG/BG labels on the real 40-point keyframe, ego removal, partial annotation.
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "data/labels.hpp"
#include "data/pointcloud.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::data;

namespace {
// The nuScenes-lidarseg category indices as category.json lists them (spec section 4); real datasets
// supply them through their own category.json.
std::vector<std::pair<std::string, int>> lidarseg_categories() {
  const char* names[32] = {"noise", "animal", "human.pedestrian.adult", "human.pedestrian.child",
                           "human.pedestrian.construction_worker", "human.pedestrian.personal_mobility",
                           "human.pedestrian.police_officer", "human.pedestrian.stroller",
                           "human.pedestrian.wheelchair", "movable_object.barrier", "movable_object.debris",
                           "movable_object.pushable_pullable", "movable_object.trafficcone",
                           "static_object.bicycle_rack", "vehicle.bicycle", "vehicle.bus.bendy",
                           "vehicle.bus.rigid", "vehicle.car", "vehicle.construction",
                           "vehicle.emergency.ambulance", "vehicle.emergency.police", "vehicle.motorcycle",
                           "vehicle.trailer", "vehicle.truck", "flat.driveable_surface", "flat.other",
                           "flat.sidewalk", "flat.terrain", "static.manmade", "static.other",
                           "static.vegetation", "vehicle.ego"};
  std::vector<std::pair<std::string, int>> out;
  for (int i = 0; i < 32; ++i) out.emplace_back(names[i], i);
  return out;
}
const std::string kDir = "real/mmdet3d-nuscenes-tests/";
}  // namespace

TEST(Labels, LidarsegJoinsTheRealKeyframeOneToOne) {
  const auto cloud = read_pcd_bin(test::data_path(kDir + "samples/LIDAR_TOP/"
                                                        "n015-2018-08-02-17-16-37+0800__LIDAR_TOP__1533201470948018.pcd.bin"));
  const auto labels = read_lidarseg(
      test::data_path(kDir + "lidarseg/v1.0-trainval/5f6c1e0a0c3b444b97e78d2aa3fa34d2_lidarseg.bin"), cloud.size());
  ASSERT_EQ(labels.size(), 40u);
  const auto lut = fgbg_lookup(lidarseg_categories(), "test");
  int ego = 0, fg = 0, driveable_low = 0;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const float x = cloud.xyz[3 * i], y = cloud.xyz[3 * i + 1], z = cloud.xyz[3 * i + 2];
    if (labels[i] == 31) {
      ++ego;
      EXPECT_TRUE(is_close_point(x, y)) << "ego return outside the 2 m square";  // removed with the close points
    }
    if (labels[i] == 24 && z < -1.6f) ++driveable_low;
    fg += lut[labels[i]] == kFg;
    EXPECT_NE(lut[labels[i]], 0) << int(labels[i]);
  }
  EXPECT_EQ(ego, 9);            // fixture README: 9 ego points within 1 m
  EXPECT_EQ(driveable_low, 15);  // 15 road points 1.7-2.45 m below the sensor
  EXPECT_EQ(fg, 2);             // 2 car points are the only FG
  EXPECT_THROW(read_lidarseg(test::data_path(kDir + "lidarseg/v1.0-trainval/"
                                                   "5f6c1e0a0c3b444b97e78d2aa3fa34d2_lidarseg.bin"),
                             100),
               InputError);
}

TEST(Labels, FgBgSplitIsByNameAndChecksIndices) {
  EXPECT_EQ(foreground_class_names().size(), 23u);
  auto cats = lidarseg_categories();
  std::swap(cats[25].second, cats[30].second);  // another release orders the flat/static indices differently
  const auto lut = fgbg_lookup(cats, "test");
  EXPECT_EQ(lut[17], kFg);
  EXPECT_EQ(lut[25], kBg);
  EXPECT_EQ(lut[0], kBg);  // noise is BG
  auto no_index = cats;
  no_index[3].second = -1;
  EXPECT_NE(test::input_error_of([&] { fgbg_lookup(no_index, "category.json"); }).find("has no lidarseg index"),
            std::string::npos);
  auto dup = cats;
  dup[4].second = 5;
  EXPECT_NE(test::input_error_of([&] { fgbg_lookup(dup, "category.json"); }).find("share index 5"), std::string::npos);
}

TEST(Labels, PartialAnnotationIsSeededAndExact) {
  const auto a = annotation_mask(34688, 0.01, "token-a", 0);
  EXPECT_EQ(std::count(a.begin(), a.end(), 1), 346);  // floor(0.01 * 34688)
  EXPECT_EQ(annotation_mask(34688, 0.01, "token-a", 0), a);
  EXPECT_NE(annotation_mask(34688, 0.01, "token-b", 0), a);
  EXPECT_NE(annotation_mask(34688, 0.01, "token-a", 1), a);
  const auto small = annotation_mask(34688, 0.001, "token-a", 0);
  EXPECT_EQ(std::count(small.begin(), small.end(), 1), 34);
  const auto full = annotation_mask(100, 1.0, "t", 0);
  EXPECT_EQ(std::count(full.begin(), full.end(), 1), 100);
  // Roughly uniform: each half of the cloud gets about half of the labels.
  const auto big = annotation_mask(100000, 0.1, "u", 3);
  const auto first_half = std::count(big.begin(), big.begin() + 50000, 1);
  EXPECT_NEAR(double(first_half), 5000.0, 300.0);
}
