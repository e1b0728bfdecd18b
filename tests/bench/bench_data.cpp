// Data path: RANSAC ground on the real 34,688-point nuScenes sweep and voxelising one sweep; the evaluation
// protocol (with its diagnostics) on one sample of the paper's 256 x 256 grid.
// Run: build/release/tests/bench_data
#include <benchmark/benchmark.h>

#include <sys/resource.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "calibration.hpp"
#include "core/process.hpp"
#include "data/nuscenes/tables.hpp"
#include "data/bev.hpp"
#include "data/pointcloud.hpp"
#include "eval/metrics.hpp"
#include "geometry/ground.hpp"
#include "support/testing.hpp"

using namespace motionlab;

namespace {

const data::PointCloud& real_sweep() {
  static const data::PointCloud c = data::read_pcd_bin(
      test::data_path("real/mmdet3d-nuscenes-demo/n015-2018-07-24-11-22-45+0800__LIDAR_TOP__1532402927647951.pcd.bin"));
  return c;
}

void BM_RansacGround(benchmark::State& state) {
  const auto& c = real_sweep();
  geometry::GroundOptions o;
  o.iterations = 2000;
  const int threads = int(state.range(0));
  for (auto _ : state) {
    auto r = geometry::segment_ground(c.xyz.data(), c.size(), o, threads);
    benchmark::DoNotOptimize(r.mask.data());
  }
  state.counters["points"] = double(c.size());
}
BENCHMARK(BM_RansacGround)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

const data::PointCloud& kitti_scan() {
  static const data::PointCloud c =
      data::read_pcd_bin(test::data_path("real/mmdet3d-semantickitti/sequences/00/velodyne/000000.bin"), 4);
  return c;
}

// Each segmenter with its defaults on 2 threads: BM_GroundSegment/<method>/<scan> (0 = the 124,668-point KITTI
// scan, 1 = the 34,688-point nuScenes sweep).
void BM_GroundSegment(benchmark::State& state, const std::string& method) {
  const auto& c = state.range(0) == 0 ? kitti_scan() : real_sweep();
  geometry::GroundOptions o;
  o.method = method;
  for (auto _ : state) {
    auto r = geometry::segment(c.xyz.data(), c.size(), o, 2);
    benchmark::DoNotOptimize(r.mask.data());
  }
  state.counters["points"] = double(c.size());
}
BENCHMARK_CAPTURE(BM_GroundSegment, ransac, std::string("ransac"))->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_GroundSegment, zones, std::string("zones"))->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Voxelize(benchmark::State& state) {
  const auto& c = real_sweep();
  const data::BevGrid g;
  for (auto _ : state) {
    auto occ = data::voxelize(c.xyz.data(), c.size(), g);
    benchmark::DoNotOptimize(occ.data());
  }
  state.SetItemsProcessed(state.iterations() * std::int64_t(c.size()));
}
BENCHMARK(BM_Voxelize)->Unit(benchmark::kMicrosecond);

// Trainval-size tables: 2.6 million sample_data rows (one in eight LIDAR_TOP, as in nuScenes trainval),
// written once to a temp dataroot; reports the file size and the peak RSS growth of load_tables.
void BM_LoadTables2600k(benchmark::State& state) {
  namespace fs = std::filesystem;
  const fs::path root = fs::temp_directory_path() / "motionlab_bench_tables";
  const fs::path dir = root / "v1.0-trainval";
  const std::int64_t rows = 2600000;
  fs::create_directories(dir);
  auto write = [&](const char* name, const std::string& text) {
    std::ofstream(dir / (std::string(name) + ".json")) << text;
  };
  char tok[64];
  auto token = [&](const char* prefix, std::int64_t i) {
    std::snprintf(tok, sizeof tok, "%s%027lld", prefix, static_cast<long long>(i));
    return std::string(tok);
  };
  write("sensor", "[{\"token\": \"s_lidar\", \"channel\": \"LIDAR_TOP\"}, {\"token\": \"s_cam\", \"channel\": \"CAM_FRONT\"}]");
  write("calibrated_sensor",
        "[{\"token\": \"c_lidar\", \"sensor_token\": \"s_lidar\", \"translation\": [0.94, 0, 1.84], \"rotation\": [1, 0, 0, 0]},"
        " {\"token\": \"c_cam\", \"sensor_token\": \"s_cam\", \"translation\": [1, 0, 1.5], \"rotation\": [1, 0, 0, 0]}]");
  write("ego_pose", "[{\"token\": \"e0\", \"translation\": [0, 0, 0], \"rotation\": [1, 0, 0, 0], \"timestamp\": 0}]");
  write("sample", "[{\"token\": \"smp0\", \"scene_token\": \"sc0\", \"prev\": \"\", \"next\": \"\", \"timestamp\": 0}]");
  write("scene", "[{\"token\": \"sc0\", \"name\": \"scene-0001\", \"first_sample_token\": \"smp0\", "
                 "\"last_sample_token\": \"smp0\", \"nbr_samples\": 1}]");
  write("category", "[]");
  write("instance", "[]");
  write("sample_annotation", "[]");
  {
    std::ofstream out(dir / "sample_data.json");
    out << "[";
    for (std::int64_t i = 0; i < rows; ++i) {
      const bool lidar = i % 8 == 0;
      const std::int64_t li = i / 8;
      out << (i ? ", " : "") << "{\"token\": \"" << token("sd", i) << "\", \"sample_token\": \"smp0\", "
          << "\"ego_pose_token\": \"e0\", \"calibrated_sensor_token\": \"" << (lidar ? "c_lidar" : "c_cam")
          << "\", \"timestamp\": " << 1533151603547590 + i * 6250 << ", \"fileformat\": \"pcd\", "
          << "\"is_key_frame\": false, \"height\": 0, \"width\": 0, \"filename\": \"sweeps/LIDAR_TOP/"
          << token("n008__LIDAR_TOP__", i) << ".pcd.bin\", \"prev\": \"" << (lidar && li > 0 ? token("sd", i - 8) : "")
          << "\", \"next\": \"" << (lidar && i + 8 < rows ? token("sd", i + 8) : "") << "\"}";
    }
    out << "]";
  }
  const double file_mb = double(fs::file_size(dir / "sample_data.json")) / 1048576.0;
  struct rusage before;
  getrusage(RUSAGE_SELF, &before);
  for (auto _ : state) {
    auto t = data::nuscenes::load_tables(root, "v1.0-trainval");
    benchmark::DoNotOptimize(t.lidar.data());
    state.counters["lidar_rows"] = double(t.lidar.size());
  }
  struct rusage after;
  getrusage(RUSAGE_SELF, &after);
  state.counters["file_MB"] = file_mb;
  state.counters["peak_rss_growth_MB"] = double(after.ru_maxrss - before.ru_maxrss) / 1024.0;
  fs::remove_all(root);
}
BENCHMARK(BM_LoadTables2600k)->Unit(benchmark::kMillisecond)->Iterations(1);

// One sample of the paper grid: 20 future steps, 30 % of the cells non-empty, 5 % of those moving.
void BM_EvaluateSample256(benchmark::State& state) {
  const int steps = 20, H = 256, W = 256;
  const std::size_t HW = std::size_t(H) * std::size_t(W);
  std::vector<float> gt(std::size_t(steps) * HW * 2, 0.f), valid(std::size_t(steps) * HW, 0.f), pred(2 * HW, 0.f),
      fgbg(2 * HW, 0.f), cat(HW * 5, 0.f), ne(HW, 0.f);
  std::uint64_t x = 88172645463325252ull;
  auto next = [&] { x ^= x << 13, x ^= x >> 7, x ^= x << 17; return double(x % 1000000) / 1e6; };
  for (std::size_t c = 0; c < HW; ++c) {
    if (next() > 0.3) continue;
    ne[c] = 1.f;
    const bool moving = next() < 0.05;
    cat[c * 5 + (moving ? 1 : 0)] = 1.f;
    fgbg[moving ? HW + c : c] = 1.f;
    for (int n = 0; n < steps; ++n) {
      valid[std::size_t(n) * HW + c] = 1.f;
      if (moving) gt[(std::size_t(n) * HW + c) * 2] = float(0.5 * (n + 1));
    }
    pred[c] = moving ? 4.5f : float(0.05 * next());
  }
  eval::EvalSample s;
  s.steps = steps, s.H = H, s.W = W;
  s.gt_disp = gt.data(), s.valid = valid.data(), s.pred = pred.data(), s.fgbg = fgbg.data();
  s.category = cat.data(), s.non_empty = ne.data();
  for (auto _ : state) {
    eval::Evaluator ev;
    ev.add(s);
    benchmark::DoNotOptimize(ev.result().groups[0].mean);
  }
  state.counters["cells"] = double(HW);
}
BENCHMARK(BM_EvaluateSample256)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  motionlab::reexec_with_passive_openmp(argv);  // as the CLI computes (core/process.hpp)
  motionlab::tune_allocator();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
