// The synthetic generator: labels agree with boxes and terrain, occlusion is exact (brute-force oracle),
// output is deterministic per seed, and the dataset passes `data check`.
#include <gtest/gtest.h>

#include <fstream>
#include <map>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "core/sha256.hpp"
#include "data/labels.hpp"
#include "data/nuscenes/check.hpp"
#include "data/nuscenes/tables.hpp"
#include "data/pointcloud.hpp"
#include "data/synth/synth.hpp"
#include "geometry/transform.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::data;
namespace fs = std::filesystem;

namespace {

synth::SynthOptions tiny_options(const fs::path& out, std::uint64_t seed = 7) {
  synth::SynthOptions o;
  o.out = out;
  o.profile = "tiny";
  o.seed = seed;
  o.progress = false;
  o.threads = 2;
  return o;
}

// The tiny dataset of seed 7 shared by the test processes.
fs::path tiny_dataset() { return test::synth_fixture("tiny", 7); }

std::map<std::string, std::string> file_hashes(const fs::path& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_regular_file()) out[fs::relative(e.path(), root).string()] = sha256_hex(read_file(e.path()));
  }
  return out;
}

bool inside(const nuscenes::Annotation& a, const geometry::Rigid& cs, const geometry::Rigid& ego, const float* p) {
  const geometry::Box b = geometry::box_to_reference({a.translation, a.rotation}, cs, ego);
  const Eigen::Matrix3d R = geometry::rotation_of(b.rotation);
  const Eigen::Vector3d q = R.transpose() * (Eigen::Vector3d(p[0], p[1], p[2]) - Eigen::Vector3d(b.center[0], b.center[1], b.center[2]));
  return std::abs(q.x()) <= a.size[1] / 2 && std::abs(q.y()) <= a.size[0] / 2 && std::abs(q.z()) <= a.size[2] / 2;
}

}  // namespace

TEST(Synth, DataCheckPassesAndStatisticsArePlausible) {
  nuscenes::CheckOptions o;
  o.root = tiny_dataset();
  o.progress = false;
  const auto rep = nuscenes::check_dataset(o);
  EXPECT_TRUE(rep.ok()) << (rep.problems.empty() ? "" : rep.problems[0]);
  EXPECT_EQ(rep.keyframes, 33u);
  EXPECT_EQ(rep.sweeps, 303u);
  EXPECT_GT(rep.ground_fraction, 0.3);
  EXPECT_GT(rep.structure_fraction, 0.05);
  EXPECT_GT(rep.foreground_fraction, 0.01);
  EXPECT_LT(rep.foreground_fraction, 0.25);
}

TEST(Synth, ForegroundPointsLieInsideTheirSamplesBoxes) {
  const auto t = nuscenes::load_tables(tiny_dataset(), "v1.0-synth");
  std::vector<std::pair<std::string, int>> cats;
  for (const auto& c : t.categories) cats.emplace_back(c.name, c.index);
  const auto fgbg = fgbg_lookup(cats, "category.json");
  std::size_t fg = 0, in = 0;
  for (const auto& s : t.samples) {
    const auto& sd = t.lidar[std::size_t(s.lidar)];
    const auto cloud = read_pcd_bin(tiny_dataset() / sd.filename);
    const auto labels = read_lidarseg(tiny_dataset() / t.lidarseg.at(sd.token), cloud.size());
    const auto cs = geometry::Rigid::from(t.calibrations[std::size_t(sd.calibrated_sensor)].translation,
                                          t.calibrations[std::size_t(sd.calibrated_sensor)].rotation);
    const auto ego = geometry::Rigid::from(t.ego_poses[std::size_t(sd.ego_pose)].translation,
                                           t.ego_poses[std::size_t(sd.ego_pose)].rotation);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      if (fgbg[labels[i]] != kFg) continue;
      ++fg;
      for (int a : s.annotations) {
        if (inside(t.annotations[std::size_t(a)], cs, ego, &cloud.xyz[3 * i])) {
          ++in;
          break;
        }
      }
    }
  }
  ASSERT_GT(fg, 1000u);
  EXPECT_GE(double(in) / double(fg), 0.99) << in << " of " << fg;
}

TEST(Synth, NoPointLiesBehindACloserSurfaceAndGroundIsOnTheTerrain) {
  const auto opt = tiny_options("unused");
  const auto& prof = synth::synth_profiles().get("tiny");
  for (int scene : {0, 2}) {
    synth::SceneOptions so = prof.scene;
    so.duration_s = prof.duration_s;
    const synth::World world(synth::scene_seed(opt.seed, scene), so);
    for (double t : {0.0, 1.35, 4.0}) {
      const auto sensor = synth::sensor_pose(world.ego_pose(t));
      const auto sweep = synth::simulate_sweep(world, t, sensor, prof.lidar, 99);
      const synth::Caster caster(world, t, sensor, prof.lidar);
      ASSERT_GT(sweep.size(), 3000u);
      std::size_t ground = 0, on_terrain = 0;
      for (std::size_t i = 0; i < sweep.size(); ++i) {
        const Eigen::Vector3d p(sweep.points[5 * i], sweep.points[5 * i + 1], sweep.points[5 * i + 2]);
        const Eigen::Vector3d d = sensor.R * p.normalized();
        const auto oracle = caster.cast_brute_force(d);
        ASSERT_GT(oracle.range, 0) << "a point where no surface is";
        // Range noise is 1.2 cm (1 sigma): a point more than 6 cm beyond the first surface is behind it.
        ASSERT_LE(p.norm(), oracle.range + 0.06) << "scene " << scene << " t " << t << " point " << i;
        ASSERT_EQ(oracle.label, sweep.labels[i]);
        const auto l = sweep.labels[i];
        if (l == synth::cls::kDriveable || l == synth::cls::kSidewalk || l == synth::cls::kTerrain) {
          ++ground;
          const Eigen::Vector3d g = sensor.R * p + sensor.t;
          const double h = world.terrain().height(g.x(), g.y());
          const bool curb_face = std::abs(world.roads().edge_distance(g.x(), g.y())) < 0.1 && g.z() > h - 0.05 &&
                                 g.z() < h + synth::World::kCurbHeight + 0.05;
          if (std::abs(g.z() - world.ground_height(g.x(), g.y())) < 0.05 || curb_face) ++on_terrain;
        }
      }
      ASSERT_GT(ground, 1000u);
      EXPECT_GE(double(on_terrain) / double(ground), 0.995);
    }
  }
}

TEST(Synth, SameSeedSameBytesOtherSeedOtherScenes) {
  test::TempDir d;
  auto a = tiny_options(d / "a", 7), b = tiny_options(d / "b", 8);
  a.threads = 1;  // the shared dataset was built on 2 threads: the bytes must not depend on it
  synth::generate_dataset(a);
  synth::generate_dataset(b);
  const auto ha = file_hashes(d / "a"), hs = file_hashes(tiny_dataset()), hb = file_hashes(d / "b");
  EXPECT_EQ(ha, hs);
  ASSERT_EQ(ha.count("v1.0-synth/sample_annotation.json"), 1u);
  EXPECT_NE(ha.at("v1.0-synth/sample_annotation.json"), hb.at("v1.0-synth/sample_annotation.json"));
  EXPECT_NE(ha.at("v1.0-synth/ego_pose.json"), hb.at("v1.0-synth/ego_pose.json"));
}

TEST(Synth, ValTestBoxMotionCoversTheSpeedGroups) {
  const auto t = nuscenes::load_tables(tiny_dataset(), "v1.0-synth");
  std::unordered_map<std::string, int> ann;
  for (std::size_t i = 0; i < t.annotations.size(); ++i) ann[t.annotations[i].token] = int(i);
  std::size_t st = 0, slow = 0, fast = 0;
  for (const auto& a : t.annotations) {
    if (a.next.empty()) continue;
    const auto& b = t.annotations[std::size_t(ann.at(a.next))];
    const double v = std::hypot(b.translation[0] - a.translation[0], b.translation[1] - a.translation[1]) / 0.5;
    (v < 0.1 ? st : v <= 5 ? slow : fast)++;
  }
  const double moving = double(slow + fast);
  EXPECT_GE(double(st) / double(st + slow + fast), 0.2);
  EXPECT_GE(double(fast) / moving, 0.05);
  EXPECT_GT(slow, 0u);
}

TEST(Synth, RefusesBadRequestsAndWritesNothing) {
  test::TempDir d;
  d.write("full/keep.txt", "user data");
  auto o = tiny_options(d / "full");
  EXPECT_NE(test::input_error_of([&] { synth::generate_dataset(o); }).find("not empty"), std::string::npos);
  EXPECT_EQ(read_file(d / "full/keep.txt"), "user data");
  o = tiny_options(d / "x");
  o.profile = "huge";
  EXPECT_NE(test::input_error_of([&] { synth::generate_dataset(o); }).find("unknown synth profile 'huge'"), std::string::npos);
  o = tiny_options(d / "x");
  o.scenes = 1000000;
  EXPECT_NE(test::input_error_of([&] { synth::generate_dataset(o); }).find("--scenes"), std::string::npos);
  o.scenes = 2;
  EXPECT_NE(test::input_error_of([&] { synth::generate_dataset(o); }).find("at least 3"), std::string::npos);
  EXPECT_EQ(d.listing(), (std::vector<std::string>{"full", "full/keep.txt"}));
}

TEST(DataCheck, PassesOnTheRealLyftTablesOnceTheirPointFileIsThere) {
  test::TempDir d;
  const auto src = test::data_path("real/mmdet3d-lyft-tests/v1.01-train/v1.01-train");
  for (const auto& e : fs::directory_iterator(src)) d.write("v1.01-train/" + e.path().filename().string(), read_file(e.path()));
  nuscenes::CheckOptions o;
  o.root = d.path();
  o.progress = false;
  auto rep = nuscenes::check_dataset(o);
  ASSERT_FALSE(rep.ok());
  EXPECT_NE(rep.problems[0].find("lidar/host-a101_lidar1_1240710385903083166.bin: missing point file"), std::string::npos);
  // A real Lyft point file (5 points) in place of the one the subset's tables name.
  d.write("lidar/host-a101_lidar1_1240710385903083166.bin",
          read_file(test::data_path("real/mmdet3d-lyft-tests/lidar/host-a017_lidar1_1236118886501000046.bin")));
  rep = nuscenes::check_dataset(o);
  EXPECT_TRUE(rep.ok()) << rep.problems[0];
  // A truncated point file is named.
  d.write("lidar/host-a101_lidar1_1240710385903083166.bin", std::string(30, '\0'));
  rep = nuscenes::check_dataset(o);
  ASSERT_FALSE(rep.ok());
  EXPECT_NE(rep.problems[0].find("30 bytes is not a whole number of 20-byte points"), std::string::npos);
}

TEST(DataCheck, NamesBrokenLinksAndLabelCounts) {
  test::TempDir d;
  for (const auto& e : fs::recursive_directory_iterator(tiny_dataset())) {
    if (!e.is_regular_file()) continue;
    const auto rel = fs::relative(e.path(), tiny_dataset());
    if (rel.string().find("sweeps/") == 0) continue;  // keep it small: keyframes and tables
    fs::create_directories((d / rel.string()).parent_path());
    fs::copy_file(e.path(), d / rel.string());
  }
  nuscenes::CheckOptions o;
  o.root = d.path();
  o.progress = false;
  auto rep = nuscenes::check_dataset(o);
  ASSERT_FALSE(rep.ok());
  EXPECT_NE(rep.problems[0].find("missing point file"), std::string::npos);
  EXPECT_EQ(rep.problem_count, 303u - 33u);
}
