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
#include "geometry/ransac.hpp"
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
      ASSERT_EQ(sweep.size(), std::size_t(prof.lidar.beams * prof.lidar.azimuth_steps)) << "one point per ray";
      for (std::size_t i = 0; i < sweep.size(); ++i) {
        const Eigen::Vector3d p(sweep.points[5 * i], sweep.points[5 * i + 1], sweep.points[5 * i + 2]);
        if (sweep.labels[i] == synth::cls::kEgo) {
          // The roof (0.35 m below the sensor) or a ray without a return (z = 0): inside the close square.
          ASSERT_LT(std::abs(p.x()), 1.0);
          ASSERT_LT(std::abs(p.y()), 1.0);
          ASSERT_TRUE(p.z() == 0.0 || std::abs(p.z() + prof.lidar.roof_drop) < 0.06) << p.transpose();
          ASSERT_EQ(sweep.agents[i], -1);
          continue;
        }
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

namespace {

const fs::path kRealSweeps[2] = {
    "real/mmdet3d-nuscenes-demo/nuscenes_n008-2018-08-01-15-16-36-0400__LIDAR_TOP__1533151603597909.pcd.bin",
    "real/mmdet3d-nuscenes-demo/n015-2018-07-24-11-22-45+0800__LIDAR_TOP__1532402927647951.pcd.bin"};

// Per beam, the share of a sweep's points that are the roof: inside the close square, below the sensor.
std::vector<double> roof_share_by_ring(const PointCloud& c, int beams) {
  std::vector<double> n(std::size_t(beams), 0), roof(std::size_t(beams), 0);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const auto k = std::size_t(c.ring[i]);
    n[k] += 1;
    const float* p = &c.xyz[3 * i];
    if (std::abs(p[0]) < 1 && std::abs(p[1]) < 1 && p[2] < -0.1f) roof[k] += 1;
  }
  for (std::size_t k = 0; k < n.size(); ++k) roof[k] /= std::max(1.0, n[k]);
  return roof;
}

}  // namespace

TEST(CheckGround, RealRangesAreTheRansacSharesOfTheRealSweeps) {
  // kRealGroundShare's figures are what the paper's RANSAC gives on the two real keyframes today.
  for (int v = 0; v < 3; ++v) {
    double lo = 1, hi = 0;
    for (const auto& rel : kRealSweeps) {
      const auto c = read_pcd_bin(test::test_data_dir() / rel);
      ASSERT_EQ(c.size() % 32, 0u) << "a real LIDAR_TOP sweep holds one point per ray";
      const double s = nuscenes::ground_share_counts(c.xyz.data(), c.size()).share(v);
      lo = std::min(lo, s), hi = std::max(hi, s);
    }
    EXPECT_NEAR(lo, nuscenes::kRealGroundShare[v].lo, 0.001) << nuscenes::kRealGroundShare[v].what;
    EXPECT_NEAR(hi, nuscenes::kRealGroundShare[v].hi, 0.001) << nuscenes::kRealGroundShare[v].what;
  }
}

TEST(Synth, EgoRoofBlocksTheLowerBeamsAsOnTheRealCar) {
  // Ring by ring, the share of rays the roof returns matches the real nuScenes car (0.69 on the lowest
  // beam down to 0.03 on the ninth; the mean of the two real sweeps) within 0.1 (the rectangle roof's
  // largest gap is 0.10, on ring 5).
  std::vector<double> real(32, 0.0);
  for (const auto& rel : kRealSweeps) {
    const auto r = roof_share_by_ring(read_pcd_bin(test::test_data_dir() / rel), 32);
    for (std::size_t k = 0; k < 32; ++k) real[k] += r[k] / 2;
  }
  const auto& prof = synth::synth_profiles().get("cpu");
  synth::SceneOptions so = prof.scene;
  so.duration_s = prof.duration_s;
  const synth::World world(synth::scene_seed(0, 0), so);
  const auto sw = synth::simulate_sweep(world, 0.0, synth::sensor_pose(world.ego_pose(0.0)), prof.lidar, 5);
  PointCloud c;
  for (std::size_t i = 0; i < sw.size(); ++i) {
    for (int j = 0; j < 3; ++j) c.xyz.push_back(sw.points[5 * i + std::size_t(j)]);
    c.ring.push_back(sw.points[5 * i + 4]);
    c.intensity.push_back(sw.points[5 * i + 3]);
  }
  const auto synth_roof = roof_share_by_ring(c, 32);
  for (std::size_t k = 0; k < 12; ++k) EXPECT_NEAR(synth_roof[k], real[k], 0.105) << "ring " << k;
  EXPECT_GT(real[0], 0.6);
  EXPECT_LT(real[9], 0.05);
}

TEST(Synth, ProfilesGroundShareIsNearTheRealKeyframes) {
  // Every profile's keyframes, labelled by the paper's RANSAC: the mean ground share over all points and
  // over the points left by close removal lies within 0.05 of the real keyframes' range (two real sweeps
  // set that range; the synthetic keyframes spread over +-7 points around their mean).
  for (const std::string name : {"tiny", "cpu", "paper"}) {
    const auto& prof = synth::synth_profiles().get(name);
    synth::SceneOptions so = prof.scene;
    so.duration_s = prof.duration_s;
    double sum[3] = {0, 0, 0};
    int n = 0;
    for (int scene = 0; scene < 4; ++scene) {
      const synth::World world(synth::scene_seed(0, scene), so);
      for (double t : {0.0, 2.5, 4.5}) {
        const auto sw = synth::simulate_sweep(world, t, synth::sensor_pose(world.ego_pose(t)), prof.lidar, 11 + n);
        std::vector<float> xyz;
        for (std::size_t i = 0; i < sw.size(); ++i)
          for (int j = 0; j < 3; ++j) xyz.push_back(sw.points[5 * i + std::size_t(j)]);
        const auto c = nuscenes::ground_share_counts(xyz.data(), sw.size());
        for (int v = 0; v < 3; ++v) sum[v] += c.share(v);
        ++n;
      }
    }
    for (int v = 0; v < 2; ++v) {
      const double mean = sum[v] / n;
      const auto& r = nuscenes::kRealGroundShare[v];
      std::printf("%s: %s %.3f (real %.3f-%.3f)\n", name.c_str(), r.what, mean, r.lo, r.hi);
      EXPECT_GE(mean, r.lo - 0.05) << name << ", " << r.what;
      EXPECT_LE(mean, r.hi + 0.05) << name << ", " << r.what;
    }
  }
}
