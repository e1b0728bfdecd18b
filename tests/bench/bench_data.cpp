// Data path: RANSAC ground on the real 34,688-point nuScenes sweep and voxelising one sweep.
// Run: build/release/tests/bench_data
#include <benchmark/benchmark.h>

#include "core/process.hpp"
#include "data/bev.hpp"
#include "data/pointcloud.hpp"
#include "geometry/ransac.hpp"

using namespace motionlab;

namespace {

const data::PointCloud& real_sweep() {
  static const data::PointCloud c = data::read_pcd_bin(
      std::string(MOTIONLAB_SHARED_DIR) +
      "/fixtures/real/mmdet3d-nuscenes-demo/n015-2018-07-24-11-22-45+0800__LIDAR_TOP__1532402927647951.pcd.bin");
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

}  // namespace

int main(int argc, char** argv) {
  tune_allocator();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
