// Sample preparation: MotionNet's GT rules on hand-made cells, GT from boxes against the synthetic world's
// true motion, the split parity rule, the cache format (checksum, config hash, incremental rebuild), and
// RANSAC ground against the generator's terrain labels.
#include <gtest/gtest.h>

#include <functional>
#include <type_traits>

#include <cmath>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "data/cache.hpp"
#include "data/gt.hpp"
#include "data/labels.hpp"
#include "data/pointcloud.hpp"
#include "data/prepare.hpp"
#include "data/synth/synth.hpp"
#include "geometry/ransac.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::data;
namespace fs = std::filesystem;

namespace {

config::DataConfig tiny_config() {
  config::DataConfig d;
  d.x_range = {-8, 8};
  d.y_range = {-8, 8};
  return d;
}

GtBox box(double x, double y, double l, double w, double yaw = 0) {
  GtBox b;
  b.center = Eigen::Vector3d(x, y, 0);
  b.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  b.size = Eigen::Vector3d(w, l, 2);
  return b;
}

}  // namespace

TEST(GtRules, MajorityValidityCategoriesAndOverwrite) {
  BevGrid g;  // 0.25 m cells; cell (128, 128) covers [0, 0.25)^2
  // Cell A (128,128): 3 vehicle points + 1 background -> vehicle majority (0.75): mean motion, soft category.
  // Cell B (130,128): 1 vehicle + 1 pedestrian -> tie, lower id (vehicle) with f = 0.5: valid.
  // Cell C (132,128): 1 vehicle, 1 pedestrian, 1 bicycle -> f = 1/3 < 0.5: invalid, zero.
  // Cell D (140,128): background only: valid, zero. Cell E (128,140): a point of a box missing at step 2: invalid there.
  std::vector<float> pts = {0.1f, 0.1f, 0, 0.12f, 0.1f, 0, 0.14f, 0.1f, 0, 0.2f, 0.2f, 0,  // A
                            0.55f, 0.1f, 0, 0.6f, 0.1f, 0,                                 // B
                            1.05f, 0.1f, 0, 1.1f, 0.1f, 0, 1.15f, 0.1f, 0,                 // C
                            3.1f, 0.1f, 0,                                                 // D
                            0.1f, 3.1f, 0};                                                // E
  GtInput in;
  in.points = pts.data();
  in.n = pts.size() / 3;
  // Vehicle box covering x in [0, 0.15] of A, B's first point and C's first point via separate boxes.
  in.boxes = {box(0.07, 0.1, 0.16, 0.1), box(0.55, 0.1, 0.04, 0.1), box(0.6, 0.1, 0.04, 0.1),
              box(1.05, 0.1, 0.04, 0.1), box(1.1, 0.1, 0.04, 0.1), box(1.15, 0.1, 0.04, 0.1), box(0.1, 3.1, 0.1, 0.1)};
  in.categories = {1, 1, 2, 1, 2, 3, 4};
  // Step 1: every box moves +1 m along x; step 2: the same, but box 6 is missing.
  for (int s = 0; s < 2; ++s) {
    std::vector<std::optional<GtBox>> row;
    for (std::size_t a = 0; a < in.boxes.size(); ++a) {
      GtBox b = in.boxes[a];
      b.center.x() += 1.0;
      row.push_back(s == 1 && a == 6 ? std::nullopt : std::optional<GtBox>(b));
    }
    in.future.push_back(row);
  }
  const GtResult r = compute_gt(in, g);
  ASSERT_EQ(r.cells.size(), 5u);
  const std::size_t P = 5;
  auto cell = [&](int i, int j) {
    for (std::size_t c = 0; c < P; ++c)
      if (r.cells[c][0] == i && r.cells[c][1] == j) return c;
    ADD_FAILURE() << "no cell " << i << "," << j;
    return std::size_t(0);
  };
  const auto A = cell(128, 128), B = cell(130, 128), C = cell(132, 128), D = cell(140, 128), E = cell(128, 140);
  EXPECT_FLOAT_EQ(r.disp[(0 * P + A) * 2], 1.0f);
  EXPECT_EQ(r.valid[A], 1);
  EXPECT_FLOAT_EQ(r.category[A * 5 + 1], 0.75f);  // soft (f < 0.8)
  EXPECT_FLOAT_EQ(r.category[A * 5 + 0], 0.25f);
  EXPECT_EQ(r.valid[B], 1);
  EXPECT_FLOAT_EQ(r.disp[(0 * P + B) * 2], 1.0f);
  EXPECT_FLOAT_EQ(r.category[B * 5 + 1], 0.5f);
  EXPECT_EQ(r.valid[C], 0);
  EXPECT_FLOAT_EQ(r.disp[(0 * P + C) * 2], 0.0f);
  EXPECT_EQ(r.valid[D], 1);
  EXPECT_FLOAT_EQ(r.category[D * 5 + 0], 1.0f);  // one-hot
  EXPECT_TRUE(r.is_static(D));
  EXPECT_FALSE(r.is_static(A));
  EXPECT_EQ(r.valid[0 * P + E], 1);
  EXPECT_EQ(r.valid[1 * P + E], 0);  // missing box at step 2
  EXPECT_FLOAT_EQ(r.disp[(1 * P + E) * 2], 0.0f);
  EXPECT_FLOAT_EQ(r.category[E * 5 + 4], 1.0f);
  // Overwrite: a point inside two boxes takes the later one.
  GtInput two = in;
  two.boxes = {box(0.1, 0.1, 1, 1), box(0.1, 0.1, 1, 1)};
  two.categories = {1, 2};
  two.future = {{box(1.1, 0.1, 1, 1), box(0.1, 2.1, 1, 1)}};
  const GtResult r2 = compute_gt(two, g);
  EXPECT_EQ(r2.point_instance[0], 1);
  EXPECT_EQ(r2.point_category[0], 2);
  // Inclusive bounds: a point exactly on the box face is inside.
  EXPECT_TRUE(box_contains(box(0, 0, 2, 1), Eigen::Vector3d(1.0, 0.5, 1.0)));
  EXPECT_FALSE(box_contains(box(0, 0, 2, 1), Eigen::Vector3d(1.0001, 0, 0)));
}

TEST(GtRules, AnEarlierOverlappingBoxMovesThePointsWhereTheLaterOneVanishes) {
  // Two points of cell (128, 128) inside a vehicle box j (annotation 0) and a pedestrian box k (annotation
  // 1) that overlaps it. The later box wins the category (pedestrian, f = 1). Per future sweep the
  // displacement is that of the last containing box that exists at that sweep (spec section 3 step 5):
  //   step 1: both exist, k moves +2 m in y                       -> d = (0, 2) for both points
  //   step 2: k missing; j moves +2 m in x and turns 90 degrees   -> j's motion, worked out below
  //   step 3: both missing                                        -> NaN, the cell invalid
  //   step 4: j missing, k moves +4 m in y                        -> d = (0, 4)
  BevGrid g;
  std::vector<float> pts = {0.1f, 0.1f, 0, 0.2f, 0.2f, 0};
  GtInput in;
  in.points = pts.data();
  in.n = 2;
  in.keep_point_disp = true;
  in.boxes = {box(0.15, 0.15, 1, 1), box(0.15, 0.15, 0.5, 0.5)};
  in.categories = {1, 2};
  GtBox j2 = box(2.15, 0.15, 1, 1, M_PI / 2), k1 = box(0.15, 2.15, 0.5, 0.5), k4 = box(0.15, 4.15, 0.5, 0.5);
  GtBox j1 = in.boxes[0];
  j1.center.x() += 7;  // j exists at step 1 but k, the later box, decides
  in.future = {{j1, k1}, {j2, std::nullopt}, {std::nullopt, std::nullopt}, {std::nullopt, k4}};
  const GtResult r = compute_gt(in, g);
  ASSERT_EQ(r.cells.size(), 1u);
  EXPECT_EQ(r.point_category[0], 2);
  EXPECT_EQ(r.point_instance[1], 1);
  EXPECT_FLOAT_EQ(r.category[2], 1.0f);
  // Step 2 by hand: p' = dR p + (c2 - dR c0) with dR a +90 degree turn, c0 = (0.15, 0.15), c2 = (2.15, 0.15).
  // p = (0.1, 0.1): p - c0 = (-0.05, -0.05) turns to (0.05, -0.05); p' = (2.2, 0.1), d = (2.1, 0).
  // p = (0.2, 0.2): p - c0 = (0.05, 0.05) turns to (-0.05, 0.05); p' = (2.1, 0.2), d = (1.9, 0).
  const double want_point[4][2][2] = {{{0, 2}, {0, 2}}, {{2.1, 0}, {1.9, 0}}, {{NAN, NAN}, {NAN, NAN}}, {{0, 4}, {0, 4}}};
  for (std::size_t s = 0; s < 4; ++s)
    for (std::size_t i = 0; i < 2; ++i)
      for (std::size_t c = 0; c < 2; ++c) {
        const double got = r.point_disp[(s * 2 + i) * 2 + c], want = want_point[s][i][c];
        if (std::isnan(want)) {
          EXPECT_TRUE(std::isnan(got)) << "step " << s + 1 << " point " << i;
        } else {
          EXPECT_NEAR(got, want, 1e-6) << "step " << s + 1 << " point " << i;
        }
      }
  // The cell: the mean over its pedestrian points, valid unless a point has no box.
  const float want_cell[4][2] = {{0, 2}, {2.0f, 0}, {0, 0}, {0, 4}};
  const std::uint8_t want_valid[4] = {1, 1, 0, 1};
  for (std::size_t s = 0; s < 4; ++s) {
    EXPECT_EQ(r.valid[s], want_valid[s]) << "step " << s + 1;
    EXPECT_NEAR(r.disp[s * 2], want_cell[s][0], 1e-6) << "step " << s + 1;
    EXPECT_NEAR(r.disp[s * 2 + 1], want_cell[s][1], 1e-6) << "step " << s + 1;
  }
}

TEST(GtRules, InterpolationClampsAndSlerps) {
  const GtBox a = box(0, 0, 4, 2, 0), b = box(10, 0, 4, 2, M_PI / 2);
  const GtBox m = interpolate_box(a, 0, b, 100, 50);
  EXPECT_NEAR(m.center.x(), 5.0, 1e-12);
  EXPECT_NEAR(m.rotation.toRotationMatrix().eulerAngles(0, 1, 2)[2], M_PI / 4, 1e-9);
  EXPECT_NEAR(interpolate_box(a, 0, b, 100, 500).center.x(), 10.0, 1e-12);
  EXPECT_NEAR(interpolate_box(a, 0, b, 100, -5).center.x(), 0.0, 1e-12);
  EXPECT_EQ(motion_category("vehicle.car"), 1);
  EXPECT_EQ(motion_category("vehicle.bus.bendy"), 1);
  EXPECT_EQ(motion_category("human.pedestrian.adult"), 2);
  EXPECT_EQ(motion_category("vehicle.bicycle"), 3);
  EXPECT_EQ(motion_category("vehicle.truck"), 4);
  EXPECT_EQ(motion_category("movable_object.trafficcone"), 4);
}

TEST(Prepare, SplitSelectionFollowsTheParityRule) {
  const auto root = test::synth_fixture();
  const auto t = nuscenes::load_tables(root, "v1.0-synth");
  const auto sp = read_splits(root / "splits.txt");
  // 11 keyframes (every 10 sweeps), 101 sweeps per scene. Train: keyframe 3 is the first with 29 earlier
  // sweeps; keyframe 8 has 20 future sweeps but the next sweep has only 19, so MotionNet's pair (r and the
  // next sweep) fails and it is dropped: keyframes 3..7. Val/test every second keyframe from the first:
  // 0 and 2 fail (24 back sweeps missing), 4, 6, 8 pass, 10 fails.
  const auto train = select_samples(t, sp, "train");
  ASSERT_EQ(train.size(), 5u);
  EXPECT_EQ(train[0].name, "0_0");
  EXPECT_EQ(train[0].back.size(), 30u);
  EXPECT_EQ(train[0].forward.size(), 20u);
  EXPECT_EQ(t.samples[std::size_t(train[0].sample)].token, t.samples[std::size_t(t.sample_index.at(
      t.samples[std::size_t(t.sample_index.at(t.samples[std::size_t(t.sample_index.at(
          t.samples[std::size_t(t.sample_index.at(t.scenes[0].first_sample_token))].next))].next))].next))].token);
  EXPECT_EQ(train.back().name, "0_4");
  // The chain cut 20 sweeps after keyframe 7 (sweep 90) drops it too; cut 21 sweeps after, it stays.
  auto cut_after = [&](int sweeps_after_first_train_key) {
    nuscenes::Tables c = t;
    int s = train[0].back[0];  // sweep 30
    for (int n = 0; n < sweeps_after_first_train_key; ++n) s = c.lidar[std::size_t(s)].next_index;
    const int next = c.lidar[std::size_t(s)].next_index;
    c.lidar[std::size_t(s)].next_index = -1;
    if (next >= 0) c.lidar[std::size_t(next)].prev_index = -1;
    return select_samples(c, sp, "train").size();
  };
  EXPECT_EQ(cut_after(60), 4u);  // sweep 90: keyframe 7 has exactly 20 future sweeps
  EXPECT_EQ(cut_after(61), 5u);  // sweep 91: 21
  const auto val = select_samples(t, sp, "val");
  ASSERT_EQ(val.size(), 3u);
  EXPECT_EQ(val[0].back.size(), 25u);
  EXPECT_EQ(val[2].name, "1_2");
  // The keyframes picked are 4, 6, 8: the reference sweep is 40, 60, 80 sweeps into the scene.
  for (std::size_t i = 0; i < 3; ++i) {
    int s = val[i].back[0], n = 0;
    while (t.lidar[std::size_t(s)].prev_index >= 0) s = t.lidar[std::size_t(s)].prev_index, ++n;
    EXPECT_EQ(n, 40 + 20 * int(i));
  }
}

TEST(Prepare, GtFromBoxesMatchesTheWorldsTrueMotion) {
  const auto root = test::synth_fixture();
  const auto t = nuscenes::load_tables(root, "v1.0-synth");
  const auto sp = read_splits(root / "splits.txt");
  const auto& prof = synth::synth_profiles().get("tiny");
  const BevGrid grid = grid_of(tiny_config());
  std::size_t moving_points = 0, close = 0, static_points = 0, static_zero = 0;
  for (const auto& spec : select_samples(t, sp, "train")) {
    std::vector<std::uint32_t> raw;
    const auto pts = synced_points(t, spec.back[0], spec.back[0], grid, &raw);
    GtInput in = gt_input_for(t, spec, pts, 20);
    in.keep_point_disp = true;
    const GtResult gt = compute_gt(in, grid);
    // The world of this scene, and the sweep as the generator cast it (same seed: same points, in order).
    synth::SceneOptions so = prof.scene;
    so.duration_s = prof.duration_s;
    const synth::World world(synth::scene_seed(7, spec.scene), so);
    int sweep = 0;
    for (int s = spec.back[0]; t.lidar[std::size_t(s)].prev_index >= 0; s = t.lidar[std::size_t(s)].prev_index) ++sweep;
    const double t0 = 0.05 * sweep;
    const auto sensor = synth::sensor_pose(world.ego_pose(t0));
    const auto cast = synth::simulate_sweep(world, t0, sensor, prof.lidar, synth::sweep_seed(7, spec.scene, sweep));
    const std::size_t N = pts.size() / 3;
    for (int step : {10, 20}) {  // keyframe-aligned steps: the boxes are exact there
      const double t1 = t0 + 0.05 * step;
      for (std::size_t i = 0; i < N; ++i) {
        const int agent = cast.agents[raw[i]];
        if (agent < 0 || gt.point_instance[i] < 0) continue;
        const double* d = &gt.point_disp[(std::size_t(step - 1) * N + i) * 2];
        if (std::isnan(d[0])) continue;  // the agent left the annotated range
        const auto p0 = world.agent_pose(std::size_t(agent), t0), p1 = world.agent_pose(std::size_t(agent), t1);
        const Eigen::Vector3d p(pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]);
        const Eigen::Vector3d g = sensor.R * p + sensor.t;
        const Eigen::Matrix3d R0 = Eigen::AngleAxisd(p0.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        const Eigen::Matrix3d R1 = Eigen::AngleAxisd(p1.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        const Eigen::Vector3d g1 = R1 * R0.transpose() * (g - p0.center) + p1.center;
        const Eigen::Vector3d truth = sensor.R.transpose() * (g1 - g);
        const double err = std::hypot(truth.x() - d[0], truth.y() - d[1]);
        if ((p1.center - p0.center).norm() > 1e-6) {
          ++moving_points;
          if (err < 0.01) ++close;
          else if (getenv("GT_DEBUG")) {
            const auto& b = in.boxes[std::size_t(gt.point_instance[i])];
            const Eigen::Vector3d bc = sensor.R.transpose() * (p0.center - sensor.t);
            printf("err %.4f step %d agent %d (%s) own-box %.4f speed %.2f\n", err, step, agent,
                   world.agents()[std::size_t(agent)].category.c_str(), (b.center - bc).norm(), (p1.center - p0.center).norm() / (0.05 * step));
          }
        } else {
          ++static_points;
          if (std::hypot(d[0], d[1]) < 1e-6) ++static_zero;
        }
      }
    }
    // Background cells are valid with zero motion at every step.
    for (std::size_t c = 0; c < gt.cells.size(); ++c) {
      if (gt.category[c * 5] != 1.0f) continue;
      for (std::size_t s = 0; s < gt.steps(); ++s) {
        ASSERT_EQ(gt.valid[s * gt.cells.size() + c], 1);
        ASSERT_EQ(gt.disp[(s * gt.cells.size() + c) * 2], 0.0f);
      }
    }
  }
  ASSERT_GT(moving_points, 200u);
  EXPECT_GE(double(close) / double(moving_points), 0.99) << close << " / " << moving_points;
  ASSERT_GT(static_points, 50u);
  EXPECT_EQ(static_zero, static_points);
}

TEST(Prepare, CacheIsIncrementalChecksummedAndTiedToItsConfig) {
  test::TempDir d;
  PrepareOptions o;
  o.dataset = test::synth_fixture();
  o.version = "v1.0-synth";
  o.data = tiny_config();
  o.out = d / "cache";
  o.progress = false;
  o.threads = 2;
  auto s = prepare_cache(o);
  EXPECT_EQ(s.samples, 11u);
  EXPECT_EQ(s.built, 11u);
  const auto idx = open_cache(o.out, s.hash);
  ASSERT_EQ(idx.split("train").size(), 5u);
  // Entries read back through mmap with their shapes.
  const auto f = CacheFile::open(idx.split("train")[0].file, s.hash, true);
  const auto v = f.view<std::uint16_t>("voxels");
  EXPECT_EQ(v.shape[1], 3);
  EXPECT_EQ(f.view<float>("gt_disp").shape[0], 20);
  EXPECT_EQ(f.view<float>("cur_xyz").shape[0], f.view<std::uint8_t>("cur_fgbg").shape[0]);
  EXPECT_EQ(f.meta()["frames"]["prev"]["present"], true);
  EXPECT_NE(test::input_error_of([&] { (void)f.view<float>("voxels"); }).find("is u16, expected f32"), std::string::npos);
  // A corrupt entry is named on open and rebuilt by the next prepare; valid entries are kept.
  const auto victim = idx.split("val")[1].file;
  std::string bytes = read_file(victim);
  bytes[bytes.size() / 2] ^= 0x5a;
  write_file_atomic(victim, bytes);
  EXPECT_NE(test::input_error_of([&] { CacheFile::open(victim, "", true); }).find("checksum mismatch"), std::string::npos);
  fs::remove(idx.split("train")[3].file);
  s = prepare_cache(o);
  EXPECT_EQ(s.built, 2u);
  EXPECT_EQ(s.reused, 9u);
  EXPECT_NO_THROW(CacheFile::open(victim, s.hash, true));
  // Another data config is refused, the cache untouched.
  PrepareOptions other = o;
  other.data.voxel_size = {0.5, 0.5, 0.4};
  EXPECT_NE(test::input_error_of([&] { prepare_cache(other); }).find("cache of another data config"), std::string::npos);
  EXPECT_NE(test::input_error_of([&] { open_cache(o.out, data_config_hash(other.data, o.dataset, o.version)); })
                .find("another data config"),
            std::string::npos);
  // The ground settings are part of the data hash: another distance or segmenter is another cache.
  for (auto change : std::vector<std::function<void(config::DataConfig&)>>{
           [](config::DataConfig& c) { c.ground.distance = 0.3; }, [](config::DataConfig& c) { c.ground.method = "zones"; },
           [](config::DataConfig& c) { c.ground.crop = true; }, [](config::DataConfig& c) { c.ground.refit = 0; }}) {
    config::DataConfig g = o.data;
    change(g);
    EXPECT_NE(data_config_hash(g, o.dataset, o.version), s.hash);
  }
  EXPECT_NE(test::input_error_of([&] { open_cache(d / "nothing", ""); }).find("run: motionlab data prepare"), std::string::npos);
  EXPECT_NE(test::input_error_of([&] { (void)idx.split("nope"); }).find("no samples for split 'nope'"), std::string::npos);
}

namespace {
// Changes the field number `target` of an options struct (the order of its visit), whatever its type.
struct Nudge {
  int target, index = 0;
  std::string key;
  template <class T>
  Nudge& operator()(const char* name, T& v, const config::Rule& = config::Rule()) {
    if (index++ != target) return *this;
    key = name;
    if constexpr (std::is_same_v<T, bool>) v = !v;
    else if constexpr (std::is_arithmetic_v<T>) v = T(v + 1);
    else if constexpr (std::is_same_v<T, std::string>) v += "x";
    else v[0] -= 1;  // a list of numbers
    return *this;
  }
};
}  // namespace

// The cache key takes the ground options from their one declaration: each key moves it (so a new option
// cannot reuse another option's cache), and the options of cache format 1 keep their names and form, so
// the caches built before the options had one declaration stay valid.
TEST(Prepare, EveryGroundOptionIsInTheCacheKeyAndTheFirstFormatStays) {
  const geometry::GroundOptions base;
  EXPECT_EQ(ground_cache_json(base).dump(),
            R"({"candidate_max_z":-1.0,"close":1.0,"crop":false,"distance":0.4,"iterations":2000,"max_angle_deg":10.0,)"
            R"("method":"ransac","refit":3,"x_range":[-32.0,32.0],"y_range":[-32.0,32.0],"z_range":[-3.0,2.0],)"
            R"("zone_distance":0.125,"zone_max_elevation":0.6,"zone_max_tilt_deg":30.0,"zone_min_points":10,"zone_seed":0.3})");
  const auto keys = config::list_keys<geometry::GroundOptions>();
  ASSERT_GE(keys.size(), 17u);
  config::DataConfig d;
  const auto root = test::synth_fixture();
  const std::string h0 = data_config_hash(d, root, "v1.0-synth");
  for (int i = 0; i < int(keys.size()); ++i) {
    geometry::GroundOptions g;
    Nudge n{i};
    g.visit(n);
    EXPECT_NE(ground_cache_json(g), ground_cache_json(base)) << n.key;
    d.ground = g;
    EXPECT_NE(data_config_hash(d, root, "v1.0-synth"), h0) << n.key;
  }
  // A key declared after format 1 (max_candidates) is in the key only off its default.
  EXPECT_FALSE(ground_cache_json(base).contains("max_candidates"));
  geometry::GroundOptions thin;
  thin.max_candidates = 4096;
  EXPECT_EQ(ground_cache_json(thin)["max_candidates"], 4096);
}

TEST(Prepare, BadPointFileIsNamedAndLeavesNoEntry) {
  test::TempDir d;
  // A copy of the fixture with one input sweep of the first train sample truncated.
  const auto src = test::synth_fixture();
  fs::copy(src, d / "ds", fs::copy_options::recursive);
  const auto t = nuscenes::load_tables(d / "ds", "v1.0-synth");
  const auto spec = select_samples(t, read_splits(d / "ds/splits.txt"), "train")[0];
  const auto bad = d / "ds" / t.lidar[std::size_t(spec.back[4])].filename;
  const std::string bytes = read_file(bad);
  write_file_atomic(bad, bytes.substr(0, bytes.size() - 7));
  PrepareOptions o;
  o.dataset = d / "ds";
  o.version = "v1.0-synth";
  o.data = tiny_config();
  o.out = d / "cache";
  o.progress = false;
  o.threads = 1;
  o.splits = {"train"};
  const auto err = test::input_error_of([&] { prepare_cache(o); });
  EXPECT_NE(err.find(bad.filename().string()), std::string::npos) << err;
  EXPECT_NE(err.find("20-byte"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(d / "cache/samples/0_0.mlc"));
  EXPECT_NE(test::input_error_of([&] { open_cache(o.out, ""); }).find("incomplete cache"), std::string::npos);
}

TEST(Prepare, AnnotationRanksServeEveryRatio) {
  for (double r : {1.0, 0.01, 0.001, 0.37}) {
    const auto mask = annotation_mask(34000, r, "tok", 5);
    const auto ranks = annotation_ranks(34000, "tok", 5);
    const std::size_t k = annotated_count(34000, r);
    std::size_t n = 0;
    for (std::size_t i = 0; i < mask.size(); ++i) {
      ASSERT_EQ(mask[i] != 0, ranks[i] < k);
      n += mask[i];
    }
    EXPECT_EQ(n, k);
  }
}

TEST(Prepare, RansacGroundAgreesWithTheTerrainLabels) {
  const auto root = test::synth_fixture();
  const auto t = nuscenes::load_tables(root, "v1.0-synth");
  std::size_t tp = 0, fp = 0, fn = 0;
  for (std::size_t s = 0; s < t.samples.size(); s += 5) {
    const auto& sd = t.lidar[std::size_t(t.samples[s].lidar)];
    const auto c = read_pcd_bin(root / sd.filename);
    const auto labels = read_lidarseg(root / t.lidarseg.at(sd.token), c.size());
    const auto g = geometry::segment_ground(c.xyz.data(), c.size(), geometry::GroundOptions{}, 1);
    ASSERT_TRUE(g.found);
    for (std::size_t i = 0; i < c.size(); ++i) {
      if (is_close_point(c.xyz[3 * i], c.xyz[3 * i + 1])) continue;
      const bool truth = labels[i] >= 24 && labels[i] <= 27;
      if (g.mask[i] && truth) ++tp;
      else if (g.mask[i]) ++fp;
      else if (truth) ++fn;
    }
  }
  const double precision = double(tp) / double(tp + fp), recall = double(tp) / double(tp + fn);
  RecordProperty("precision", std::to_string(precision));
  RecordProperty("recall", std::to_string(recall));
  std::printf("RANSAC ground vs terrain labels: precision %.4f recall %.4f\n", precision, recall);
  EXPECT_GT(precision, 0.9);
  EXPECT_GT(recall, 0.9);
}
