// The nuScenes table reader on the real Lyft-format fixture tables, and its rejections.
#include <gtest/gtest.h>

#include <fstream>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "data/nuscenes/tables.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::data::nuscenes;

namespace {
std::filesystem::path lyft_root() { return motionlab::test::data_path("real/mmdet3d-lyft-tests/v1.01-train"); }

// A copy of the Lyft tables with one table's text changed, for the bad-input tests.
std::filesystem::path mutated(const test::TempDir& d, const std::string& table, const std::string& from,
                              const std::string& to) {
  const auto src = lyft_root() / "v1.01-train";
  for (const auto& e : std::filesystem::directory_iterator(src)) {
    std::string text = read_file(e.path());
    if (e.path().stem() == table) {
      const auto pos = text.find(from);
      EXPECT_NE(pos, std::string::npos) << from;
      if (pos != std::string::npos) text.replace(pos, from.size(), to);
    }
    d.write("v1.01-train/" + e.path().filename().string(), text);
  }
  return d.path();
}
}  // namespace

TEST(NuScenesTables, ReadsTheRealLyftTables) {
  const Tables t = load_tables(lyft_root(), "v1.01-train");
  EXPECT_EQ(t.scenes.size(), 1u);
  EXPECT_EQ(t.samples.size(), 1u);
  EXPECT_EQ(t.ego_poses.size(), 7u);
  EXPECT_EQ(t.annotations.size(), 4u);
  EXPECT_EQ(t.instances.size(), 4u);
  EXPECT_EQ(t.categories.size(), 9u);
  // sample_data keeps the LIDAR_TOP rows only (of 7 cameras and 3 lidars).
  ASSERT_EQ(t.lidar.size(), 1u);
  const SampleData& sd = t.lidar[0];
  EXPECT_TRUE(sd.is_key_frame);
  EXPECT_EQ(t.samples[0].lidar, 0);
  EXPECT_EQ(t.samples[0].annotations.size(), 4u);
  // LIDAR_TOP calibration, quaternion stored (w, x, y, z).
  const Pose& cal = t.calibrations[std::size_t(sd.calibrated_sensor)];
  EXPECT_NEAR(cal.translation[0], 1.1970962545449502, 1e-12);
  EXPECT_NEAR(cal.translation[2], 1.8279670539933053, 1e-12);
  EXPECT_NEAR(cal.rotation[3], 0.9999155718069028, 1e-12);
  EXPECT_GE(t.categories[std::size_t(t.instances[0].category)].index, -1);
  EXPECT_FALSE(t.category_name(t.annotations[0]).empty());
  EXPECT_TRUE(t.lidarseg.empty());
  // The fixture is a subset: its prev/next links leave the tables (counted, not an error).
  EXPECT_EQ(t.dangling_links, 4);
}

TEST(NuScenesTables, BadTablesNameTheFileRowAndField) {
  {
    test::TempDir d;
    EXPECT_NE(test::input_error_of([&] { load_tables(d.path(), "v1.0-mini"); }).find("no such table folder"),
              std::string::npos);
  }
  {
    test::TempDir d;
    const auto root = mutated(d, "ego_pose", "\"translation\"", "\"translatio\"");
    EXPECT_NE(test::input_error_of([&] { load_tables(root, "v1.01-train"); })
                  .find("ego_pose.json: row 0: field 'translation' is missing"),
              std::string::npos);
  }
  {
    test::TempDir d;
    const auto root = mutated(d, "sample_annotation", "\"size\": [", "\"size\": [\"x\", ");
    EXPECT_NE(test::input_error_of([&] { load_tables(root, "v1.01-train"); })
                  .find("sample_annotation.json: row 0: field 'size' must be a list of 3 numbers"),
              std::string::npos);
  }
  {
    test::TempDir d;
    // A dangling instance link.
    const std::string inst = read_file(lyft_root() / "v1.01-train/sample_annotation.json");
    const auto p = inst.find("\"instance_token\": \"");
    ASSERT_NE(p, std::string::npos);
    const std::string token = inst.substr(p + 19, 10);
    const auto root = mutated(d, "sample_annotation", "\"instance_token\": \"" + token, "\"instance_token\": \"zz");
    EXPECT_NE(test::input_error_of([&] { load_tables(root, "v1.01-train"); }).find("does not resolve"),
              std::string::npos);
  }
  {
    test::TempDir d;
    const auto root = mutated(d, "scene", "[", "[{\"oops\": ");
    EXPECT_NE(test::input_error_of([&] { load_tables(root, "v1.01-train"); }).find("scene.json: malformed JSON"),
              std::string::npos);
  }
  {
    test::TempDir d;
    const auto root = mutated(d, "sample", "[", "[");
    std::filesystem::remove(root / "v1.01-train/instance.json");
    EXPECT_NE(test::input_error_of([&] { load_tables(root, "v1.01-train"); }).find("instance.json: missing table"),
              std::string::npos);
  }
}
